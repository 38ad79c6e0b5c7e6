"""The terrain kernel: any terrain as flat arrays (:class:`TerrainGrid`) and one scalar function
:func:`surface` that a model's ``rhs`` calls, as plain Python or compiled by numba unchanged.

Frames and units (REP-103). World frame W, z up (against gravity); x, y, z in m. The ground is a
height field ``z = h(x, y)``; :func:`surface` returns ``h`` and its gradient ``(∂h/∂x, ∂h/∂y)``
(dimensionless), from which the unit upward normal is
``n = (−∂h/∂x, −∂h/∂y, 1) / √(1 + |∇h|²)`` (:func:`unit_normal`).

``surface(x, y, g) -> (z, dz_dx, dz_dy, mu_factor, inside)``:

* ``mu_factor``: the local friction coefficient over the vehicle's nominal one, µ(x, y) / µ₀
  (1.0 where no friction map covers the point). A model multiplies every friction coefficient of
  the contact (longitudinal and lateral alike) by it; ``µ₀`` is fixed when the grid is built
  (:func:`~skidsteer.physics.terrain.base.Terrain.grid`'s ``mu_nominal``, the vehicle's tyre µ).
* ``inside``: 1 on the map, 0 off it (a heightmap covers the rectangle of its nodes; planes and
  the analytic shapes cover everything). Off the map the height and gradient are those of the
  nearest point of the map's edge, so that a trial step of an integrator stays finite; a model
  stops with an error naming the time and position where ``inside`` is 0.

Kinds (``TerrainGrid.kind``), every one on top of the plane ``z0 + gx x + gy y``:

* :data:`PLANE` -- the plane alone, exactly (no rasterisation).
* :data:`GRID` -- a heightmap: nodes ``z[j, i]`` at ``(x0 + i dx, y0 + j dx)`` (rows along y,
  columns along x), interpolated by Keys' bicubic convolution (Catmull--Rom, a = −1/2;
  R. G. Keys, "Cubic convolution interpolation for digital image processing", IEEE Trans.
  ASSP 29(6), 1981). Why this one: it interpolates the nodes, it is C¹ (heights and gradients,
  hence normals, are continuous across cell edges; curvature is not), its error is O(dx³) in
  height and O(dx²) in gradient for a smooth ground, and it reproduces any plane (indeed any
  quadratic) exactly, so a tilted heightmap is the plane it samples. It needs a 4×4 stencil:
  the array is padded by one node on each side with Keys' cubic-preserving extrapolation
  ``f₋₁ = 3f₀ − 3f₁ + f₂`` (Keys' boundary condition), which keeps the order at the edges. A
  smoothed bilinear would be C¹ too but biases heights (smoothing shaves crests: a sill would shrink).
* :data:`STEP` -- a sill or ledge of height ``h`` across the direction ``(cx, cy)``: flat,
  a concave arc of radius ρ, a straight face at angle φ, a convex arc of radius ρ, flat on top
  (C¹: normals continuous; the rounded top edge is the edge a wheel climbs over). ``s`` (m) is the
  distance along the direction from the face's mid-height; a sill with top width ``w > 0``
  comes back down (mirror image about ``s = w/2``).
* :data:`BUMPS` -- a sum of plane waves ``Σ a cos(kx x + ky y + φ)`` (an egg-crate sine field
  or random waves drawn from a seed; :mod:`skidsteer.physics.terrain.shapes`).
* :data:`RAMP` -- flat up to ``s = −T``, a circular arc of radius R tangent to both, then the
  slope ``tan α · s`` (``s = 0`` where the two straight lines meet, ``T = R tan(|α|/2)``).

Friction map (any kind): a grid of µ factors ``mu[j, i]`` at ``(mx0 + i mdx, my0 + j mdx)``,
constant over each cell around its node (nearest node: a class boundary such as the edge of an
ice patch is sharp, as it is on the ground); 1.0 outside it; none when ``mnx = 0``.

Contact candidates: :func:`next_break` gives the ends of the smooth pieces of the ground's
profile in a wheel's plane (a step's flats, arcs and face, a ramp's arc: on each the distance
from the wheel centre has at most one minimum; a heightmap's cells: each one polynomial, which a
crest sharper than the wheel inside one cell could still give two), so a model finds a wheel's
contacts piece by piece (:func:`skidsteer.models.body3d.wheel_contacts`).

Adding a terrain type: give it a kind code here and a branch in :func:`surface` (plain scalar
Python: loops, ``math``, array indexing; no numpy calls, no objects) and, where its profile has
features sharper than a wheel, its piece ends in :func:`next_break`, with its parameters in
``prm`` (1-D) or ``waves`` (2-D); write its class in :mod:`skidsteer.physics.terrain.shapes` (or its own
file) with a ``grid()`` that fills those arrays; add its TOML keys in
:mod:`skidsteer.physics.terrain.io`; list any new helper in :data:`KERNEL_FUNCTIONS` (callees first) so
that the compiled backend compiles it with the model. Test it against the vectorised API and
numba (tests/test_terrain_kernel.py).
"""

