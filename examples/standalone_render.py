"""Render a few hair strands with marschner_wgpu's WGSL, without the marschner_wgpu package.

This is what another wgpu app does to reuse the shaders: it needs only

- the plain ``.wgsl`` files (``marschner_wgpu/wgsl/`` in the repository and in a wheel),
  composed by following their ``// requires:`` headers (:func:`compose`, 20 lines below);
- a LUT file written by ``marschner-wgpu bake --dual -o luts.npz`` (format: ``docs/lut-format.md``);
- ``wgpu`` and ``numpy``.

Passes: ``entry_hair_lines.wgsl`` (line strips, LUT Marschner + ambient, into an rgba16float
HDR target with a depth buffer), then ``entry_tonemap.wgsl`` (exposure, sRGB encode into
rgba8unorm).
The uniform buffers are laid out from the WGSL structs themselves (:func:`struct_layout`), so
the script follows the shaders if a field is added. The PNG is written with zlib (no imaging
library). The script exits with status 1 if the HDR image holds a non-finite value.

Usage::

    marschner-wgpu bake --dual --m-size 64 --n-size 64 -o luts.npz
    python examples/standalone_render.py luts.npz -o strands.png [--size 160] [--hdr hdr.npy]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import struct
import sys
import zlib
from pathlib import Path

import numpy as np

WGSL_DIR = Path(__file__).resolve().parent.parent / "marschner_wgpu" / "wgsl"
BACKGROUND = (0.02, 0.025, 0.03)  # HDR clear colour (linear RGB)
RESTART = 0xFFFFFFFF


# ---- WGSL composition: follow `// requires:` headers -----------------------------------------

def compose(name: str, wgsl_dir: Path = WGSL_DIR) -> str:
    """``name`` preceded by all its requirements, each once, dependencies first."""
    order: list[str] = []

    def visit(n: str, stack: tuple[str, ...]) -> None:
        if n in stack:
            raise ValueError(f"requirement cycle: {' -> '.join(stack + (n,))}")
        if n in order:
            return
        first = (wgsl_dir / n).read_text(encoding="utf-8").split("\n", 1)[0]
        m = re.match(r"^//\s*requires:(.*)$", first.strip())
        if m is None:
            raise ValueError(f"{n}: first line must be '// requires: ...', found {first!r}")
        for r in (s.strip() for s in m.group(1).split(",")):
            if r:
                visit(r, stack + (n,))
        order.append(n)

    visit(name, ())
    return "\n".join(f"// ---- {n} ----\n{(wgsl_dir / n).read_text(encoding='utf-8')}"
                     for n in order)


# ---- uniform layout from the WGSL struct (WGSL spec §14.4: alignment and size) ---------------

_SCALARS = {"f32": "<f4", "u32": "<u4", "i32": "<i4"}
_VEC = {2: (8, 8), 3: (16, 12), 4: (16, 16)}


def struct_layout(code: str, name: str) -> tuple[list[tuple[str, int, str, int]], int, int]:
    """([(field, offset, type, size)], align, size) of ``struct name`` in ``code``."""
    m = re.search(rf"struct\s+{name}\s*\{{([^}}]*)\}}", code)
    if m is None:
        raise ValueError(f"struct {name} not found in the WGSL")
    fields, offset, align_max = [], 0, 1
    body = re.sub(r"//[^\n]*", "", m.group(1))
    for decl in re.split(r",(?![^<]*>)", body):  # commas outside <...>
        if not decl.strip():
            continue
        fname, ftype = (s.strip() for s in decl.split(":", 1))
        align, size = _type_layout(code, ftype)
        offset = -(-offset // align) * align
        fields.append((fname, offset, ftype, size))
        offset += size
        align_max = max(align_max, align)
    return fields, align_max, -(-offset // align_max) * align_max


def _type_layout(code: str, t: str) -> tuple[int, int]:
    t = t.replace(" ", "")
    if t in _SCALARS:
        return 4, 4
    if (v := re.fullmatch(r"vec([234])(?:f|<f32>|u|<u32>|i|<i32>)", t)) is not None:
        return _VEC[int(v.group(1))]
    if t in ("mat4x4f", "mat4x4<f32>"):
        return 16, 64
    if (a := re.fullmatch(r"array<(\w+),(\w+)>", t)) is not None:
        align, size = _type_layout(code, a.group(1))
        return align, _array_count(code, a.group(2)) * (-(-size // align) * align)
    _, align, size = struct_layout(code, t)
    return align, size


def _array_count(code: str, n: str) -> int:
    """An array size: an integer literal (``8``, ``8u``) or a ``const`` name
    (``MW_MAX_LIGHTS``, declared ``const MW_MAX_LIGHTS: u32 = 8u;``)."""
    if (lit := re.fullmatch(r"(\d+)[ui]?", n)) is not None:
        return int(lit.group(1))
    c = re.search(rf"\bconst\s+{n}\s*(?::\s*\w+\s*)?=\s*(\d+)[ui]?\s*;", code)
    if c is None:
        raise ValueError(f"array size {n}: no 'const {n} = <integer>;' in the WGSL")
    return int(c.group(1))


def pack_struct(code: str, name: str, values: dict) -> bytes:
    """Bytes of ``struct name`` with fields from ``values`` (padding and omitted fields 0;
    a nested struct or array of structs takes a dict or a list of dicts)."""
    fields, _, size = struct_layout(code, name)
    unknown = set(values) - {f[0] for f in fields}
    if unknown:
        raise ValueError(f"struct {name} has no field(s) {sorted(unknown)}: its fields are "
                         f"{[f[0] for f in fields]}")
    out = bytearray(size)
    for fname, offset, ftype, fsize in fields:
        if fname not in values:
            continue
        v = values[fname]
        t = ftype.replace(" ", "")
        if (a := re.fullmatch(r"array<(\w+),(\w+)>", t)) is not None:
            align, esize = _type_layout(code, a.group(1))
            stride = -(-esize // align) * align
            for i, item in enumerate(v):
                b = pack_struct(code, a.group(1), item)
                out[offset + i * stride: offset + i * stride + len(b)] = b
        elif isinstance(v, dict):
            b = pack_struct(code, t, v)
            out[offset: offset + len(b)] = b
        else:
            kind = re.fullmatch(r"(?:vec[234]<?)?([fui])(?:32)?>?", t)  # element type
            dt = {"u": "<u4", "i": "<i4"}.get(kind.group(1) if kind else "f", "<f4")
            b = np.asarray(v, dtype=dt).reshape(-1).tobytes()
            if len(b) > fsize:
                raise ValueError(f"{name}.{fname}: {len(b)} bytes given for a {fsize}-byte {t}")
            out[offset: offset + len(b)] = b
    return bytes(out)


# ---- scene: a few strands, camera, light --------------------------------------------------

def make_strands(count: int = 24, points: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (position, tangent, colour, cross-section axis: float32 × 12, radius: float32)
    and uint32 strip indices with primitive restart: strands hanging from a row of roots,
    curving in a deterministic wave. The axis (bind_hair.wgsl @location(3)) is read only by the
    eccentric analytic path; any vector will do for LUT shading (here: T × z, ⊥ the tangent).
    The radius (@location(4)) is read only by the coverage-weighted passes, not by
    entry_hair_lines.wgsl."""
    verts, idx = [], []
    for s in range(count):
        x0 = -0.8 + 1.6 * s / (count - 1)
        t = np.linspace(0.0, 1.0, points)
        p = np.stack([x0 + 0.15 * np.sin(3.0 * t + s), 0.9 - 1.8 * t,
                      0.25 * np.sin(2.0 * t + 0.7 * s)], axis=1)
        tan = np.gradient(p, axis=0)
        tan /= np.linalg.norm(tan, axis=1, keepdims=True)
        col = np.tile([1.0, 1.0, 1.0], (points, 1))
        axis = np.cross(tan, [0.0, 0.0, 1.0])
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        base = s * points
        radius = np.full((points, 1), 0.002)
        verts.append(np.concatenate([p, tan, col, axis, radius], axis=1))
        idx.extend([*range(base, base + points), RESTART])
    return np.concatenate(verts).astype(np.float32), np.asarray(idx, dtype=np.uint32)


