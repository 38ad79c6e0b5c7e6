"""The terrain kernel: scalar ``surface`` = numba's compile of it = the vectorised API; Keys'
bicubic reproduces planes, is C¹ across cell edges and converges at its order; the analytic
shapes have the heights and slopes of their closed forms."""

import itertools
import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.terrain import (
    Bumps,
    FrictionMap,
    Heightmap,
    Plane,
    Ramp,
    Step,
    kernel,
    surface,
    unit_normal,
)


def smooth(x, y):
    """A smooth ground (m) with its exact gradient, for the convergence tests."""
    z = 0.2 * np.sin(0.9 * x) * np.cos(0.7 * y) + 0.05 * x * y
    zx = 0.18 * np.cos(0.9 * x) * np.cos(0.7 * y) + 0.05 * y
    zy = -0.14 * np.sin(0.9 * x) * np.sin(0.7 * y) + 0.05 * x
    return z, zx, zy


def sampled(cell, extent=(-4.0, 4.0, -3.0, 3.0)):
    x0, x1, y0, y1 = extent
    xs = np.arange(x0, x1 + cell / 2, cell)
    ys = np.arange(y0, y1 + cell / 2, cell)
    xx, yy = np.meshgrid(xs, ys)
    return Heightmap(smooth(xx, yy)[0], cell, (x0, y0))


ICE = FrictionMap(np.array([[0.8, 0.1], [0.8, 0.8]]), 1.0, (0.0, 0.0))

TERRAINS = [
    Plane.from_degrees(12.0, 35.0),
    Plane(0.1, 1.0, friction_map=ICE),
    sampled(0.5),
    Step(0.09, distance=1.0, direction=0.3),
    Step(0.05, distance=-0.5, width=0.3, edge_radius=0.02, face_angle=1.2),
    Ramp(math.radians(10.0), distance=2.0, radius=1.5),
    Ramp(math.radians(-15.0), distance=0.0, direction=2.0, radius=0.5),
    Bumps.sine(0.04, 1.2),
    Bumps.random(0.03, 0.8, seed=7, friction_map=ICE),
]


@pytest.fixture(scope="module")
def compiled_surface():
    pytest.importorskip("numba")
    from skidsteer.backends import compiled
    return compiled.jit(kernel.surface, name="surface_probe")


@pytest.mark.parametrize("terrain", TERRAINS, ids=lambda t: t.describe()[:30])
def test_numba_python_and_vectorised_agree(terrain, compiled_surface):
    """The compiled kernel is the same arithmetic as the Python one (numba may contract or
    reorder float operations: 1e-12 relative covers that, far below any physical effect), and
    the vectorised API is the Python kernel."""
    rng = np.random.default_rng(3)
    pts = rng.uniform(-4.5, 4.5, (200, 2))  # some off the heightmap's map (|y| > 3)
    g = terrain.grid(0.8)
    ours = np.array([surface(x, y, g) for x, y in pts])
    theirs = np.array([compiled_surface(x, y, g) for x, y in pts])
    np.testing.assert_allclose(theirs, ours, rtol=1e-12, atol=1e-14)
    z, zx, zy, mu, inside = kernel.surface_many(pts[:, 0], pts[:, 1], g)
    np.testing.assert_array_equal(np.column_stack([z, zx, zy, mu, inside]), ours)
    np.testing.assert_array_equal(terrain.height(pts[:, 0], pts[:, 1]), ours[:, 0])
    n = terrain.normal(pts[:, 0], pts[:, 1])
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-15)
    np.testing.assert_allclose(n, [unit_normal(a, b) for a, b in ours[:, 1:3]], rtol=1e-15)
    assert inside.all() != isinstance(terrain, Heightmap)


