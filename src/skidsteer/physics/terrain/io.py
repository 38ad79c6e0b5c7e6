"""The ``[terrain]`` table of a scenario or terrain TOML file, and the grid files it names.

Keys (SI; degrees carry ``_deg``; paths relative to the TOML file)::

    [terrain]                          # a plane (the default: flat)
    slope_deg = 10.0
    uphill_deg = 0.0

    [terrain]                          # a heightmap
    heightmap = "ground.npy"           # .npy (2-D), .csv (a grid of numbers), or an image
    cell_size = 0.05                   # m between nodes
    origin = [0.0, -2.0]               # m, world (x, y) of node [0, 0]
    height_scale = 1.0                 # optional for .npy/.csv (default 1); for an image: the
                                       # height in m of its brightest value (required)
    friction_map = "mu.csv"            # optional: µ per node (the heightmap's shape)

    [terrain]                          # friction classes instead of a µ grid
    class_map = "classes.csv"          # integers, one per node
    [terrain.classes.ice]
    id = 1
    mu = 0.1

    [terrain]                          # analytic shapes: type = "step" | "ramp" | "bumps"
    type = "step"                      # height (m), distance (m), direction_deg, edge_radius
                                       # (m, 0.01), face_deg (80), width (m, 0 = a ledge)
    # type = "ramp"                    # slope_deg, distance (m), direction_deg, radius (m, 1)
    # type = "bumps"                   # pattern = "sine" | "random", height (m: amplitude or
                                       # RMS), wavelength (m), seed (0), components (24)

A plane or a shape may carry a ``friction_map`` or ``class_map`` too; then ``cell_size`` and
``origin`` place that grid. Grid layout: ``.npy`` and ``.csv`` are read as arrays, row ``j``
at ``y = origin[1] + j·cell_size`` (the file's first row is the lowest y); an image is a top
view, so its top row is the highest y (it is flipped on reading). Images are read with Pillow
(matplotlib's own dependency): 8- or 16-bit greyscale, value / full scale × ``height_scale``.
Every error names the key, its value and what is allowed, before any simulation starts.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ...vehicle import ParameterError, check_keys, in_file, read_toml
from .base import FrictionMap, Terrain, finite, node_grid
from .heightmap import Heightmap
from .plane import Plane, deg_to_rad
from .shapes import Bumps, Ramp, Step

IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".pgm", ".bmp")
GRID_SUFFIXES = (".npy", ".csv", *IMAGE_SUFFIXES)

_FRICTION_KEYS = {"friction_map", "class_map", "classes", "cell_size", "origin"}
KEYS = {
    "plane": {"type", "slope_deg", "uphill_deg"} | _FRICTION_KEYS,
    "heightmap": {"type", "heightmap", "height_scale"} | _FRICTION_KEYS,
    "step": {"type", "height", "distance", "direction_deg", "edge_radius", "face_deg",
             "width"} | _FRICTION_KEYS,
    "ramp": {"type", "slope_deg", "distance", "direction_deg", "radius"} | _FRICTION_KEYS,
    "bumps": {"type", "pattern", "height", "wavelength", "seed", "components"} | _FRICTION_KEYS,
}
"""Allowed keys of ``[terrain]`` per type."""


def read_grid(path: str | os.PathLike, field: str, height_scale=None) -> np.ndarray:
    """A 2-D grid of finite numbers from ``.npy``, ``.csv`` or an image (module docstring);
    ``height_scale`` multiplies it (required for an image, whose values are brightness)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in GRID_SUFFIXES:
        raise ParameterError(f"{field} = {str(p)!r}: unknown grid file type {suffix!r}; "
                             f"allowed: {list(GRID_SUFFIXES)}")
    if not p.is_file():
        raise ParameterError(f"{field} = {str(p)!r}: no such file")
    if suffix in IMAGE_SUFFIXES:
        if height_scale is None:
            raise ParameterError(f"terrain.height_scale: missing; an image ({str(p)!r}) holds "
                                 "brightness, so the height in m of its full-scale value is "
                                 "required, e.g. height_scale = 0.5")
        a = _read_image(p, field)
    else:
        try:
            a = (np.load(p, allow_pickle=False) if suffix == ".npy"
                 else np.loadtxt(p, delimiter=",", ndmin=2, dtype=float))
        except (ValueError, OSError) as e:
            raise ParameterError(f"{field} = {str(p)!r}: not a grid of numbers ({e})") from None
        if a.dtype.kind not in "fiub":
            raise ParameterError(f"{field} = {str(p)!r}: holds {a.dtype} values; must be "
                                 "numbers")
    if a.ndim != 2:
        raise ParameterError(f"{field} = {str(p)!r}: a {a.ndim}-D array of shape {a.shape}; "
                             "must be a 2-D grid (rows along y, columns along x)")
    a = node_grid(a.astype(float), field)
    if height_scale is not None:
        a = a * finite(height_scale, "terrain.height_scale", "m", positive=True)
    return a


