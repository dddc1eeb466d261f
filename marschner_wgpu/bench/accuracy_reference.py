"""Mitsuba renders of ``bench accuracy``: the converged reference (cached on disk) and the
spp rows.

The converged reference is the mean of two renders of ``spp / 2`` samples with seeds
:data:`REFERENCE_SEEDS`, each in its own process (``pathtrace.reference_render``). The FLIP
between the two halves is stated as the reference's noise floor (an upper bound: the mean of
both is less noisy than either).

Cache
-----
Both halves are stored in the persistent cache (:mod:`marschner_wgpu.cache`, kind
:data:`KIND`) under :func:`reference_key` of :func:`reference_inputs`: the scene as Mitsuba
sees it (no ``effects``, none of our render settings but size and background, none of our
look terms; the head mesh by the hash of its file, not its path), the strands (a hash of
points, counts and per-point radii), spp, seeds and bounces, Mitsuba's version, and a hash of
the code that maps a scene to Mitsuba (``pathtrace/material.py``, ``mitsuba_scene.py``,
``render.py``, ``worker.py``). Not ``cache.entry_key``: its fingerprint of the whole package
would throw away minutes of path tracing at every edit of any module, this one included,
while only the mapping decides the image.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["KIND", "MAPPING_CODE", "REFERENCE_SEEDS", "SWEEP_SEED", "converged_reference",
           "mitsuba_version", "reference_inputs", "reference_key"]

#: Cache kind of the converged references.
KIND = "reference"
#: Seeds of the two halves of the converged reference.
REFERENCE_SEEDS = (1000, 1001)
#: Seed of the spp rows (independent of the reference's).
SWEEP_SEED = 7
#: The modules that turn a scene into Mitsuba's image (``marschner_wgpu/pathtrace/``).
MAPPING_CODE = ("material.py", "mitsuba_scene.py", "render.py", "worker.py")
#: ``render`` keys that reach the Mitsuba render.
_RENDER_KEYS = ("width", "height", "background", "exposure")
#: ``material`` keys that are our look terms (no counterpart in the reference).
_LOOK_KEYS = ("diffuse_color", "diffuse_strength", "ambient_color", "opacity")


def mitsuba_version() -> str:
    """The installed Mitsuba's version, or "not installed"."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mitsuba")
    except PackageNotFoundError:
        return "not installed"


def _file_digest(path: Any) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return f"unreadable:{path}"


def _mapping_digest() -> str:
    import marschner_wgpu.pathtrace as pt

    folder = Path(pt.__file__).parent
    h = hashlib.sha256()
    for name in MAPPING_CODE:
        h.update(name.encode() + b"\0" + (folder / name).read_bytes())
    return h.hexdigest()


def reference_inputs(scene: Any, model: Any, *, spp: int, bounces: int,
                     seeds: tuple[int, ...]) -> dict[str, Any]:
    """Everything that decides one reference, as JSON-able data (see the module notes)."""
    from marschner_wgpu.pathtrace.mitsuba_scene import strand_radii

    d = scene.to_dict()
    d.pop("effects", None)
    d["render"] = {k: d["render"][k] for k in _RENDER_KEYS if k in d["render"]}
    d["material"] = {k: v for k, v in d["material"].items() if k not in _LOOK_KEYS}
    head = dict(d.get("head", {}))
    if "mesh" in head:
        head["mesh"] = _file_digest(scene.head.mesh)
    d["head"] = head
    d.pop("hair", None)  # the strands themselves are hashed below
    h = hashlib.sha256()
    radii = strand_radii(model) if model.n_points else np.zeros(0)
    for a in (model.points, model.counts, radii):
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode() + a.tobytes())
    return {"scene": d, "strands": h.hexdigest(), "spp": int(spp), "bounces": int(bounces),
            "seeds": [int(s) for s in seeds], "mitsuba": mitsuba_version(),
            "mapping": _mapping_digest()}


def reference_key(inputs: dict[str, Any]) -> str:
    """The cache key of ``inputs``: SHA-256 (40 hex digits) of its canonical JSON."""
    text = json.dumps(inputs, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:40]


def converged_reference(scene: Any, model: Any, spp: int, *, bounces: int = 32,
                        seeds: tuple[int, int] = REFERENCE_SEEDS,
                        log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The converged reference of ``scene``: ``{"hdr"`` (H, W, 4) mean of the two halves,
    ``"halves"`` (2, H, W, 4), ``"seconds"`` (render seconds of both together), ``"cached"``
    (bool), ``"key"``, ``"inputs"}``. Renders only on a cache miss (or with the cache off)."""
    from marschner_wgpu import cache
    from marschner_wgpu.pathtrace import reference_render

    half = max(1, int(spp) // 2)
    inputs = reference_inputs(scene, model, spp=half, bounces=bounces, seeds=seeds)
    key = reference_key(inputs)
    hit = cache.load_arrays(KIND, key)
    if hit is not None and {"halves", "seconds"} <= set(hit):
        halves = np.asarray(hit["halves"], dtype=np.float32)
        seconds, cached = float(hit["seconds"]), True
    else:
        renders = []
        for s in seeds:
            r = reference_render(scene, model=model, spp=half, bounces=bounces, seed=int(s))
            renders.append(r)
            if log:
                log(f"    reference half seed {s}: {half} spp, {r.timings['render']:.1f} s")
        halves = np.stack([r.hdr for r in renders]).astype(np.float32)
        seconds, cached = float(sum(r.timings["render"] for r in renders)), False
        cache.store_arrays(KIND, key, {"halves": halves, "seconds": np.float64(seconds)})
    return {"hdr": halves.mean(axis=0), "halves": halves, "seconds": seconds,
            "cached": cached, "key": key, "inputs": inputs, "spp": 2 * half}