def test_plane_is_exact_and_its_normal_is_the_plane_frames_z():
    p = Plane.from_degrees(20.0, -50.0)
    x, y = np.array([3.0, -7.0, 100.0]), np.array([1.0, 2.0, -40.0])
    a, b = p.slope, p.uphill
    np.testing.assert_allclose(p.height(x, y), np.tan(a) * (x * np.cos(b) + y * np.sin(b)),
                               rtol=1e-15)
    np.testing.assert_allclose(p.normal(x, y), np.tile(p.rotation()[:, 2], (3, 1)), atol=1e-15)


def test_bicubic_reproduces_a_tilted_plane_exactly_to_the_edges():
    """Keys' kernel with its cubic boundary reproduces polynomials up to degree 2: a heightmap
    of a tilted plane is that plane everywhere on the map, edge cells included (1e-12 m:
    rounding of sums of ~10 m terms)."""
    plane = Plane.from_degrees(10.0, 30.0)
    hm = Heightmap.sample(plane, 0.37, (-3.0, 3.0, -2.0, 2.0))
    x0, x1, y0, y1 = hm.extent
    rng = np.random.default_rng(0)
    x, y = rng.uniform(x0, x1, 500), rng.uniform(y0, y1, 500)
    np.testing.assert_allclose(hm.height(x, y), plane.height(x, y), atol=1e-12)
    np.testing.assert_allclose(hm.normal(x, y), plane.normal(x, y), atol=1e-12)
    # a quadratic bowl too
    xs, ys = hm.node_xy()
    xx, yy = np.meshgrid(xs, ys)
    bowl = Heightmap(0.1 * xx**2 - 0.05 * xx * yy + 0.02 * yy**2, hm.cell_size, hm.origin)
    np.testing.assert_allclose(bowl.height(x, y), 0.1 * x**2 - 0.05 * x * y + 0.02 * y**2,
                               atol=1e-12)


def test_heights_and_gradients_are_continuous_across_cell_edges():
    """Approaching a cell edge (and a corner) from both sides at ±1e-9 m, heights and gradients
    agree to O(1e-9 · curvature): C¹. A bilinear would jump its gradient by O(dx · z'')
    ~ 1e-2 here, so 1e-6 tells the two apart."""
    hm = sampled(0.5)
    g = hm.grid()
    e = 1e-9
    for x, y in [(0.5, 0.3), (-1.0, 1.23), (1.5, 1.5), (0.3, -2.0)]:
        for dxe, dye in [(e, 0.0), (0.0, e), (e, e)]:
            lo = np.array(surface(x - dxe, y - dye, g)[:3])
            hi = np.array(surface(x + dxe, y + dye, g)[:3])
            np.testing.assert_allclose(hi, lo, atol=1e-6)
    # the gradient is the derivative of the height (finite differences, central, h = 1e-5)
    rng = np.random.default_rng(1)
    for x, y in rng.uniform(-3.5, 3.5, (50, 2)) * [1, 0.8]:
        h = 1e-5
        fx = (surface(x + h, y, g)[0] - surface(x - h, y, g)[0]) / (2 * h)
        fy = (surface(x, y + h, g)[0] - surface(x, y - h, g)[0]) / (2 * h)
        np.testing.assert_allclose(surface(x, y, g)[1:3], [fx, fy], atol=1e-8)


def test_halving_the_cell_moves_heights_by_the_third_power_and_gradients_by_the_second():
    """Keys' cubic convolution is third-order accurate in height, second in gradient: halving
    the cell divides the RMS height error by ~8 and the gradient error by ~4 (over 3000 random
    points). The ratios are asymptotic; measured on this ground 10.4, 7.9 (height) and 4.2, 4.0
    (gradient) for cells 0.2 -> 0.1 -> 0.05 m; the bands [6, 12] and [3.5, 4.6] fail a
    second-order height (4x) and a first-order gradient (2x), i.e. a bilinear."""
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-3.9, 3.9, 3000), rng.uniform(-2.9, 2.9, 3000)
    z, zx, zy = smooth(x, y)
    errs = []
    for cell in (0.2, 0.1, 0.05):
        hm = sampled(cell)
        gx, gy = hm.gradient(x, y)
        errs.append((np.sqrt(np.mean((hm.height(x, y) - z) ** 2)),
                     np.sqrt(np.mean((gx - zx) ** 2 + (gy - zy) ** 2))))
    for (h1, g1), (h2, g2) in itertools.pairwise(errs):
        assert 6.0 < h1 / h2 < 12.0
        assert 3.5 < g1 / g2 < 4.6