def view_proj(eye, target, fov_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """World → clip (WebGPU depth [0, 1]), as a row-major 4×4 (transpose it for WGSL)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    f = target - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = r, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    g = 1.0 / math.tan(math.radians(fov_deg) / 2)
    proj = np.array([[g / aspect, 0, 0, 0], [0, g, 0, 0],
                     [0, 0, far / (near - far), near * far / (near - far)], [0, 0, -1, 0]])
    return proj @ view


def write_png(path: Path, rgba: np.ndarray) -> None:
    """8-bit RGBA PNG (filter 0 on every row)."""
    h, w, _ = rgba.shape
    raw = b"".join(b"\x00" + rgba[y].tobytes() for y in range(h))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(
            ">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)  # 8-bit RGBA, no interlace
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
                     + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


# ---- LUTs: npz arrays → the GPU texture layout of mw_lut.wgsl --------------------------------

def lut_textures(device, wgpu, npz: Path):
    """(lut_m view, lut_n view, lut_dual view, rgb) as rgba16float textures (filterable in
    core WebGPU)."""
    z = np.load(npz)
    m = z["M"]                                     # (H_m, W_m, 4)
    n_r, n_tt, n_trt = z["N_R"], z["N_TT"], z["N_TRT"]  # (H, W), (H, W, C), (H, W, C)
    rgb = n_tt.shape[-1] == 3
    zero = np.zeros_like(n_r)
    if rgb:   # layer 0 (N_R, N_TT.rgb), layer 1 (N_TRT.rgb, 0)
        n = np.stack([np.dstack([n_r, n_tt]), np.dstack([n_trt, zero])])
    else:     # one layer (N_R, N_TT, N_TRT, 0)
        n = np.dstack([n_r, n_tt[..., 0], n_trt[..., 0], zero])[None]
    views = []
    for label, a in (("lut_m", m[None]), ("lut_n", n)):
        layers, h, w, _ = a.shape
        data = np.ascontiguousarray(np.minimum(a, 65504.0).astype(np.float16))
        tex = device.create_texture(label=label, size=(w, h, layers), format="rgba16float",
                                    usage=wgpu.TextureUsage.TEXTURE_BINDING
                                    | wgpu.TextureUsage.COPY_DST)
        device.queue.write_texture({"texture": tex}, data.tobytes(),
                                   {"bytes_per_row": w * 8, "rows_per_image": h}, (w, h, layers))
        views.append(tex.create_view(dimension="2d" if label == "lut_m" else "2d-array"))
    # lut_dual (mw_dual.wgsl): 9 rows × W columns over θ, read by the environment (ambient)
    # term and by dual scattering; in files baked with --dual (format 3).
    if "dual" not in z:
        raise SystemExit(f"{npz}: no dual-scattering table: bake with "
                         "'marschner-wgpu bake --dual -o luts.npz'")
    dual = z["dual"]                               # (9, W, 4)
    rows, w, _ = dual.shape
    tex = device.create_texture(label="lut_dual", size=(w, rows, 1), format="rgba16float",
                                usage=wgpu.TextureUsage.TEXTURE_BINDING
                                | wgpu.TextureUsage.COPY_DST)
    data = np.ascontiguousarray(np.clip(dual, -65504.0, 65504.0).astype(np.float16))
    device.queue.write_texture({"texture": tex}, data.tobytes(),
                               {"bytes_per_row": w * 8, "rows_per_image": rows}, (w, rows, 1))
    return views[0], views[1], tex.create_view(), rgb


def render(npz: Path, size: int) -> tuple[np.ndarray, np.ndarray, dict]:
    import wgpu

    adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
    device = adapter.request_device_sync()
    hair_code, tone_code = compose("entry_hair_lines.wgsl"), compose("entry_tonemap.wgsl")
    m_view, n_view, dual_view, rgb = lut_textures(device, wgpu, npz)
    sampler = device.create_sampler(label="lut sampler", mag_filter="linear",
                                    min_filter="linear", address_mode_u="clamp-to-edge",
                                    address_mode_v="clamp-to-edge")
    verts, idx = make_strands()
    usage = wgpu.BufferUsage
    vbuf = device.create_buffer_with_data(label="strands", data=verts.tobytes(), usage=usage.VERTEX)
    ibuf = device.create_buffer_with_data(label="strand indices", data=idx.tobytes(),
                                          usage=usage.INDEX)
    eye = (0.0, 0.3, 3.2)
    vp = view_proj(eye, (0.0, 0.0, 0.0), 40.0, 1.0, 0.1, 10.0)
    frame = pack_struct(hair_code, "MwFrame", {
        "view_proj": vp.T.reshape(-1), "model": np.eye(4).reshape(-1), "eye": eye,
        "light_count": 1, "diffuse_color": (0.30, 0.20, 0.12), "diffuse_strength": 0.3,
        "ambient_color": (0.02, 0.015, 0.01), "head_ambient": 0.0, "head_color": (0, 0, 0)})
    light_dir = np.array([0.4, 0.6, 1.0]) / np.linalg.norm([0.4, 0.6, 1.0])
    lights = pack_struct(hair_code, "MwLights", {"lights": [
        {"vector": light_dir, "kind": 0, "radiance": (6.0, 6.0, 6.0)}]})
    # MwMarschnerParams (binding 2) is read only by the analytic path (MW_SHADING = 3): zeros.
    material = pack_struct(hair_code, "MwMarschnerParams", {})
    ubuf = [device.create_buffer_with_data(label=lbl, data=d, usage=usage.UNIFORM)
            for lbl, d in (("MwFrame", frame), ("MwLights", lights),
                           ("MwMarschnerParams", material))]
    tone = device.create_buffer_with_data(
        label="MwTonemap", data=pack_struct(tone_code, "MwTonemap", {"exposure_scale": 1.0}),
        usage=usage.UNIFORM)

    hair_mod = device.create_shader_module(label="entry_hair_lines.wgsl", code=hair_code)
    f4x3 = "float32x3"
    hair = device.create_render_pipeline(
        label="hair", layout="auto",
        vertex={"module": hair_mod, "entry_point": "vs_hair", "constants": {"MW_RGB": rgb},
                "buffers": [{"array_stride": 52, "step_mode": "vertex", "attributes": [
                    {"format": f4x3, "offset": 0, "shader_location": 0},
                    {"format": f4x3, "offset": 12, "shader_location": 1},
                    {"format": f4x3, "offset": 24, "shader_location": 2},
                    {"format": f4x3, "offset": 36, "shader_location": 3},
                    {"format": "float32", "offset": 48, "shader_location": 4}]}]},
        primitive={"topology": "line-strip", "strip_index_format": "uint32"},
        depth_stencil={"format": "depth24plus", "depth_write_enabled": True,
                       "depth_compare": "less"},
        fragment={"module": hair_mod, "entry_point": "fs_hair", "constants": {"MW_RGB": rgb},
                  "targets": [{"format": "rgba16float"}]})
    tone_mod = device.create_shader_module(label="entry_tonemap.wgsl", code=tone_code)
    tonemap = device.create_render_pipeline(
        label="tonemap", layout="auto",
        vertex={"module": tone_mod, "entry_point": "vs_fullscreen"},
        fragment={"module": tone_mod, "entry_point": "fs_tonemap",
                  "targets": [{"format": "rgba8unorm"}]})

    tu = wgpu.TextureUsage
    hdr = device.create_texture(label="hdr", size=(size, size, 1), format="rgba16float",
                                usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING | tu.COPY_SRC)
    depth = device.create_texture(label="depth", size=(size, size, 1), format="depth24plus",
                                  usage=tu.RENDER_ATTACHMENT)
    ldr = device.create_texture(label="ldr", size=(size, size, 1), format="rgba8unorm",
                                usage=tu.RENDER_ATTACHMENT | tu.COPY_SRC)
    # lut_dual_response (mw_dual.wgsl), read only with MW_DUAL_TABLE: a zero 2×2×2 dummy.
    response_dummy = device.create_texture(label="lut_dual_response", size=(2, 2, 2),
                                           format="rgba16float", dimension="3d",
                                           usage=tu.TEXTURE_BINDING | tu.COPY_DST)
    g0 = device.create_bind_group(layout=hair.get_bind_group_layout(0), entries=[
        {"binding": i, "resource": {"buffer": b}} for i, b in enumerate(ubuf)])
    g1 = device.create_bind_group(layout=hair.get_bind_group_layout(1), entries=[
        {"binding": 0, "resource": m_view}, {"binding": 1, "resource": n_view},
        {"binding": 2, "resource": sampler}, {"binding": 3, "resource": dual_view},
        {"binding": 4, "resource": response_dummy.create_view(dimension="3d")}])
    # Group 2: self-shadowing (mw_shadow.wgsl), read only when MW_SHADOWS ≠ 0: 1×1 dummies.
    shadow_maps = device.create_texture(label="shadow planes (unused)", size=(1, 1, 1),
                                        format="rgba16float", usage=tu.TEXTURE_BINDING)
    shadow_depth = device.create_texture(label="shadow depth (unused)", size=(1, 1, 1),
                                         format="depth32float", usage=tu.TEXTURE_BINDING)
    shadow_frames = device.create_buffer(label="MwShadows", usage=usage.UNIFORM,
                                         size=struct_layout(hair_code, "MwShadows")[2])
    g2 = device.create_bind_group(layout=hair.get_bind_group_layout(2), entries=[
        {"binding": 0, "resource": {"buffer": shadow_frames}},
        {"binding": 1, "resource": shadow_maps.create_view(dimension="2d-array")},
        {"binding": 2, "resource": shadow_depth.create_view(dimension="2d-array")},
        {"binding": 3, "resource": sampler},
        # the deep maps' depth layers are gathered through a nearest (non-filtering) sampler
        {"binding": 4, "resource": device.create_sampler(label="shadow gathers")}])
    gt = device.create_bind_group(layout=tonemap.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": hdr.create_view()},
        {"binding": 1, "resource": {"buffer": tone}}])

    enc = device.create_command_encoder(label="standalone render")
    p = enc.begin_render_pass(
        color_attachments=[{"view": hdr.create_view(), "load_op": "clear", "store_op": "store",
                            "clear_value": (*BACKGROUND, 1.0)}],
        depth_stencil_attachment={"view": depth.create_view(), "depth_load_op": "clear",
                                  "depth_store_op": "store", "depth_clear_value": 1.0})
    p.set_pipeline(hair)
    p.set_bind_group(0, g0)
    p.set_bind_group(1, g1)
    p.set_bind_group(2, g2)
    p.set_vertex_buffer(0, vbuf)
    p.set_index_buffer(ibuf, "uint32")
    p.draw_indexed(len(idx))
    p.end()
    p = enc.begin_render_pass(color_attachments=[{"view": ldr.create_view(), "load_op": "clear",
                                                  "store_op": "store",
                                                  "clear_value": (0, 0, 0, 1)}])
    p.set_pipeline(tonemap)
    p.set_bind_group(0, gt)
    p.draw(3)
    p.end()
    device.queue.submit([enc.finish()])
    read = device.queue.read_texture
    hdr_px = np.frombuffer(read({"texture": hdr}, {"bytes_per_row": size * 8}, (size, size, 1)),
                           np.float16).reshape(size, size, 4).astype(np.float32)
    ldr_px = np.frombuffer(read({"texture": ldr}, {"bytes_per_row": size * 4}, (size, size, 1)),
                           np.uint8).reshape(size, size, 4)
    info = {"adapter": adapter.info["device"], "rgb": rgb}
    return hdr_px, ldr_px, info


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("luts", type=Path, help="LUT .npz written by 'marschner-wgpu bake'")
    ap.add_argument("-o", "--output", type=Path, default=Path("strands.png"))
    ap.add_argument("--size", type=int, default=160, help="image width = height (pixels)")
    ap.add_argument("--hdr", type=Path, help="also save the HDR image as float32 .npy")
    args = ap.parse_args(argv)
    hdr, ldr, info = render(args.luts, args.size)
    if args.hdr:
        np.save(args.hdr, hdr)
    write_png(args.output, ldr)
    finite = bool(np.isfinite(hdr).all())
    hair = np.any(np.abs(hdr[..., :3] - np.float32(np.float16(BACKGROUND))) > 1e-3, axis=-1)
    print(json.dumps({"output": str(args.output), "hair_pixels": int(hair.sum()),
                      "finite": finite, "hdr_max": float(np.nanmax(hdr[..., :3])), **info}))
    if not finite:
        print("standalone_render: the HDR image holds NaN or inf", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