from __future__ import annotations

import functools
import hashlib
import math
import types
from pathlib import Path
from typing import NamedTuple

import numpy as np

PLANE, GRID, STEP, BUMPS, RAMP = 0, 1, 2, 3, 4
"""Kind codes of :class:`TerrainGrid`."""

KIND_NAMES = {PLANE: "plane", GRID: "heightmap", STEP: "step", BUMPS: "bumps", RAMP: "ramp"}


class TerrainGrid(NamedTuple):
    """A terrain as flat, numba-typeable fields (SI; world frame, z up).

    Every grid has every field (unused arrays are 1×1 or 1-D of length 1), so that one compiled
    kernel serves every kind.
    """

    kind: int
    z0: float          # m, plane offset at the world origin
    gx: float          # plane gradient ∂z/∂x (dimensionless)
    gy: float          # plane gradient ∂z/∂y
    z: np.ndarray      # (ny + 2, nx + 2) heightmap nodes, m, padded by one node per side
    x0: float          # m, world x of node [0, 0] (unpadded)
    y0: float          # m, world y of node [0, 0]
    dx: float          # m, cell size (x and y)
    nx: int            # nodes along x (columns), unpadded
    ny: int            # nodes along y (rows), unpadded
    cx: float          # unit direction of a step/ramp profile, world x component
    cy: float          # ... world y component
    prm: np.ndarray    # (k,) profile parameters of the kind (see surface)
    waves: np.ndarray  # (n, 4) plane waves kx (rad/m), ky (rad/m), amplitude (m), phase (rad)
    mu: np.ndarray     # (mny, mnx) friction factors µ/µ₀ per cell
    mx0: float         # m, world x of friction node [0, 0]
    my0: float         # m, world y of friction node [0, 0]
    mdx: float         # m, friction cell size
    mnx: int           # friction nodes along x; 0 = no friction map
    mny: int           # friction nodes along y


def make_grid(kind: int, *, z0=0.0, gx=0.0, gy=0.0, z=None, x0=0.0, y0=0.0, dx=1.0, nx=0,
              ny=0, cx=1.0, cy=0.0, prm=None, waves=None, mu=None, mx0=0.0, my0=0.0, mdx=1.0
              ) -> TerrainGrid:
    """A :class:`TerrainGrid` with the unused fields filled with their typed placeholders."""
    f2 = np.zeros((1, 1))
    mu_arr = f2 if mu is None else np.ascontiguousarray(mu, dtype=float)
    return TerrainGrid(
        kind=int(kind), z0=float(z0), gx=float(gx), gy=float(gy),
        z=f2 if z is None else np.ascontiguousarray(z, dtype=float),
        x0=float(x0), y0=float(y0), dx=float(dx), nx=int(nx), ny=int(ny),
        cx=float(cx), cy=float(cy),
        prm=np.zeros(1) if prm is None else np.ascontiguousarray(prm, dtype=float),
        waves=np.zeros((1, 4)) if waves is None else np.ascontiguousarray(waves, dtype=float),
        mu=mu_arr, mx0=float(mx0), my0=float(my0), mdx=float(mdx),
        mnx=0 if mu is None else int(mu_arr.shape[1]),
        mny=0 if mu is None else int(mu_arr.shape[0]))