def test_off_the_map_is_flagged_and_finite():
    hm = sampled(0.5)
    g = hm.grid()
    z, zx, zy, _, inside = surface(10.0, 0.0, g)
    assert inside == 0 and all(map(math.isfinite, (z, zx, zy)))
    assert (z, zx, zy) == surface(4.0, 0.0, g)[:3]  # the nearest edge point's ground
    assert surface(4.0, 3.0, g)[4] == 1  # the map's corner node is on it
    with pytest.raises(ss.ParameterError, match=r"\(10, 0\) m is off the terrain map"):
        hm.check_covers(10.0, 0.0)


def test_friction_map_is_per_cell_and_relative_to_the_nominal():
    """µ of the cell around each node, the vehicle's own µ off the map; the kernel's factor is
    µ/µ₀."""
    p = Plane(friction_map=ICE)
    x = np.array([0.0, 0.49, 0.51, 1.49, 1.51, -0.51, 0.9])
    y = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6])
    np.testing.assert_allclose(p.friction(x, y, 0.5), [0.8, 0.8, 0.1, 0.1, 0.5, 0.5, 0.8])
    assert surface(1.0, 0.0, p.grid(0.5))[3] == pytest.approx(0.2)
    assert surface(1.0, 0.0, Plane().grid())[3] == 1.0
    with pytest.raises(ss.ParameterError, match="mu_nominal"):
        p.grid()


def test_step_has_its_height_face_and_rounded_edge():
    """Closed forms: z = 0 before the foot, h after the top edge, h/2 + tan φ · s on the face,
    and on the top edge the circle of radius ρ centred at (s_d, h − ρ)."""
    st = Step(0.09, distance=2.0, edge_radius=0.01, face_angle=math.radians(80))
    t, phi, rho, h = math.tan(st.face_angle), st.face_angle, 0.01, 0.09
    half = (h - 2 * rho * (1 - math.cos(phi))) / t / 2
    s = np.array([-0.5, -half - rho * math.sin(phi) - 1e-6, 0.0, 0.3 * half, 0.5])
    np.testing.assert_allclose(st.height(2.0 + s, 5.0), [0, 0, h / 2, h / 2 + t * 0.3 * half, h],
                               atol=1e-15)
    sd = half + rho * math.sin(phi)
    for q in (0.001, 0.005):
        assert st.height(2.0 + sd - q, 0.0) == pytest.approx(h - rho + math.sqrt(rho**2 - q**2))
    # the normal turns continuously over the top edge: from the face's to vertical
    ss_ = np.linspace(half - 1e-4, sd + 1e-4, 2001)
    slope = st.gradient(2.0 + ss_, 0.0)[0]
    assert slope[0] == pytest.approx(t) and slope[-1] == 0.0
    # on the arc the tangent angle θ turns at dθ/ds = 1/(ρ cos θ), at most 1/(ρ cos φ): no
    # sample-to-sample jump exceeds that times the spacing (1 % for rounding); a kink would
    # jump by up to φ
    ds = ss_[1] - ss_[0]
    assert np.max(np.abs(np.diff(np.arctan(slope)))) < 1.01 * ds / (rho * math.cos(phi))


