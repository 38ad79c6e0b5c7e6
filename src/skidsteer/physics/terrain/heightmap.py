"""A heightmap: ground heights on a regular grid, interpolated bicubically (Keys' cubic
convolution, C¹; :mod:`skidsteer.physics.terrain.kernel` says why).

Grid layout (world frame, REP-103, z up; m): ``z[j, i]`` is the height of the node at
``(origin[0] + i·cell_size, origin[1] + j·cell_size)``: rows along y, columns along x, row 0 at
the lowest y. The map covers the rectangle of its nodes. Heights are world z in m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...vehicle import ParameterError
from . import kernel as _k
from .base import FrictionMap, Terrain, finite, friction_fields, node_grid, xy_pair


@dataclass(frozen=True, eq=False)
class Heightmap(Terrain):
    """Heights ``z`` (ny, nx ≥ 3; m) on nodes ``cell_size`` (m) apart from ``origin`` (m, world
    position of node [0, 0]); ``friction_map`` optional (any grid; from a TOML file it has the
    heightmap's shape, cell size and origin)."""

    z: np.ndarray
    cell_size: float
    origin: tuple[float, float] = (0.0, 0.0)
    friction_map: FrictionMap | None = None

    def __post_init__(self) -> None:
        z = node_grid(self.z, "terrain.heightmap", min_nodes=3)  # a copy (astype)
        z.flags.writeable = False  # grid() keeps what it builds from it
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "cell_size", finite(self.cell_size, "terrain.cell_size", "m",
                                                     positive=True))
        object.__setattr__(self, "origin", xy_pair(self.origin, "terrain.origin"))
        if self.friction_map is not None and not isinstance(self.friction_map, FrictionMap):
            raise ParameterError(f"terrain.friction_map = {self.friction_map!r}: must be a "
                                 "skidsteer.physics.terrain.FrictionMap")

    @property
    def shape(self) -> tuple[int, int]:
        return self.z.shape

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the map, m."""
        ny, nx = self.z.shape
        x0, y0 = self.origin
        return (x0, x0 + (nx - 1) * self.cell_size, y0, y0 + (ny - 1) * self.cell_size)

    def curvature(self) -> float:
        """The largest second difference of the kernel's (padded) nodes along x or y over the
        cell size squared (1/m): the bicubic's curvature is of that size. Computed once and
        kept, as :meth:`grid` (every run of a model on any terrain asks for it)."""
        if "_curvature" not in self.__dict__:  # frozen: set once through the instance dict
            z = np.asarray(self.grid(1.0).z)
            dxx = np.abs(np.diff(z, 2, axis=1)).max(initial=0.0)
            dyy = np.abs(np.diff(z, 2, axis=0)).max(initial=0.0)
            self.__dict__["_curvature"] = float(max(dxx, dyy)) / self.cell_size ** 2
        return self.__dict__["_curvature"]

    def node_xy(self) -> tuple[np.ndarray, np.ndarray]:
        """World x (nx,) and y (ny,) of the nodes, m."""
        ny, nx = self.z.shape
        return (self.origin[0] + self.cell_size * np.arange(nx),
                self.origin[1] + self.cell_size * np.arange(ny))

    def grid(self, mu_nominal: float | None = None) -> _k.TerrainGrid:
        """Built once per µ that matters (any without a friction map) and kept: a run asks
        for it to check the start, to build the model's parameters and to stand the body on
        the ground, and the padding copies the whole map."""
        key = None if self.friction_map is None else mu_nominal
        kept = self.__dict__.setdefault("_grids", {})  # frozen: the dict itself, not a field
        if key not in kept:
            kept[key] = self._build_grid(mu_nominal)
        return kept[key]

    def _build_grid(self, mu_nominal: float | None) -> _k.TerrainGrid:
        ny, nx = self.z.shape
        return _k.make_grid(_k.GRID, z=_k.pad_keys(self.z), x0=self.origin[0],
                            y0=self.origin[1], dx=self.cell_size, nx=nx, ny=ny,
                            **friction_fields(self, mu_nominal))

    def describe(self) -> str:
        x0, x1, y0, y1 = self.extent
        return (f"heightmap {self.z.shape[1]}x{self.z.shape[0]} nodes, cell "
                f"{self.cell_size:g} m, x in [{x0:g}, {x1:g}] m, y in [{y0:g}, {y1:g}] m")

    @classmethod
    def sample(cls, terrain: Terrain, cell_size: float, extent, **kw) -> Heightmap:
        """``terrain``'s heights sampled on nodes ``cell_size`` apart over ``extent`` =
        (x_min, x_max, y_min, y_max), m (a tilted or bumpy heightmap from an analytic one)."""
        x0, x1, y0, y1 = extent
        xs = x0 + cell_size * np.arange(round((x1 - x0) / cell_size) + 1)
        ys = y0 + cell_size * np.arange(round((y1 - y0) / cell_size) + 1)
        xx, yy = np.meshgrid(xs, ys)
        return cls(terrain.height(xx, yy), cell_size, (x0, y0), **kw)