def pad_keys(z: np.ndarray) -> np.ndarray:
    """``z`` (ny, nx), ny, nx ≥ 3, padded by one node on each side with Keys' cubic-preserving
    boundary ``f₋₁ = 3f₀ − 3f₁ + f₂`` (first along x, then along y, corners included)."""
    z = np.asarray(z, dtype=float)
    p = np.empty((z.shape[0], z.shape[1] + 2))
    p[:, 1:-1] = z
    p[:, 0] = 3 * z[:, 0] - 3 * z[:, 1] + z[:, 2]
    p[:, -1] = 3 * z[:, -1] - 3 * z[:, -2] + z[:, -3]
    q = np.empty((z.shape[0] + 2, p.shape[1]))
    q[1:-1] = p
    q[0] = 3 * p[0] - 3 * p[1] + p[2]
    q[-1] = 3 * p[-1] - 3 * p[-2] + p[-3]
    return q


# ---- scalar kernel (plain Python; numba compiles it unchanged) -----------------------------

def keys_weights(u):
    """Keys' a = −1/2 cubic convolution weights of nodes −1, 0, 1, 2 at ``u ∈ [0, 1]`` and their
    derivatives d/du (Keys 1981, his kernel with a = −1/2)."""
    u2 = u * u
    u3 = u2 * u
    w0 = 0.5 * (-u3 + 2.0 * u2 - u)
    w1 = 0.5 * (3.0 * u3 - 5.0 * u2 + 2.0)
    w2 = 0.5 * (-3.0 * u3 + 4.0 * u2 + u)
    w3 = 0.5 * (u3 - u2)
    d0 = 0.5 * (-3.0 * u2 + 4.0 * u - 1.0)
    d1 = 0.5 * (9.0 * u2 - 10.0 * u)
    d2 = 0.5 * (-9.0 * u2 + 8.0 * u + 1.0)
    d3 = 0.5 * (3.0 * u2 - 2.0 * u)
    return w0, w1, w2, w3, d0, d1, d2, d3


def bicubic(z, x0, y0, dx, nx, ny, x, y):
    """Height and gradient of the padded node array ``z`` at world (x, y) clamped onto the map,
    and 1 if (x, y) is on the map, else 0."""
    inside = 1
    xmax = x0 + (nx - 1) * dx
    ymax = y0 + (ny - 1) * dx
    if math.isnan(x) or math.isnan(y) or x < x0 or x > xmax or y < y0 or y > ymax:
        inside = 0
        x = x0 if math.isnan(x) else min(max(x, x0), xmax)
        y = y0 if math.isnan(y) else min(max(y, y0), ymax)
    fx = (x - x0) / dx
    fy = (y - y0) / dx
    i = min(math.floor(fx), nx - 2)
    j = min(math.floor(fy), ny - 2)
    u = fx - i
    v = fy - j
    wx0, wx1, wx2, wx3, dx0, dx1, dx2, dx3 = keys_weights(u)
    wy0, wy1, wy2, wy3, dy0, dy1, dy2, dy3 = keys_weights(v)
    h = 0.0
    hx = 0.0
    hy = 0.0
    for b in range(4):
        wy = wy0 if b == 0 else (wy1 if b == 1 else (wy2 if b == 2 else wy3))
        dy = dy0 if b == 0 else (dy1 if b == 1 else (dy2 if b == 2 else dy3))
        row = j + b  # padded index of node row j - 1 + b
        sx = wx0 * z[row, i] + wx1 * z[row, i + 1] + wx2 * z[row, i + 2] + wx3 * z[row, i + 3]
        sd = dx0 * z[row, i] + dx1 * z[row, i + 1] + dx2 * z[row, i + 2] + dx3 * z[row, i + 3]
        h += wy * sx
        hx += wy * sd
        hy += dy * sx
    return h, hx / dx, hy / dx, inside