def _read_image(p: Path, field: str) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(p) as im:
            a = np.asarray(im)
    except (UnidentifiedImageError, OSError) as e:
        raise ParameterError(f"{field} = {str(p)!r}: not a readable image ({e})") from None
    if a.ndim == 3:
        if a.shape[2] in (3, 4) and np.all(a[..., 0:1] == a[..., 1:3]):
            a = a[..., 0]
        else:
            raise ParameterError(f"{field} = {str(p)!r}: a colour image; must be greyscale "
                                 "(a heightmap image maps brightness to height)")
    # full scale: 8-bit 255, 16-bit (Pillow's "I;16" or "I") 65535; float and 1-bit as read
    full = 255.0 if a.dtype == np.uint8 else 65535.0 if a.dtype.kind in "iu" else 1.0
    return np.flipud(a.astype(float) / full)


def _friction(t: dict[str, Any], base: Path, shape) -> FrictionMap | None:
    """The friction map of table ``t`` (a µ grid or classes), or None."""
    has_mu, has_cls = "friction_map" in t, "class_map" in t
    if has_mu and has_cls:
        raise ParameterError("terrain.friction_map and terrain.class_map: give one of them")
    if "classes" in t and not has_cls:
        raise ParameterError("terrain.classes: needs terrain.class_map (the grid of class ids)")
    if not (has_mu or has_cls):
        return None
    if has_mu:
        mu = read_grid(base / _path(t, "friction_map"), "terrain.friction_map")
        classes: tuple = ()
    else:
        ids = read_grid(base / _path(t, "class_map"), "terrain.class_map")
        table = t.get("classes")
        if not isinstance(table, dict) or not table:
            raise ParameterError("terrain.classes: missing; give one [terrain.classes.NAME] "
                                 "table per class, with id (integer in class_map) and mu")
        by_id = {}
        for name, c in table.items():
            check_keys(c, f"terrain.classes.{name}", {"id", "mu"}, required=("id", "mu"))
            if isinstance(c["id"], bool) or not isinstance(c["id"], int):
                raise ParameterError(f"terrain.classes.{name}.id = {c['id']!r}: must be an "
                                     "integer (the value of its cells in class_map)")
            by_id[c["id"]] = (name, finite(c["mu"], f"terrain.classes.{name}.mu",
                                           "friction coefficient", nonnegative=True))
        mu = np.empty_like(ids)
        for v in np.unique(ids):
            if v not in by_id:
                j, i = np.argwhere(ids == v)[0]
                raise ParameterError(f"terrain.class_map[{j}, {i}] = {v:g}: no class has this "
                                     f"id; the classes' ids are {sorted(by_id)}")
            mu[ids == v] = by_id[v][1]
        classes = tuple((n, m) for n, m in by_id.values())
    if shape is not None and mu.shape != shape:
        key = "friction_map" if has_mu else "class_map"
        raise ParameterError(f"terrain.{key}: shape {mu.shape} (rows, columns); must be the "
                             f"heightmap's {shape}")
    if "cell_size" not in t:
        raise ParameterError("terrain.cell_size: missing (m between the friction grid's nodes)")
    return FrictionMap(mu, t["cell_size"], t.get("origin", (0.0, 0.0)), classes)


