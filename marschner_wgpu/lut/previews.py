"""Preview PNGs of LUT arrays, scaled for the eye (``bake`` writes them next to the .npz)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.files import atomic_write
from marschner_wgpu.lut.npz import M_CHANNELS
from marschner_wgpu.model import dual as dual_model

__all__ = ["DUAL_PREVIEW_BAND", "write_previews"]

#: Pixel height of one ``lut_dual`` row in its preview image.
DUAL_PREVIEW_BAND = 8


def _write_dual_preview(prefix: Path, table: np.ndarray) -> tuple[Path, dict[str, Any]]:
    import imageio.v3 as iio

    band = DUAL_PREVIEW_BAND
    img = np.zeros((table.shape[0] * band, table.shape[1], 3))
    meta: dict[str, dict[str, Any]] = {}
    p = prefix.with_name(f"{prefix.name}_dual.png")
    for r, name in enumerate(dual_model.DUAL_ROWS):
        a = np.abs(table[r, :, :3])
        top = float(a.max()) if a.size else 0.0
        scale = 1.0 / top if top > 0 else 1.0
        img[r * band:(r + 1) * band] = np.clip(a * scale, 0.0, 1.0)[None]
        meta[f"dual_{name}"] = {"file": p.name, "scale": float(f"{scale:.6g}"),
                                "band": [r * band, band]}
    with atomic_write(p) as tmp:
        iio.imwrite(tmp, np.round(img * 255.0).astype(np.uint8), extension=".png")
    return p, meta


def write_previews(path_prefix: str | os.PathLike, arrays: dict[str, np.ndarray]
                   ) -> list[Path]:
    """Write a preview PNG of each channel, scaled for the eye: value·scale clipped to [0, 1],
    scale = 1/(99.5th percentile), row 0 at the bottom.

    The names are stable, ``<prefix>_<channel>.png`` (``luts_M_R.png``), so baking again
    replaces the previews instead of adding files; each file is written atomically. The
    scales, to read an image back as numbers, are in ``<prefix>_previews.json``:
    ``{"M_R": {"file": "luts_M_R.png", "scale": 0.0219}, …}``. Arrays with the dual table
    (``dual``) add one image ``<prefix>_dual.png``: its rows (``dual.DUAL_ROWS``, top to
    bottom) as bands of :data:`DUAL_PREVIEW_BAND` pixels, r, g, b, each row scaled by
    1/max |value| (δ̄_b can be negative: |value| is shown); the JSON names each row
    ``dual_<row>`` with its file, scale and ``band`` (top pixel row, height). Returns the
    paths written, the JSON last.
    """
    import imageio.v3 as iio

    prefix = Path(path_prefix)
    chans: list[tuple[str, np.ndarray]] = [
        (name, arrays["M"][..., i]) for i, name in enumerate(M_CHANNELS)]
    chans.append(("N_R", arrays["N_R"]))
    for k in ("N_TT", "N_TRT"):
        a = arrays[k]
        chans.append((k, a[..., 0] if a.shape[-1] == 1 else a))
    prefix.parent.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    meta: dict[str, dict[str, Any]] = {}
    for name, a in chans:
        a = np.asarray(a, dtype=np.float64)
        top = float(np.percentile(a, 99.5)) if a.size else 0.0
        scale = 1.0 / top if top > 0 else 1.0
        img = np.clip(a * scale, 0.0, 1.0)
        img8 = np.round(img[::-1] * 255.0).astype(np.uint8)  # row 0 at the bottom
        p = prefix.with_name(f"{prefix.name}_{name}.png")
        with atomic_write(p) as tmp:
            iio.imwrite(tmp, img8, extension=".png")
        written.append(p)
        meta[name] = {"file": p.name, "scale": float(f"{scale:.6g}")}
    if arrays.get("dual") is not None:
        p, dual_meta = _write_dual_preview(prefix, np.asarray(arrays["dual"], np.float64))
        written.append(p)
        meta.update(dual_meta)
    mp = prefix.with_name(f"{prefix.name}_previews.json")
    with atomic_write(mp) as tmp:
        tmp.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    written.append(mp)
    return written
