"""What every terrain is: a height field with a unit normal and a friction coefficient per point
(world frame, REP-103, z up; m). The vectorised methods loop over the scalar kernel
(:func:`skidsteer.physics.terrain.kernel.surface`), so a model that calls the kernel and a plot that calls
:meth:`Terrain.height` see the same ground."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...vehicle import ParameterError
from . import kernel as _k


def finite(value, field: str, unit: str, *, positive: bool = False,
           nonnegative: bool = False) -> float:
    """``value`` as a float, or a ParameterError naming ``field``, the value and what is allowed."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{field} = {value!r}: must be a finite number ({unit})")
    if positive and not value > 0:
        raise ParameterError(f"{field} = {value!r}: must be > 0 ({unit})")
    if nonnegative and not value >= 0:
        raise ParameterError(f"{field} = {value!r}: must be >= 0 ({unit})")
    return float(value)


def xy_pair(value, field: str) -> tuple[float, float]:
    """A world (x, y) pair in m, e.g. ``origin = [x, y]``."""
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != 2:
        raise ParameterError(f"{field} = {value!r}: must be [x, y] in m")
    return (finite(value[0], f"{field}[0]", "m"), finite(value[1], f"{field}[1]", "m"))


def node_grid(values, field: str, *, min_nodes: int = 1) -> np.ndarray:
    """A 2-D float grid (rows along y, columns along x) with every entry finite."""
    a = np.asarray(values, dtype=float) if not isinstance(values, np.ndarray) else values
    if a.ndim != 2 or a.shape[0] < min_nodes or a.shape[1] < min_nodes:
        raise ParameterError(f"{field}: a grid of shape {a.shape} given; must be 2-D with at "
                             f"least {min_nodes}x{min_nodes} nodes (rows along y, columns "
                             "along x)")
    try:
        a = a.astype(float)
    except (TypeError, ValueError) as e:
        raise ParameterError(f"{field}: entries must be numbers ({e})") from None
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        j, i = bad[0]
        raise ParameterError(f"{field}[{j}, {i}] = {float(a[j, i])} (row {j}, column {i}; "
                             f"{len(bad)} such entries): every entry must be a finite number")
    return a


@dataclass(frozen=True, eq=False)
class FrictionMap:
    """Friction coefficient per cell: ``mu[j, i]`` (dimensionless, ≥ 0) holds over the cell
    around node ``(origin[0] + i·cell_size, origin[1] + j·cell_size)`` (m, world frame); off the
    map the vehicle's own µ holds. ``classes`` (optional) names the classes a class grid was
    made from, name -> µ (kept for the report)."""

    mu: np.ndarray
    cell_size: float
    origin: tuple[float, float] = (0.0, 0.0)
    classes: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        mu = node_grid(self.mu, "terrain.friction_map")
        neg = np.argwhere(mu < 0)
        if neg.size:
            j, i = neg[0]
            raise ParameterError(f"terrain.friction_map[{j}, {i}] = {float(mu[j, i]):g}: friction "
                                 "coefficients must be >= 0")
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "cell_size", finite(self.cell_size, "terrain.cell_size", "m",
                                                     positive=True))
        object.__setattr__(self, "origin", xy_pair(self.origin, "terrain.origin"))

    def fields(self, mu_nominal) -> dict:
        """The friction fields of :func:`~skidsteer.physics.terrain.kernel.make_grid`."""
        if mu_nominal is None:
            raise ParameterError("terrain.friction_map: building the kernel grid needs the "
                                 "vehicle's nominal µ (mu_nominal)")
        mu0 = finite(mu_nominal, "mu_nominal", "friction coefficient", positive=True)
        return {"mu": self.mu / mu0, "mx0": self.origin[0], "my0": self.origin[1],
                "mdx": self.cell_size}


class Terrain:
    """Interface of every terrain type: subclasses define :meth:`grid` and ``friction_map``."""

    friction_map: FrictionMap | None = None

    @property
    def is_plane(self) -> bool:
        """True for a plane without a friction map (what the plane models run on)."""
        return False

    def grid(self, mu_nominal: float | None = None) -> _k.TerrainGrid:
        """The kernel's arrays (:class:`~skidsteer.physics.terrain.kernel.TerrainGrid`); ``mu_nominal``
        (the vehicle's tyre µ) turns a friction map into factors µ/µ₀ and is needed only then."""
        raise NotImplementedError

    def height(self, x, y) -> np.ndarray:
        """Ground height z (m, world) at world (x, y) (arrays, broadcast)."""
        return _k.surface_many(x, y, self.grid(1.0))[0]

    def gradient(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(∂z/∂x, ∂z/∂y) at world (x, y)."""
        _, zx, zy, _, _ = _k.surface_many(x, y, self.grid(1.0))
        return zx, zy

    def normal(self, x, y) -> np.ndarray:
        """Unit upward normal (world frame), shape ``broadcast(x, y).shape + (3,)``."""
        zx, zy = self.gradient(x, y)
        k = 1.0 / np.sqrt(1.0 + zx * zx + zy * zy)
        return np.stack([-zx * k, -zy * k, k], axis=-1)

    def friction(self, x, y, nominal: float) -> np.ndarray:
        """The contact's µ at world (x, y): the friction map's, ``nominal`` where none covers
        the point."""
        return nominal * _k.surface_many(x, y, self.grid(nominal))[3]

    def covers(self, x, y) -> np.ndarray:
        """True where (x, y) is on the map (always for planes and analytic shapes)."""
        return _k.surface_many(x, y, self.grid(1.0))[4]

    def check_covers(self, x: float, y: float, what: str = "initial position") -> None:
        """ParameterError unless world (x, y) is on the map (a start pose check, before work)."""
        if not bool(self.covers(x, y)):
            raise self.off_map_error(x, y, what)

    def off_map_error(self, x: float, y: float, what: str) -> ParameterError:
        """The error for world (x, y) off the map, ``what`` naming the point."""
        return ParameterError(f"{what} (x, y) = ({x:g}, {y:g}) m is off the terrain map "
                              f"({self.describe()})")

    def describe(self) -> str:
        """One line for a person."""
        return type(self).__name__


def require_plane(terrain: Terrain, model: str) -> Terrain:
    """``terrain`` if it is a plane without a friction map, else a ParameterError: the plane
    models have one slope and one µ."""
    if not isinstance(terrain, Terrain) or not terrain.is_plane:
        what = terrain.describe() if isinstance(terrain, Terrain) else repr(terrain)
        raise ParameterError(f"terrain = {what}: model {model!r} runs on a plane with one µ "
                             "only; a heightmap, step, ramp, bumps or friction map needs the "
                             "3D body model")
    return terrain


def friction_fields(terrain: Terrain, mu_nominal) -> dict:
    """The kernel's friction fields of ``terrain`` (none without a map)."""
    fm = terrain.friction_map
    return {} if fm is None else fm.fields(mu_nominal)
