"""The inclined plane given by its slope and uphill direction (flat is slope 0).

Frames (REP-103, z up). World W is fixed, z against gravity. The plane frame P is the world
frame tilted by the smallest rotation that takes world z onto the plane's normal:
``R_WP = Rz(β) Ry(−α) Rz(−β)`` with slope ``α`` and uphill azimuth ``β`` (angle of the uphill
direction from world x, counter-clockwise). For ``α = 0`` P coincides with W, so plane
coordinates and headings on flat ground are world coordinates and yaw.

The robot moves in P: CG at plane coordinates (x, y), height ``h`` along the normal, heading
``ψ`` about the normal, measured from plane x. Its attitude is ``R_WB = R_WP Rz(ψ)``, so roll
and pitch follow the heading: facing uphill on a 10° plane gives pitch −10° (REP-103 pitch is
nose-down positive), facing across it gives roll ±10°.

Gravity in body axes (derivation): ``g_B = Rz(ψ)ᵀ R_WPᵀ (0, 0, −g)`` and
``R_WPᵀ e_z = Rz(β) Ry(α) e_z = (sin α cos β, sin α sin β, cos α)``, hence with
``δ = ψ − β`` (heading relative to uphill)::

    g_B = (−g sin α cos δ,  g sin α sin δ,  −g cos α)

The thesis (3.1) instead fixes pitch at the slope angle, which is right only for straight
runs up or down the fall line.

As a height field (:mod:`skidsteer.physics.terrain.kernel`): the plane passes through the world origin
with upward normal ``n = R_WP e_z = (−sin α cos β, −sin α sin β, cos α)``, so
``z = tan α (x cos β + y sin β)``, exactly (a plane code path, not rasterised).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...vehicle import ParameterError
from ..frames import rot_y, rot_z
from . import kernel as _k
from .base import FrictionMap, Terrain, friction_fields


@dataclass(frozen=True)
class Plane(Terrain):
    """Inclined plane through the world origin.

    Attributes
    ----------
    slope : float
        ``α``, inclination to the horizontal, rad, in ``(−π/2, π/2)``. The ground rises by
        ``tan α`` per metre travelled horizontally along ``uphill``; a negative slope descends
        that way (the thesis's "−10° plane": a robot at heading 0 faces downhill).
    uphill : float
        ``β``, azimuth of the uphill direction in the world x–y plane, rad (0 = world +x).
    friction_map : FrictionMap, optional
        µ per cell (a patch of ice in a turn); the plane models refuse it (they have one µ),
        the 3D body runs on it.
    """

    slope: float = 0.0
    uphill: float = 0.0
    friction_map: FrictionMap | None = None

    def __post_init__(self) -> None:
        for name in ("slope", "uphill"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"terrain.{name} = {v!r}: must be a finite number (rad)")
        if not abs(self.slope) < math.pi / 2:
            raise ParameterError(
                f"terrain.slope = {math.degrees(self.slope):.6g} deg: must be in (-90, 90) deg")

    @classmethod
    def from_degrees(cls, slope_deg: float = 0.0, uphill_deg: float = 0.0) -> Plane:
        """Plane from a slope and uphill azimuth in degrees (the edge conversion)."""
        return cls(slope=deg_to_rad(slope_deg, "terrain.slope_deg"),
                   uphill=deg_to_rad(uphill_deg, "terrain.uphill_deg"))

    @property
    def slope_deg(self) -> float:
        return math.degrees(self.slope)

    def rotation(self) -> np.ndarray:
        """``R_WP``: plane axes expressed in world axes (3×3)."""
        return rot_z(self.uphill) @ rot_y(-self.slope) @ rot_z(-self.uphill)

    def gravity_body(self, heading: float, g: float) -> tuple[float, float, float]:
        """Gravity (m/s²) in body axes for in-plane heading ``heading`` (rad); see module doc."""
        d = heading - self.uphill
        sa = math.sin(self.slope)
        return (-g * sa * math.cos(d), g * sa * math.sin(d), -g * math.cos(self.slope))

    @property
    def is_plane(self) -> bool:
        return self.friction_map is None

    def grid(self, mu_nominal: float | None = None) -> _k.TerrainGrid:
        t = math.tan(self.slope)
        return _k.make_grid(_k.PLANE, gx=t * math.cos(self.uphill), gy=t * math.sin(self.uphill),
                            **friction_fields(self, mu_nominal))

    def describe(self) -> str:
        ice = ", with a friction map" if self.friction_map is not None else ""
        return (f"plane, slope {self.slope_deg:.6g} deg, uphill "
                f"{math.degrees(self.uphill):.6g} deg{ice}")


FLAT = Plane()


def deg_to_rad(value: float, field: str) -> float:
    """Degrees to radians, rejecting non-numbers and non-finite values with the field's name."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{field} = {value!r}: must be a finite number (degrees)")
    return math.radians(value)
