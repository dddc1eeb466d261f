"""``bake_m`` + ``bake_n`` (+ ``bake_dual``): the M and N lookup textures, and the
dual-scattering table ``lut_dual`` when asked, baked by compute shaders (``entry_bake_m.wgsl``,
``entry_bake_n.wgsl``, ``entry_bake_dual.wgsl``; bindings in ``bind_bake.wgsl``).

One compute pass with one dispatch per LUT writes the texel bytes of the LUT format into
staging buffers (rows padded to 256 bytes), then buffer-to-texture copies fill the textures
(why a staging buffer rather than a storage texture: ``marschner_wgpu/wgsl/README.md``).
:func:`marschner_wgpu.bake.bake_luts` caches the result by the parameters' content hash.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.gpu.uniforms import marschner_params_array
from marschner_wgpu.model import dual as dual_model
from marschner_wgpu.model.params import MarschnerParams

__all__ = ["BYTES_PER_TEXEL", "DUAL_WORKGROUP", "RESPONSE_FORMAT", "WORKGROUP_SIZE",
           "BakeRequest", "BakeRecording", "LutBakePass", "bake_dual_response", "n_layers"]

#: Workgroup size (MW_WG_X, MW_WG_Y) of both bake shaders. On lavapipe 8×8, 16×4, 32×2 and
#: 64×1 measured within run-to-run noise of each other (``marschner-wgpu bench bake
#: --workgroup WxH`` compares them); 8×8 keeps neighbouring texels of both axes together.
WORKGROUP_SIZE = (8, 8)
#: Bytes per texel of each LUT format.
BYTES_PER_TEXEL = {"rgba16float": 8, "rgba32float": 16}
#: ``bytes_per_row`` of ``copy_buffer_to_texture`` must be a multiple of this.
COPY_ROW_ALIGN = 256
M_SHADER = "entry_bake_m.wgsl"
N_SHADER = "entry_bake_n.wgsl"
DUAL_SHADER = "entry_bake_dual.wgsl"
RESPONSE_SHADER = "entry_bake_dual_response.wgsl"
#: Format of ``lut_dual_response``: filterable on every adapter (the hair pass samples it
#: trilinearly); half precision is 3 decimal digits, below the FLIP band (tests/render).
RESPONSE_FORMAT = "rgba16float"
#: Workgroup of the dual bake: one invocation per θ texel, 8 per workgroup (64 texels → 8
#: workgroups, so lavapipe's threads all get work).
DUAL_WORKGROUP = (8, 1)


def n_layers(rgb: bool, lobes: tuple[str, ...]) -> int:
    """Layers of ``lut_n``: 2 for RGB σ_a with TRT baked, else 1 (``docs/lut-format.md``)."""
    return 2 if rgb and "TRT" in lobes else 1


@dataclasses.dataclass(frozen=True)
class BakeRequest:
    """What to bake (already validated by ``bake_luts``). ``which`` ("M", "N" or "MN")
    exists for the benchmark's per-dispatch profile; a partial bake leaves the other texture
    uninitialised. "" with ``dual_size`` bakes ``lut_dual`` alone (``bake_luts(...,
    mn=False)``: the textures of M and N are created, zero-initialised, never written)."""

    params: MarschnerParams
    m_size: int
    n_size: int
    format: str
    supersample: int
    lobes: tuple[str, ...]
    n_axis: str
    workgroup: tuple[int, int] = WORKGROUP_SIZE
    which: str = "MN"
    #: Also bake ``lut_dual`` (``dual_size`` θ texels; 0: no dual table).
    dual_size: int = 0


@dataclasses.dataclass(eq=False)
class BakeRecording:
    """The textures a recorded bake fills, and the buffers it reads until it has run."""

    m_texture: Any
    n_texture: Any
    buffers: tuple[Any, ...]
    dual_texture: Any = None


def _row_bytes(width: int, fmt: str) -> int:
    raw = width * BYTES_PER_TEXEL[fmt]
    return -(-raw // COPY_ROW_ALIGN) * COPY_ROW_ALIGN


class LutBakePass:
    """Records the LUT bake into an encoder."""

    @staticmethod
    def constants(req: BakeRequest, lut: str) -> dict[str, Any]:
        """The override constants of ``lut`` ("M" or "N") for ``req``."""
        size = req.m_size if lut == "M" else req.n_size
        const: dict[str, Any] = {
            "MW_LUT_WIDTH": size, "MW_LUT_HEIGHT": size,
            "MW_WG_X": req.workgroup[0], "MW_WG_Y": req.workgroup[1],
            "MW_OUTPUT_F16": req.format == "rgba16float",
            "MW_LOBE_R": "R" in req.lobes, "MW_LOBE_TT": "TT" in req.lobes,
            "MW_LOBE_TRT": "TRT" in req.lobes,
        }
        if lut == "dual":
            p = req.params
            return {"MW_LUT_WIDTH": req.dual_size, "MW_LUT_HEIGHT": len(dual_model.DUAL_ROWS),
                    "MW_WG_X": DUAL_WORKGROUP[0], "MW_WG_Y": DUAL_WORKGROUP[1],
                    "MW_OUTPUT_F16": req.format == "rgba16float",
                    "MW_TRT_CAUSTIC": p.trt == "caustic",
                    "MW_ABSORPTION_PAPER": p.absorption == "paper",
                    "MW_DUAL_THETA_R": dual_model.DUAL_THETA_R,
                    "MW_DUAL_PHI": dual_model.DUAL_PHI,
                    "MW_DUAL_D_B": dual_model.DENSITY_BACK}
        if lut == "N":
            p = req.params
            const.update(MW_RGB=p.rgb, MW_TRT_CAUSTIC=p.trt == "caustic",
                         MW_ABSORPTION_PAPER=p.absorption == "paper",
                         MW_SUPERSAMPLE=req.supersample, MW_N_AXIS_PHI=req.n_axis == "phi")
        return const

    def encode(self, encoder: Any, req: BakeRequest) -> BakeRecording:
        wgpu = gpu.import_wgpu()
        device = gpu.get_device()
        layers = n_layers(req.params.rgb, req.lobes)
        tex_usage = (wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST
                     | wgpu.TextureUsage.COPY_SRC)
        fmt = req.format
        m_tex = device.create_texture(label="LutBakePass.lut_m", size=(req.m_size, req.m_size, 1),
                                      format=fmt, usage=tex_usage, dimension="2d",
                                      mip_level_count=1)
        n_tex = device.create_texture(label="LutBakePass.lut_n",
                                      size=(req.n_size, req.n_size, layers), format=fmt,
                                      usage=tex_usage, dimension="2d", mip_level_count=1)
        uniform = device.create_buffer_with_data(
            label="LutBakePass.MwMarschnerParams",
            data=marschner_params_array(req.params).tobytes(), usage=wgpu.BufferUsage.UNIFORM)
        jobs = []
        if "M" in req.which:
            jobs.append((M_SHADER, "mw_bake_m", self.constants(req, "M"), m_tex, req.m_size, 1))
        if "N" in req.which:
            jobs.append((N_SHADER, "mw_bake_n", self.constants(req, "N"), n_tex, req.n_size,
                         layers))
        dual_tex = None
        if req.dual_size:
            rows = len(dual_model.DUAL_ROWS)
            dual_tex = device.create_texture(label="LutBakePass.lut_dual",
                                             size=(req.dual_size, rows, 1), format=fmt,
                                             usage=tex_usage, dimension="2d",
                                             mip_level_count=1)
        staged = []
        cpass = encoder.begin_compute_pass(label="LutBakePass")
        for name, entry, const, tex, size, n_lay in jobs:
            pipeline = gpu.compute_pipeline(wgsl.source(name), entry, const, label=name)
            row = _row_bytes(size, fmt)
            staging = device.create_buffer(
                label=f"LutBakePass.staging ({name})", size=row * size * n_lay,
                usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
            bind = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
                {"binding": 0, "resource": {"buffer": uniform}},
                {"binding": 1, "resource": {"buffer": staging}},
            ])
            cpass.set_pipeline(pipeline)
            cpass.set_bind_group(0, bind)
            gpu.dispatch(cpass, -(-size // req.workgroup[0]), -(-size // req.workgroup[1]))
            staged.append((staging, tex, size, size, n_lay, row))
        if dual_tex is not None:
            staged.append(self._encode_dual(cpass, req, uniform, dual_tex))
        cpass.end()
        for staging, tex, width, height, n_lay, row in staged:
            encoder.copy_buffer_to_texture(
                {"buffer": staging, "offset": 0, "bytes_per_row": row,
                 "rows_per_image": height},
                {"texture": tex, "mip_level": 0, "origin": (0, 0, 0)},
                (width, height, n_lay))
        return BakeRecording(m_tex, n_tex, (uniform, *(s[0] for s in staged)), dual_tex)

    def _encode_dual(self, cpass: Any, req: BakeRequest, uniform: Any, tex: Any) -> tuple:
        """The ``bake_dual`` dispatch: one invocation per θ texel (entry_bake_dual.wgsl)."""
        wgpu = gpu.import_wgpu()
        device = gpu.get_device()
        rows = len(dual_model.DUAL_ROWS)
        pipeline = gpu.compute_pipeline(wgsl.source(DUAL_SHADER), "mw_bake_dual",
                                        self.constants(req, "dual"), label=DUAL_SHADER)
        row = _row_bytes(req.dual_size, req.format)
        staging = device.create_buffer(label="LutBakePass.staging (lut_dual)", size=row * rows,
                                       usage=wgpu.BufferUsage.STORAGE
                                       | wgpu.BufferUsage.COPY_SRC)
        bind = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
            {"binding": 0, "resource": {"buffer": uniform}},
            {"binding": 1, "resource": {"buffer": staging}},
        ])
        cpass.set_pipeline(pipeline)
        cpass.set_bind_group(0, bind)
        gpu.dispatch(cpass, -(-req.dual_size // DUAL_WORKGROUP[0]), 1)
        return staging, tex, req.dual_size, rows, 1, row


_responses: dict[tuple, tuple[Any, Any]] = {}


def bake_dual_response(dual_texture: Any, params: MarschnerParams) -> Any:
    """``bake_dual_response``: the 3d texture ``lut_dual_response`` (W × W ×
    ``dual.RESPONSE_N_SLICES``, ``RESPONSE_FORMAT``; ``entry_bake_dual_response.wgsl``) baked
    from the 2d table ``dual_texture`` (``lut_dual``, W × 9) of ``params``. Cached by the
    table object and the parameters' content hash (the cache holds the table, so its id stays
    its own); submitted at once."""
    wgpu = gpu.import_wgpu()
    device = gpu.get_device()
    key = (id(device), id(dual_texture), params.content_hash)
    hit = _responses.get(key)
    if hit is not None and hit[0] is dual_texture:
        return hit[1]
    width = int(dual_texture.size[0])
    slices = dual_model.RESPONSE_N_SLICES
    const = {"MW_LUT_WIDTH": width, "MW_LUT_HEIGHT": width,
             "MW_WG_X": WORKGROUP_SIZE[0], "MW_WG_Y": WORKGROUP_SIZE[1],
             "MW_OUTPUT_F16": RESPONSE_FORMAT == "rgba16float",
             "MW_DUAL_RESPONSE_SLICES": slices}
    pipeline = gpu.compute_pipeline(wgsl.source(RESPONSE_SHADER), "mw_bake_dual_response",
                                    const, label=RESPONSE_SHADER)
    row = _row_bytes(width, RESPONSE_FORMAT)
    staging = device.create_buffer(label="bake_dual_response.staging",
                                   size=row * width * slices,
                                   usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    uniform = device.create_buffer_with_data(
        label="bake_dual_response.MwMarschnerParams",
        data=marschner_params_array(params).tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    tex = device.create_texture(label="lut_dual_response", size=(width, width, slices),
                                format=RESPONSE_FORMAT, dimension="3d", mip_level_count=1,
                                usage=wgpu.TextureUsage.TEXTURE_BINDING
                                | wgpu.TextureUsage.COPY_DST | wgpu.TextureUsage.COPY_SRC)
    bind = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": {"buffer": uniform}},
        {"binding": 1, "resource": {"buffer": staging}},
        {"binding": 2, "resource": dual_texture.create_view(dimension="2d")},
    ])
    encoder = device.create_command_encoder(label="bake_dual_response")
    cpass = encoder.begin_compute_pass(label="bake_dual_response")
    cpass.set_pipeline(pipeline)
    cpass.set_bind_group(0, bind)
    gpu.dispatch(cpass, -(-width // WORKGROUP_SIZE[0]), -(-width // WORKGROUP_SIZE[1]), slices)
    cpass.end()
    encoder.copy_buffer_to_texture(
        {"buffer": staging, "offset": 0, "bytes_per_row": row, "rows_per_image": width},
        {"texture": tex, "mip_level": 0, "origin": (0, 0, 0)}, (width, width, slices))
    device.queue.submit([encoder.finish()])
    if len(_responses) > 8:
        _responses.clear()
    _responses[key] = (dual_texture, tex)
    return tex
