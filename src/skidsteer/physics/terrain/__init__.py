"""Terrain: the ground a model runs on, behind one interface (:class:`Terrain`): height z(x, y),
unit normal and the contact's friction coefficient at a point, vectorised, and the same as flat
arrays plus one scalar function for compiled models (:mod:`skidsteer.physics.terrain.kernel`).

Types: :class:`Plane` (the inclined plane of the plane models), :class:`Heightmap` (a grid,
bicubic), the analytic :class:`Step`, :class:`Bumps` and :class:`Ramp`, each with an optional
:class:`FrictionMap`. Frames REP-103 (world z up), SI units; non-SI inputs (degrees) only at the
file edge (:mod:`skidsteer.physics.terrain.io`). docs/terrain.md is the user's page.
"""

from .base import FrictionMap, Terrain
from .heightmap import Heightmap
from .io import load_terrain
from .kernel import TerrainGrid, surface, unit_normal
from .plane import FLAT, Plane, deg_to_rad
from .shapes import Bumps, Ramp, Step

__all__ = ["FLAT", "Bumps", "FrictionMap", "Heightmap", "Plane", "Ramp", "Step", "Terrain",
           "TerrainGrid", "deg_to_rad", "load_terrain", "surface", "unit_normal"]