def _path(t, key) -> str:
    v = t[key]
    if not isinstance(v, str) or not v:
        raise ParameterError(f"terrain.{key} = {v!r}: must be a file name (a string, relative "
                             "to the TOML file)")
    return v


def _deg(t, key, default=0.0) -> float:
    return deg_to_rad(t.get(key, default), f"terrain.{key}")


def from_table(t: dict[str, Any], base_dir: str | os.PathLike = ".") -> Terrain:
    """The terrain of a ``[terrain]`` table (module docstring); paths relative to ``base_dir``."""
    if not isinstance(t, dict):
        raise ParameterError(f"terrain: expected a table, got {type(t).__name__} {t!r}")
    base = Path(base_dir)
    kind = t.get("type", "heightmap" if "heightmap" in t else "plane")
    if kind not in KEYS:
        raise ParameterError(f"terrain.type = {kind!r}: must be one of {sorted(KEYS)}")
    check_keys(t, "terrain", KEYS[kind])
    if kind == "heightmap":
        if "heightmap" not in t:
            raise ParameterError("terrain.heightmap: missing (a .npy, .csv or image file)")
        if "cell_size" not in t:
            raise ParameterError("terrain.cell_size: missing (m between the heightmap's nodes)")
        z = read_grid(base / _path(t, "heightmap"), "terrain.heightmap", t.get("height_scale"))
        fm = _friction(t, base, z.shape)
        return Heightmap(z, t["cell_size"], t.get("origin", (0.0, 0.0)), friction_map=fm)
    for key in ("cell_size", "origin"):
        if key in t and not ("friction_map" in t or "class_map" in t):
            raise ParameterError(f"terrain.{key}: only with a heightmap or a friction map")
    fm = _friction(t, base, None)
    if kind == "plane":
        return Plane(_deg(t, "slope_deg"), _deg(t, "uphill_deg"), friction_map=fm)
    if kind == "step":
        if "height" not in t:
            raise ParameterError("terrain.height: missing (m, the step's height)")
        return Step(t["height"], distance=t.get("distance", 1.0),
                    direction=_deg(t, "direction_deg"), edge_radius=t.get("edge_radius", 0.01),
                    face_angle=_deg(t, "face_deg", 80.0), width=t.get("width", 0.0),
                    friction_map=fm)
    if kind == "ramp":
        if "slope_deg" not in t:
            raise ParameterError("terrain.slope_deg: missing (the ramp's slope, degrees)")
        return Ramp(_deg(t, "slope_deg"), distance=t.get("distance", 1.0),
                    direction=_deg(t, "direction_deg"), radius=t.get("radius", 1.0),
                    friction_map=fm)
    pattern = t.get("pattern", "random")
    for key in ("height", "wavelength"):
        if key not in t:
            raise ParameterError(f"terrain.{key}: missing (m, the bumps' {key})")
    if pattern == "sine":
        for key in ("seed", "components"):
            if key in t:
                raise ParameterError(f"terrain.{key}: only with pattern = 'random'")
        return Bumps.sine(t["height"], t["wavelength"], friction_map=fm)
    if pattern == "random":
        return Bumps.random(t["height"], t["wavelength"], seed=t.get("seed", 0),
                            components=t.get("components", 24), friction_map=fm)
    raise ParameterError(f"terrain.pattern = {pattern!r}: must be 'sine' or 'random'")


def load_terrain(source, base_dir: str | os.PathLike = ".") -> Terrain:
    """A terrain from a ``[terrain]`` table (a dict, paths relative to ``base_dir``) or from a
    TOML file with one (paths relative to the file); errors name the file."""
    if isinstance(source, dict):
        return from_table(source, base_dir)
    data = read_toml(source, "terrain")
    with in_file(source, "terrain"):
        check_keys(data, "terrain file", {"terrain"}, required=("terrain",))
        return from_table(data["terrain"], Path(source).parent)
