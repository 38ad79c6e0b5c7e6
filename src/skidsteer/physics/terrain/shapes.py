"""Analytic terrains a user needs without a file: a step (a sill or a ledge), bumps and a ramp.

World frame (REP-103, z up), m and rad. The step and the ramp are profiles along a horizontal
direction ``direction`` (rad from world +x): ``s = x cos θ + y sin θ − distance`` (m), constant
across it. Their shapes and the derivations of their arcs are in
:mod:`skidsteer.physics.terrain.kernel` (:func:`~skidsteer.physics.terrain.kernel.step_profile`,
:func:`~skidsteer.physics.terrain.kernel.ramp_profile`). Every shape is C¹ (heights and normals
continuous).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...vehicle import ParameterError
from . import kernel as _k
from .base import FrictionMap, Terrain, finite, friction_fields


@dataclass(frozen=True)
class Step(Terrain):
    """A step of ``rise`` h (m; the TOML key is ``height``) whose face's mid-height is
    ``distance`` (m) along ``direction`` (rad): flat ground z = 0 before it, z = h after it;
    a sill (it comes back down) when ``width`` (m, between the two faces' mid-heights) is > 0,
    a ledge when 0.

    The face rises at ``face_angle`` (rad, < 90°: a height field has no vertical face); its
    foot and its top edge are circular arcs of ``edge_radius`` (m), so the normal turns
    continuously over the edge. Defaults: 1 cm edge radius, an 80° face: a wheel of radius
    r meets an 80° face only above r(1 − cos 80°) = 0.83 r, so below that it rolls onto the top
    edge as it would onto a vertical sill's.
    """

    rise: float
    distance: float = 1.0
    direction: float = 0.0
    edge_radius: float = 0.01
    face_angle: float = math.radians(80.0)
    width: float = 0.0
    friction_map: FrictionMap | None = None

    def __post_init__(self) -> None:
        h = finite(self.rise, "terrain.height", "m", positive=True)
        finite(self.distance, "terrain.distance", "m")
        finite(self.direction, "terrain.direction", "rad")
        rho = finite(self.edge_radius, "terrain.edge_radius", "m", positive=True)
        phi = finite(self.face_angle, "terrain.face_angle", "rad")
        if not 0 < phi < math.pi / 2:
            raise ParameterError(f"terrain.face_deg = {math.degrees(phi):.6g}: must be in "
                                 "(0, 90) degrees (a height field has no vertical face)")
        if 2 * rho * (1 - math.cos(phi)) > h:
            raise ParameterError(
                f"terrain.edge_radius = {rho:g} m: too large for height {h:g} m and a "
                f"{math.degrees(phi):.6g} deg face; must be <= "
                f"{h / (2 * (1 - math.cos(phi))):.6g} m (the two edge arcs must fit in the face)")
        w = finite(self.width, "terrain.width", "m", nonnegative=True)
        if w > 0 and w < self.footprint():
            raise ParameterError(f"terrain.width = {w:g} m: must be 0 (a ledge) or >= "
                                 f"{self.footprint():.6g} m (one face's horizontal run, arcs "
                                 "included)")

    def footprint(self) -> float:
        """Horizontal run of one face from its foot to the top of its edge arc, m."""
        phi, rho = self.face_angle, self.edge_radius
        return ((self.rise - 2 * rho * (1 - math.cos(phi))) / math.tan(phi)
                + 2 * rho * math.sin(phi))

    def grid(self, mu_nominal: float | None = None) -> _k.TerrainGrid:
        return _k.make_grid(_k.STEP, cx=math.cos(self.direction), cy=math.sin(self.direction),
                            prm=[self.distance, self.rise, self.edge_radius, self.face_angle,
                                 self.width], **friction_fields(self, mu_nominal))

    def describe(self) -> str:
        kind = f"sill {self.width:g} m wide" if self.width > 0 else "ledge"
        return (f"step {self.rise:g} m ({kind}) at {self.distance:g} m along "
                f"{math.degrees(self.direction):.6g} deg, edge radius {self.edge_radius:g} m")


@dataclass(frozen=True)
class Ramp(Terrain):
    """Flat ground, then a slope of ``slope`` (rad, negative: down) along ``direction`` (rad),
    the two lines meeting ``distance`` (m) along it, joined by a circular arc of ``radius``
    (m) tangent to both (it starts ``radius·tan(|slope|/2)`` before the meeting point)."""

    slope: float
    distance: float = 1.0
    direction: float = 0.0
    radius: float = 1.0
    friction_map: FrictionMap | None = None

    def __post_init__(self) -> None:
        a = finite(self.slope, "terrain.slope", "rad")
        if not abs(a) < math.pi / 2:
            raise ParameterError(f"terrain.slope_deg = {math.degrees(a):.6g}: must be in "
                                 "(-90, 90) degrees")
        finite(self.distance, "terrain.distance", "m")
        finite(self.direction, "terrain.direction", "rad")
        finite(self.radius, "terrain.radius", "m", positive=True)

    def grid(self, mu_nominal: float | None = None) -> _k.TerrainGrid:
        return _k.make_grid(_k.RAMP, cx=math.cos(self.direction), cy=math.sin(self.direction),
                            prm=[self.distance, math.tan(self.slope), self.radius],
                            **friction_fields(self, mu_nominal))

    def describe(self) -> str:
        return (f"ramp to {math.degrees(self.slope):.6g} deg at {self.distance:g} m along "
                f"{math.degrees(self.direction):.6g} deg, transition radius {self.radius:g} m")


@dataclass(frozen=True, eq=False)
class Bumps(Terrain):
    """A sum of plane waves ``z = Σ a_k cos(kx_k x + ky_k y + φ_k)``: ``waves`` rows
    (kx rad/m, ky rad/m, a m, φ rad). Build it with :meth:`sine` or :meth:`random`."""

    waves: np.ndarray
    label: str = "bumps"
    friction_map: FrictionMap | None = None

    def __post_init__(self) -> None:
        w = np.asarray(self.waves, dtype=float)
        if w.ndim != 2 or w.shape[1] != 4 or w.shape[0] < 1 or not np.all(np.isfinite(w)):
            raise ParameterError(f"terrain.waves: shape {w.shape}; must be (n >= 1, 4) finite "
                                 "rows (kx, ky, amplitude, phase)")
        object.__setattr__(self, "waves", w)

    @classmethod
    def sine(cls, height: float, wavelength: float, **kw) -> Bumps:
        """Egg crate ``z = height · sin(2πx/λ) sin(2πy/λ)`` (m): peaks ``height`` up, troughs
        ``height`` down, ``λ = wavelength`` (m); as waves, ``sin a sin b =
        ½[cos(a − b) − cos(a + b)]``."""
        h = finite(height, "terrain.height", "m", positive=True)
        k = 2 * math.pi / finite(wavelength, "terrain.wavelength", "m", positive=True)
        return cls(np.array([[k, -k, h / 2, 0.0], [k, k, h / 2, math.pi]]),
                   label=f"sine bumps {h:g} m, wavelength {wavelength:g} m", **kw)

    @classmethod
    def random(cls, height: float, wavelength: float, seed: int = 0, components: int = 24,
               **kw) -> Bumps:
        """Random ground of RMS height ``height`` (m): ``components`` waves of equal amplitude
        ``height·√(2/n)`` (each cos has mean square a²/2), directions uniform, wavelengths
        log-uniform in [λ/2, 2λ] (λ = ``wavelength``, m), phases uniform, from ``seed``
        (numpy's default generator: the same seed gives the same ground)."""
        h = finite(height, "terrain.height", "m", positive=True)
        lam = finite(wavelength, "terrain.wavelength", "m", positive=True)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ParameterError(f"terrain.seed = {seed!r}: must be an integer >= 0")
        if isinstance(components, bool) or not isinstance(components, int) or components < 1:
            raise ParameterError(f"terrain.components = {components!r}: must be an integer "
                                 ">= 1")
        rng = np.random.default_rng(seed)
        theta = rng.uniform(0, 2 * math.pi, components)
        k = 2 * math.pi / (lam * np.exp(rng.uniform(math.log(0.5), math.log(2.0), components)))
        phase = rng.uniform(0, 2 * math.pi, components)
        a = np.full(components, h * math.sqrt(2.0 / components))
        return cls(np.column_stack([k * np.cos(theta), k * np.sin(theta), a, phase]),
                   label=f"random bumps RMS {h:g} m, wavelength {lam:g} m, seed {seed}", **kw)

    def grid(self, mu_nominal: float | None = None) -> _k.TerrainGrid:
        return _k.make_grid(_k.BUMPS, waves=self.waves, **friction_fields(self, mu_nominal))

    def describe(self) -> str:
        return self.label