def step_profile(s, h, rho, phi):
    """A step up of height ``h`` (m) at ``s = 0`` (the face's mid-height): flat, concave arc of
    radius ``rho``, straight face at angle ``phi`` (rad), convex arc of radius ``rho``, flat.
    Returns (z, dz/ds). Own derivation: each arc turns the tangent through ``phi``, so it rises
    ``a = ρ(1 − cos φ)`` over ``b = ρ sin φ``; the face rises ``h − 2a`` over
    ``L = (h − 2a)/tan φ``."""
    t = math.tan(phi)
    b = rho * math.sin(phi)
    half = 0.5 * (h - 2.0 * rho * (1.0 - math.cos(phi))) / t
    if s <= -half - b:
        return 0.0, 0.0
    if s < -half:
        q = s + half + b
        r = math.sqrt(max(rho * rho - q * q, 0.0))
        return rho - r, q / r
    if s <= half:
        return 0.5 * h + t * s, t
    if s < half + b:
        q = half + b - s
        r = math.sqrt(max(rho * rho - q * q, 0.0))
        return h - rho + r, q / r
    return h, 0.0


def ramp_profile(s, tan_a, radius):
    """Flat, then a circular arc of radius ``radius`` (m) tangent to the flat and to the slope
    ``tan_a``, then the slope; ``s = 0`` where the flat and the slope lines meet. Own derivation:
    the tangent length is ``T = R tan(|α|/2)``; the arc's centre is at ``(−T, ±R)``; it meets
    the slope at ``s = T cos α``, where ``T(1 + cos α) = R sin α``. Returns (z, dz/ds)."""
    a = math.atan(abs(tan_a))
    sg = 1.0 if tan_a >= 0.0 else -1.0
    tt = radius * math.tan(0.5 * a)
    if s <= -tt:
        return 0.0, 0.0
    if s < tt * math.cos(a):
        q = s + tt
        r = math.sqrt(max(radius * radius - q * q, 0.0))
        return sg * (radius - r), sg * q / r
    return tan_a * s, tan_a


def friction_factor(x, y, g):
    """µ/µ₀ of the friction map's cell containing (x, y) (nearest node), 1.0 off it or with
    no map."""
    if g.mnx == 0:
        return 1.0
    fi = (x - g.mx0) / g.mdx + 0.5
    fj = (y - g.my0) / g.mdx + 0.5
    if not (fi >= 0.0 and fj >= 0.0 and fi < g.mnx and fj < g.mny):
        return 1.0
    return g.mu[int(fj), int(fi)]


def surface(x, y, g):
    """Ground at world (x, y), m: ``(z, ∂z/∂x, ∂z/∂y, µ/µ₀, inside)`` (module docstring)."""
    z = g.z0 + g.gx * x + g.gy * y
    zx = g.gx
    zy = g.gy
    inside = 1
    kind = g.kind
    if kind == GRID:
        h, hx, hy, inside = bicubic(g.z, g.x0, g.y0, g.dx, g.nx, g.ny, x, y)
        z += h
        zx += hx
        zy += hy
    elif kind == STEP or kind == RAMP:
        s = g.cx * x + g.cy * y - g.prm[0]
        if kind == STEP:
            w = g.prm[4]
            if w > 0.0 and s > 0.5 * w:
                h, dh = step_profile(w - s, g.prm[1], g.prm[2], g.prm[3])
                dh = -dh
            else:
                h, dh = step_profile(s, g.prm[1], g.prm[2], g.prm[3])
        else:
            h, dh = ramp_profile(s, g.prm[1], g.prm[2])
        z += h
        zx += dh * g.cx
        zy += dh * g.cy
    elif kind == BUMPS:
        for k in range(g.waves.shape[0]):
            kx = g.waves[k, 0]
            ky = g.waves[k, 1]
            a = g.waves[k, 2]
            arg = kx * x + ky * y + g.waves[k, 3]
            z += a * math.cos(arg)
            sn = a * math.sin(arg)
            zx -= sn * kx
            zy -= sn * ky
    return z, zx, zy, friction_factor(x, y, g), inside