def test_ramp_reaches_its_slope_through_the_arc():
    r = Ramp(math.radians(10.0), distance=3.0, radius=2.0)
    tt = 2.0 * math.tan(math.radians(5.0))
    assert r.height(3.0 - tt - 1e-9, 0.0) == 0.0
    assert r.height(10.0, 0.0) == pytest.approx(math.tan(math.radians(10.0)) * 7.0, rel=1e-14)
    zx, _ = r.gradient(np.linspace(0.0, 10.0, 10001), 0.0)
    assert np.all(np.diff(zx) >= 0) and zx[-1] == pytest.approx(math.tan(math.radians(10)))
    d = Ramp(math.radians(-10.0), distance=0.0, radius=2.0)
    assert d.height(5.0, 0.0) == pytest.approx(-math.tan(math.radians(10.0)) * 5.0)


def test_random_bumps_have_their_rms_height_and_come_from_their_seed():
    """RMS over a large patch equals the requested height within 5 % (24 waves: the sample
    mean square over 100 m x 100 m fluctuates by a few %)."""
    b = Bumps.random(0.03, 0.8, seed=7)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-50, 50, (2, 20000))
    assert np.sqrt(np.mean(b.height(x, y) ** 2)) == pytest.approx(0.03, rel=0.05)
    np.testing.assert_array_equal(Bumps.random(0.03, 0.8, seed=7).waves, b.waves)
    assert not np.array_equal(Bumps.random(0.03, 0.8, seed=8).waves, b.waves)
    sine = Bumps.sine(0.04, 1.2)
    assert sine.height(0.3, 0.3) == pytest.approx(0.04)  # a crest at (λ/4, λ/4)


def test_existing_imports_still_work():
    from skidsteer.physics.terrain import FLAT, deg_to_rad  # noqa: F401
    assert ss.Plane is Plane and ss.FLAT.is_plane and not Plane(friction_map=ICE).is_plane


def test_large_vectorised_calls_run_the_compiled_kernel_and_equal_the_python_one():
    """Above COMPILE_ABOVE points the vectorised API runs the numba-compiled loop: the same
    values as the Python kernel (1e-12 relative: numba may contract float operations)."""
    pytest.importorskip("numba")
    hm = sampled(0.25)
    rng = np.random.default_rng(5)
    x, y = rng.uniform(-4.5, 4.5, (2, kernel.COMPILE_ABOVE + 1))
    assert kernel._compiled_loop() is not None
    fast = kernel.surface_many(x, y, hm.grid())
    g = hm.grid()
    slow = np.array([surface(a, b, g) for a, b in zip(x, y)]).T
    for f, s_ in zip(fast, slow):
        np.testing.assert_allclose(np.asarray(f, dtype=float), s_, rtol=1e-12, atol=1e-14)


