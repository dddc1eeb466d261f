"""Named hairstyles: the controls of the groom generator (``GroomStyle``) and the presets
``STYLES`` that ``hair.style = "<name>"`` picks in a scene (``hair.groom.groom_hair`` grows
them). Each preset is described, with its picture, in ``docs/hair.md`` (Hairstyles).

Lengths are in head units (the bundled head's radius ≈ 1, i.e. ≈ 10 cm); ``curl_frequency``
is in periods per unit of strand length.
"""

from __future__ import annotations

import dataclasses
import math

from marschner_wgpu.errors import ArgumentError

__all__ = ["CURL_KINDS", "DEFAULT_STYLE", "STYLES", "STYLE_NAMES", "GroomStyle", "get_style"]

#: Values of ``GroomStyle.curl``: no curl, a planar wave, or a helix about the strand.
CURL_KINDS = ("none", "wave", "helix")


@dataclasses.dataclass(frozen=True)
class GroomStyle:
    """The controls of ``groom_hair``, as a hair tool has them (guides, children, clumps...).

    Attributes
    ----------
    length : float
        Guide strand length, head units (> 0).
    guides : int
        Simulated guide strands (8 to 4096); every other strand is a child interpolated
        between its three nearest guides on the same side of the parting.
    parting : float or None
        x of a parting line over the top of the head (head units, 0 = centre): hair is combed
        away from it to each side. None: combed back, no parting.
    bangs : float or None
        Front hair (near the forehead hairline) is combed forward over the forehead and cut
        at this length. None: no bangs.
    lift : float
        How steeply strands leave the scalp, 0 (combed flat along the scalp) to 1 (along the
        normal): volume at the roots.
    stiffness : float
        Bending stiffness near the root, 0 to 1: how much of its combed direction a strand
        keeps against gravity over its first quarter.
    gravity : float
        Gravity in the guide simulation, in units of the strand's weight (≥ 0).
    clump : float
        How far, 0 to 1, children are pulled toward their clump's guide at the tip.
    clump_shape : float
        Exponent of the pull along the strand (t**clump_shape, t = 0 root, 1 tip; > 0).
    curl : {"none", "wave", "helix"}
    curl_radius : float
        Wave amplitude or helix radius, head units (≥ 0).
    curl_frequency : float
        Periods per unit length (≥ 0).
    frizz : float
        Random displacement of the points, head units at the tip (growing as t**1.5; ≥ 0).
    length_variation : float
        Children are cut to (1 − length_variation·u) of their length, u uniform (0 to < 1).
    cut_y : float or None
        Height (head y) below which strands are cut: a blunt cut such as a bob's. None: none.
    """

    length: float = 2.0
    guides: int = 300
    parting: float | None = 0.0
    bangs: float | None = None
    lift: float = 0.25
    stiffness: float = 0.5
    gravity: float = 1.0
    clump: float = 0.3
    clump_shape: float = 1.0
    curl: str = "none"
    curl_radius: float = 0.0
    curl_frequency: float = 0.0
    frizz: float = 0.0
    length_variation: float = 0.15
    cut_y: float | None = None

    def __post_init__(self) -> None:
        def real(name: str, lo: float, hi: float = math.inf, lo_open: bool = False) -> None:
            v = getattr(self, name)
            ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            ok = ok and (v > lo if lo_open else v >= lo) and v <= hi
            if not ok:
                span = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
                raise ArgumentError(f"GroomStyle.{name}: expected a finite number in {span}, "
                                    f"found {v!r}")
            object.__setattr__(self, name, float(v))

        real("length", 0.0, 100.0, lo_open=True)
        for name in ("lift", "stiffness", "clump"):
            real(name, 0.0, 1.0)
        real("gravity", 0.0, 100.0)
        real("clump_shape", 0.0, 100.0, lo_open=True)
        real("curl_radius", 0.0, 10.0)
        real("curl_frequency", 0.0, 1000.0)
        real("frizz", 0.0, 10.0)
        real("length_variation", 0.0, 0.95)
        for name in ("parting", "cut_y"):
            if getattr(self, name) is not None:
                real(name, -100.0, 100.0)
        if self.bangs is not None:
            real("bangs", 0.0, 100.0, lo_open=True)
        if isinstance(self.guides, bool) or not isinstance(self.guides, int) or not (
                8 <= self.guides <= 4096):
            raise ArgumentError(f"GroomStyle.guides: expected an integer in [8, 4096], found "
                                f"{self.guides!r}")
        if self.curl not in CURL_KINDS:
            raise ArgumentError(f"GroomStyle.curl: expected one of {', '.join(CURL_KINDS)}, "
                                f"found {self.curl!r}")

    def replace(self, **changes: object) -> GroomStyle:
        """A copy with some controls changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


#: The named styles (``hair.style``). Heights refer to the bundled head: chin at y ≈ −0.9,
#: shoulders at y ≈ −1.2 (``hair.head.HEAD_COLLIDERS``).
STYLES: dict[str, GroomStyle] = {
    # Long hair parted on the left of the face (head +x), falling past the shoulders.
    "long_straight": GroomStyle(length=2.6, parting=0.22, lift=0.2, stiffness=0.45,
                                clump=0.35, clump_shape=1.5, curl="wave", curl_radius=0.006,
                                curl_frequency=1.5, frizz=0.004, length_variation=0.12),
    # A chin-length bob with soft waves, centre parting, blunt cut.
    "wavy_bob": GroomStyle(length=1.9, parting=0.0, lift=0.3, stiffness=0.55, clump=0.45,
                           clump_shape=1.2, curl="wave", curl_radius=0.045,
                           curl_frequency=2.2, frizz=0.006, length_variation=0.06,
                           cut_y=-0.85),
    # Shoulder-length ringlets with volume: helices in clumps, some frizz.
    "curly": GroomStyle(length=1.9, parting=0.1, lift=0.55, stiffness=0.7, gravity=0.7,
                        clump=0.6, clump_shape=0.7, curl="helix", curl_radius=0.07,
                        curl_frequency=4.5, frizz=0.02, length_variation=0.2),
    # A short crop combed back at the crown (a short fringe falls at the front): stiff, little
    # gravity.
    "short": GroomStyle(length=0.45, parting=None, lift=0.35, stiffness=0.85, gravity=0.5,
                        clump=0.2, frizz=0.004, length_variation=0.25),
    # Long straight hair with a fringe cut just above the eyebrows.
    "bangs": GroomStyle(length=2.4, parting=None, bangs=0.55, lift=0.25, stiffness=0.5,
                        clump=0.3, clump_shape=1.5, curl="wave", curl_radius=0.006,
                        curl_frequency=1.5, frizz=0.004, length_variation=0.1),
}
#: Names of the styles, in the order the docs show them.
STYLE_NAMES = tuple(STYLES)
#: The default scene's style.
DEFAULT_STYLE = "long_straight"


def get_style(name: str) -> GroomStyle:
    """The preset ``name``; an unknown name raises ``ArgumentError`` listing the names."""
    try:
        return STYLES[name]
    except (KeyError, TypeError):
        raise ArgumentError(f"unknown hair style {name!r}: expected one of "
                            f"{', '.join(STYLE_NAMES)}") from None