def _break_at(sk, zk, sc, a, b, pu, pv, rz):
    """``u`` of the wheel-plane point whose profile coordinate is ``sk`` (m) on ground
    ``zk`` (m) above the base plane: the 2×2 system ``a u + b v = sk − sc``,
    ``pu u + pv v = rz + zk`` (:func:`next_break`), or ``inf`` if the plane runs along the
    profile's lines (no crossing)."""
    det = a * pv - b * pu
    if abs(det) < 1e-12:
        return math.inf
    return ((sk - sc) * pv - b * (rz + zk)) / det


def next_break(cx, cy, cz, e1x, e1y, e2x, e2y, e2z, r, u, g):
    """The first ``u' > u`` (m) at which the terrain's profile in a wheel's plane starts a
    new smooth piece, or ``inf``: the points ``c + u e₁ + v e₂`` of the plane through the
    wheel centre ``c`` (m, W) spanned by the horizontal ``e₁`` and ``e₂`` (the plane's
    upward axis, ``e₂xy ⊥ e₁``; :mod:`skidsteer.models.body3d`), ``r`` the wheel radius (m).

    Pieces (own derivation): a step's profile is flat, arc, line, arc, flat (and mirrored
    for a sill), a ramp's flat, arc, slope; each piece is a line or a circular arc of less
    than 90° in (s, z), whose image in the wheel plane (an affine map of (s, z)) is a line or
    an arc of an ellipse: the distance from the centre has at most one minimum on it. The
    breaks are exact: a break at profile coordinate ``s_k`` and height ``z_k`` over the base
    plane ``z0 + gx x + gy y`` is the wheel-plane point with ``s = s_k`` on that ground, two
    linear equations in ``(u, v)`` (:func:`_break_at`). A heightmap's pieces are its cells
    (each one bicubic polynomial), crossed by the line ``c + u e₁ − r e₂`` (the wheel's
    lowest points; off by ``|v + r| |e₂xy|`` elsewhere, a fraction of a cell). Planes and
    bumps are one piece."""
    kind = g.kind
    best = math.inf
    if kind == STEP or kind == RAMP:
        a = g.cx * e1x + g.cy * e1y
        b = g.cx * e2x + g.cy * e2y
        sc = g.cx * cx + g.cy * cy - g.prm[0]
        pu = -(g.gx * e1x + g.gy * e1y)
        pv = e2z - (g.gx * e2x + g.gy * e2y)
        rz = g.z0 + g.gx * cx + g.gy * cy - cz
        if kind == STEP:
            h, rho, phi, w = g.prm[1], g.prm[2], g.prm[3], g.prm[4]
            lift = rho * (1.0 - math.cos(phi))
            half = 0.5 * (h - 2.0 * lift) / math.tan(phi)
            run = rho * math.sin(phi)
            faces = 2 if w > 0.0 else 1
            for f in range(faces):
                for k in range(4):
                    sk = -half - run if k == 0 else (-half if k == 1 else (
                        half if k == 2 else half + run))
                    zk = 0.0 if k == 0 else (lift if k == 1 else (h - lift if k == 2 else h))
                    if f == 1:
                        sk = w - sk
                    uk = _break_at(sk, zk, sc, a, b, pu, pv, rz)
                    if u < uk < best:
                        best = uk
        else:
            tan_a, radius = g.prm[1], g.prm[2]
            al = math.atan(abs(tan_a))
            tt = radius * math.tan(0.5 * al)
            for k in range(2):
                sk = -tt if k == 0 else tt * math.cos(al)
                zk = 0.0 if k == 0 else tan_a * sk
                uk = _break_at(sk, zk, sc, a, b, pu, pv, rz)
                if u < uk < best:
                    best = uk
    elif kind == GRID:
        for axis in range(2):
            d = e1x if axis == 0 else e1y
            if d == 0.0:
                continue
            p0 = (cx - r * e2x if axis == 0 else cy - r * e2y)
            o = g.x0 if axis == 0 else g.y0
            f = (p0 + u * d - o) / g.dx  # cell coordinate at u
            k = math.floor(f) + 1.0 if d > 0.0 else math.ceil(f) - 1.0
            uk = (o + k * g.dx - p0) / d
            if uk <= u:  # round-off put u on the line itself
                uk = (o + (k + (1.0 if d > 0.0 else -1.0)) * g.dx - p0) / d
            best = min(best, uk)
    return best