def _wheel_plane(heading_deg, roll_deg):
    """``e1`` (horizontal) and ``e2`` (the plane's up axis) of a wheel at that yaw and roll,
    as models.body3d builds them from its axle."""
    psi, phi = math.radians(heading_deg), math.radians(roll_deg)
    ey = np.array([-math.sin(psi) * math.cos(phi), math.cos(psi) * math.cos(phi),
                   math.sin(phi)])
    e1 = np.cross(ey, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(e1, ey)


def _profile_v(terrain, c, e1, e2, u):
    """v of the wheel-plane profile point at u (bisection on the terrain, to 1e-14 m)."""
    lo, hi = -1.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        p = c + u * e1 + mid * e2
        lo, hi = (lo, mid) if p[2] - float(terrain.height(p[0], p[1])) > 0 else (mid, hi)
    return 0.5 * (lo + hi)


def _walk(grid, c, e1, e2, r, reach):
    u, out = -reach, []
    while True:
        u = kernel.next_break(*c, e1[0], e1[1], e2[0], e2[1], e2[2], r, u, grid)
        if u >= reach:
            return out
        out.append(u)


@pytest.mark.parametrize("terrain", [TERRAINS[3], TERRAINS[4], TERRAINS[5], TERRAINS[6]],
                         ids=lambda t: t.describe()[:30])
def test_profile_breaks_are_the_shapes_own_piece_ends(terrain):
    """A wheel plane 25° oblique to a step or ramp and rolled 6°: every break next_break
    gives lies where the profile's own coordinate s is one of the shape's piece ends (a
    step's foot, face and top-edge ends, both faces of a sill; a ramp's arc ends), to 1e-9 m
    (the independent bisection's point), and none is missed (as many breaks as piece ends
    within reach: s runs monotonically along the plane)."""
    g = terrain.grid(1.0)
    prm = g.prm
    if g.kind == kernel.STEP:
        h, rho, phi, w = prm[1], prm[2], prm[3], prm[4]
        half = 0.5 * (h - 2 * rho * (1 - math.cos(phi))) / math.tan(phi)
        ends = [-half - rho * math.sin(phi), -half, half, half + rho * math.sin(phi)]
        ends += [w - e for e in ends] if w > 0 else []
    else:
        a = math.atan(abs(prm[1]))
        tt = prm[2] * math.tan(a / 2)
        ends = [-tt, tt * math.cos(a)]
    direction = math.atan2(g.cy, g.cx)
    e1, e2 = _wheel_plane(math.degrees(direction) + 25.0, 6.0)
    reach = 0.4
    for along in np.linspace(-0.6, 0.6, 7):
        base = np.array([g.cx, g.cy]) * (prm[0] + along) + np.array([-g.cy, g.cx]) * 0.7
        c = np.array([*base, float(terrain.height(*base)) + 0.1])
        breaks = _walk(g, c, e1, e2, 0.1, reach)
        s_at = []
        for u in breaks:
            q = c + u * e1 + _profile_v(terrain, c, e1, e2, u) * e2
            s_at.append(g.cx * q[0] + g.cy * q[1] - prm[0])
        for s in s_at:
            assert min(abs(s - e) for e in ends) < 1e-9, (s, ends)
        d = np.array([g.cx, g.cy])
        lo, hi = sorted((c[:2] + k * reach * e1[:2]) @ d - prm[0] for k in (-1, 1))
        # a break's s is within the reach's s-range give or take the roll's lean (< 2 cm)
        assert len(breaks) >= sum(lo + 0.02 < e < hi - 0.02 for e in ends)
        assert len(breaks) <= sum(lo - 0.02 < e < hi + 0.02 for e in ends)


def test_a_heightmaps_profile_breaks_are_its_cell_edges():
    """On a heightmap the breaks are where the wheel's lowest line ``c − r e2 + u e1``
    crosses a cell edge (x or y on a node line, to 1e-12 m), every crossing in reach
    once; the compiled next_break gives the same breaks."""
    hm = TERRAINS[2]
    g = hm.grid(1.0)
    e1, e2 = _wheel_plane(33.0, 4.0)
    c, r, reach = np.array([0.37, -0.21, 0.5]), 0.1, 1.3
    breaks = _walk(g, c, e1, e2, r, reach)
    foot = c - r * e2
    crossings = 0
    for axis in (0, 1):
        a, b = sorted(((foot[axis] - reach * e1[axis]), (foot[axis] + reach * e1[axis])))
        o = (g.x0, g.y0)[axis]
        crossings += len(np.arange(math.floor((a - o) / g.dx) + 1,
                                   math.floor((b - o) / g.dx) + 1))
    assert len(breaks) == crossings and np.all(np.diff(breaks) > 0)
    for u in breaks:
        p = (foot + u * e1)[:2]
        off = (p - (g.x0, g.y0)) / g.dx
        assert np.min(np.abs(off - np.round(off))) * g.dx < 1e-12
    pytest.importorskip("numba")
    from skidsteer.backends import compiled
    nb = compiled.jit(kernel.next_break, name="next_break_probe")
    for u in [-reach, *breaks[:-1]]:
        assert nb(*c, e1[0], e1[1], e2[0], e2[1], e2[2], r, u, g) == pytest.approx(
            kernel.next_break(*c, e1[0], e1[1], e2[0], e2[1], e2[2], r, u, g), abs=1e-14)
