"""Hair geometry: the strand model, the Cem Yuksel HAIR file format, and strand generators.

Modules
-------
``model``
    ``HairModel``: polyline strands stored flat, root first; validation, tangents, the
    strand radius with its tip taper (``point_radius``), the line-strip index buffer,
    bounds, subsets.
``hairfile``
    The HAIR format [Y]: ``HAIR_FLAG_*``, the header, ``encode_hair``/``decode_hair`` and
    ``read_hair``/``write_hair``.
``usd``
    USD ``BasisCurves`` in and out through usd-core (the ``[usd]`` extra): ``read_usd``,
    ``write_usd``, ``usd_stage_info``, ``read_usd_mesh`` (a head from a stage's Mesh prim,
    ``head.mesh = "groom.usda#/head"``) (``docs/usd.md``). ``HairModel.load``/``save`` pick
    HAIR or USD by the file's suffix.
``generate``
    ``sample_scalp``, ``grow_strands``, ``mesh_collider`` and ``generate_hair``.
``styles``
    The named hairstyles: ``GroomStyle`` (the groom's controls) and ``STYLES``.
``groom``
    ``groom_hair``: a style grown inside the hairline, from simulated guides and
    interpolated children (``sample_hairline_scalp``, ``simulate_guides``).
``head``
    Bundled assets (``asset_path``, ``HEAD_MESH``, ``DEFAULT_HAIR``), ``load_head_mesh``,
    ``vertex_normals``, and the head coordinates of the hairline and the colliders.
``cross_section``
    The fibre cross-section frame of the analytic shading path (``vertex_axes``).

Every name below is importable from ``marschner_wgpu.hair`` itself. The decisions at the
edges (degenerate strands, what the reader refuses, how the writer picks flags, the growth
model, how the assets were made) are written down in ``docs/hair.md``.

References
----------
[Y] Cem Yuksel, "HAIR model file format", http://www.cemyuksel.com/research/hairmodels/.
"""

from __future__ import annotations

from marschner_wgpu.hair.generate import (
    Seed,
    Style,
    generate_hair,
    grow_strands,
    mesh_collider,
    sample_scalp,
)
from marschner_wgpu.hair.groom import groom_hair, sample_hairline_scalp, simulate_guides
from marschner_wgpu.hair.hairfile import (
    HAIR_FLAG_COLORS,
    HAIR_FLAG_POINTS,
    HAIR_FLAG_SEGMENTS,
    HAIR_FLAG_THICKNESS,
    HAIR_FLAG_TRANSPARENCY,
    HAIR_HEADER_SIZE,
    PathLike,
    decode_hair,
    encode_hair,
    read_hair,
    write_hair,
)
from marschner_wgpu.hair.head import (
    DEFAULT_HAIR,
    HEAD_MESH,
    HEAD_SCALP_CONE,
    asset_path,
    load_default_hair,
    load_head_mesh,
    vertex_normals,
)
from marschner_wgpu.hair.model import FALLBACK_TANGENT, PRIMITIVE_RESTART, HairModel
from marschner_wgpu.hair.usd import (
    USD_SUFFIXES,
    is_usd_path,
    read_usd,
    read_usd_mesh,
    split_prim_path,
    usd_stage_info,
    write_usd,
)
from marschner_wgpu.hair.styles import STYLE_NAMES, STYLES, GroomStyle

__all__ = [
    "DEFAULT_HAIR",
    "FALLBACK_TANGENT",
    "HAIR_FLAG_COLORS",
    "HAIR_FLAG_POINTS",
    "HAIR_FLAG_SEGMENTS",
    "HAIR_FLAG_THICKNESS",
    "HAIR_FLAG_TRANSPARENCY",
    "HAIR_HEADER_SIZE",
    "HEAD_MESH",
    "HEAD_SCALP_CONE",
    "PRIMITIVE_RESTART",
    "STYLES",
    "STYLE_NAMES",
    "GroomStyle",
    "HairModel",
    "PathLike",
    "USD_SUFFIXES",
    "Seed",
    "Style",
    "asset_path",
    "decode_hair",
    "encode_hair",
    "generate_hair",
    "groom_hair",
    "grow_strands",
    "is_usd_path",
    "load_default_hair",
    "load_head_mesh",
    "mesh_collider",
    "read_hair",
    "read_usd",
    "read_usd_mesh",
    "sample_hairline_scalp",
    "sample_scalp",
    "simulate_guides",
    "split_prim_path",
    "usd_stage_info",
    "vertex_normals",
    "write_hair",
    "write_usd",
]