def unit_normal(dz_dx, dz_dy):
    """Unit upward normal (world frame) of a height field with gradient (∂z/∂x, ∂z/∂y)."""
    k = 1.0 / math.sqrt(1.0 + dz_dx * dz_dx + dz_dy * dz_dy)
    return -dz_dx * k, -dz_dy * k, k


KERNEL_FUNCTIONS = ("keys_weights", "bicubic", "step_profile", "ramp_profile",
                    "friction_factor", "surface", "_break_at", "next_break", "unit_normal")
"""The kernel's functions, callees first: what a compiled model must compile with its ``rhs``
(``backends.compiled.PHYSICS``)."""


COMPILE_ABOVE = 4000
"""Vectorised calls on more points than this run the kernel compiled with numba (if installed;
compiled once per kernel source, cached on disk): a hillshade or an MJCF hfield samples 10⁵-10⁶
points, ~20 µs each in Python. Fewer points run the Python kernel."""


def _loop(xs, ys, g, out):
    for k in range(xs.shape[0]):
        z, zx, zy, mu, inside = surface(xs[k], ys[k], g)
        out[0, k] = z
        out[1, k] = zx
        out[2, k] = zy
        out[3, k] = mu
        out[4, k] = inside


@functools.cache
def _compiled_loop():
    """:func:`_loop` with the kernel compiled by numba, or None without numba."""
    try:
        import numba
    except ImportError:
        return None
    tag = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:12]
    done: dict = {}
    for name in (*KERNEL_FUNCTIONS, "_loop"):
        fn = globals()[name]
        env = dict(fn.__globals__)
        env.update(done)
        clone = types.FunctionType(fn.__code__, env, name, fn.__defaults__, fn.__closure__)
        clone.__qualname__ = f"{name}_terrain_{tag}"
        done[name] = numba.njit(cache=True, error_model="numpy")(clone)
    return done["_loop"]


def surface_many(x, y, g) -> tuple[np.ndarray, ...]:
    """:func:`surface` at every point of ``x``, ``y`` (broadcast): arrays z, ∂z/∂x, ∂z/∂y,
    µ/µ₀ and inside (bool), each of the broadcast shape. The vectorised API is this loop over
    the scalar kernel (compiled above :data:`COMPILE_ABOVE` points), so it is the kernel."""
    xb, yb = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    xs, ys = np.ascontiguousarray(xb.ravel()), np.ascontiguousarray(yb.ravel())
    out = np.empty((5, xs.size))
    loop = _compiled_loop() if xs.size > COMPILE_ABOVE else None
    if loop is not None:
        loop(xs, ys, g, out)
    else:
        for k, (xi, yi) in enumerate(zip(xs.tolist(), ys.tolist())):
            out[:, k] = surface(xi, yi, g)
    shape = xb.shape
    return (out[0].reshape(shape), out[1].reshape(shape), out[2].reshape(shape),
            out[3].reshape(shape), out[4].reshape(shape) > 0.5)
