"""The 3D body (models.body3d): the plane as its special case, its contact geometry, the
suspension's statics, tip-over, energy, and independence from the grid and the backend."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from skidsteer import scenarios
from skidsteer.backends import SimulationError
from skidsteer.models import body3d
from skidsteer.physics.contact import MODE_CODES
from skidsteer.physics.drive import ConstantTorque, Hold, SpeedCommand
from skidsteer.physics.loads import static_loads
from skidsteer.physics.terrain import Bumps, Heightmap, Plane, Step
from skidsteer.scenarios import InitialState
from skidsteer.simulate import simulate
from skidsteer.vehicle import ParameterError, Suspension

TILT = math.tan(math.radians(10.0))


def _heightmap(tilted: bool) -> Heightmap:
    """A heightmap over the thesis runs' ground (x in [-2, 6], y in [-2, 2], 0.25 m cells):
    flat, or the 10° incline's plane sampled (z = tan 10° x)."""
    xs, ys = np.arange(-2.0, 6.01, 0.25), np.arange(-2.0, 2.01, 0.25)
    z = np.zeros((len(ys), len(xs))) + (TILT * xs[None, :] if tilted else 0.0)
    return Heightmap(z, 0.25, (-2.0, -2.0))


def _figure(tr, scenario: str) -> float:
    """The thesis run's figure (validate.py): the distance along the ground (the CG's
    displacement in 3D: on a heightmap the plane coordinates are the world's horizontal
    ones), or the CG circle's diameter."""
    if scenario == "curve":
        return tr.circle_diameter()
    return float(np.linalg.norm(tr.pose[-1, :3] - tr.pose[0, :3]))


@pytest.mark.parametrize("scenario", ["straight", "incline", "curve"])
@pytest.mark.parametrize("ground", ["plane", "heightmap"])
def test_plane_and_heightmap_reproduce_the_plane_model(scenario, ground, fast_backend):
    """Within 0.5 % of slip on the thesis's three runs, on the Plane itself and on a flat or
    tilted heightmap of it (the issue's bound; the compliance's 2 mm CG drop and the
    drive's pitch reaction are what differ)."""
    ref = simulate(scenario=scenario, model="slip")
    terrain = None
    if ground == "heightmap":
        terrain = _heightmap(tilted=scenario == "incline")
    tr = simulate(scenario=scenario, model="body3d", terrain=terrain, backend=fast_backend)
    got, want = _figure(tr, scenario), _figure(ref, scenario)
    assert abs(got / want - 1) < 0.005, (got, want)
    if scenario == "incline" and ground == "heightmap":
        # the world pose climbs the map's slope: Z rises tan 10° per metre of X
        dx, dz = tr.pose[-1, 0] - tr.pose[0, 0], tr.pose[-1, 2] - tr.pose[0, 2]
        assert dz / dx == pytest.approx(TILT, rel=1e-3)  # the 2 mm compliance, over 2.5 m


def _rest_loads(terrain, vehicle=None):
    tr = simulate(vehicle, model="body3d", terrain=terrain, inputs=Hold(), duration=1.0,
                  backend="scipy")
    return np.array([tr.outputs[f"N{i}"][-1] for i in range(1, 5)])


@pytest.mark.parametrize("slope_deg", [10.0, -10.0])
def test_static_loads_equal_the_plane_models_split(slope_deg, p3at, monkeypatch):
    """At rest on the fall line the compliant body's loads tend to the thesis's split
    (loads.static_loads) as the tyres stiffen: the body pitches on its tyres by
    ``θ ≈ ΔN/(k L)`` and its CG moves ``h θ`` towards the lower axle, a load transfer of
    relative size ``W h/(k L²)`` (2.8 % of the split's transfer with the 2 mm tyres). So the
    deviation falls tenfold with a tenfold stiffer tyre (to within 20 %: its second order)
    and is below 0.1 % of the load there; on level ground the loads are the split (1e-6)."""
    terrain = Plane.from_degrees(slope_deg)
    want = np.array(static_loads(p3at, terrain, 0.0))
    soft = _rest_loads(terrain)
    monkeypatch.setattr(body3d, "TYRE_DEFLECTION", body3d.TYRE_DEFLECTION / 10)
    stiff = _rest_loads(terrain)
    assert stiff == pytest.approx(want, rel=1e-3)
    ratio = np.abs(soft - want).max() / np.abs(stiff - want).max()
    assert 8.0 < ratio < 12.0
    assert _rest_loads(Plane()) == pytest.approx(static_loads(p3at, Plane(), 0.0), rel=1e-6)


def test_static_loads_across_a_slope_are_the_split_without_warp(p3at, monkeypatch):
    """Across a slope the four loads are statically indeterminate: the thesis's product
    split has a warp ``W = N1 − N2 − N3 + N4 = (N_f − N_r)(f_L − f_R) W_n``, four equal
    springs on a rigid body none (the loads are linear in the wheel positions). So
    ``Nᵢ = Nᵢ(split) ∓ W/4`` (− for wheels 1 and 4) — own derivation, checked here with
    tyres ten times stiffer (the compliance's own transfer, above, then 0.3 %)."""
    monkeypatch.setattr(body3d, "TYRE_DEFLECTION", body3d.TYRE_DEFLECTION / 10)
    terrain = Plane.from_degrees(15.0, 90.0)
    split = np.array(static_loads(p3at, terrain, 0.0))
    warp = split[0] - split[1] - split[2] + split[3]
    assert abs(warp) > 1.0  # the correction is not negligible (N)
    got = _rest_loads(terrain)
    # 0.3 N: the stiff tyres' remaining transfer (0.3 % of the 90 N loads)
    assert got == pytest.approx(split - warp / 4 * np.array([1, -1, -1, 1]), abs=0.3)
    # the loads are along each wheel's own normal, the body rolled 0.3° past the slope by the
    # compliance, and the lateral friction has a share on that normal: 1e-4 of the weight
    assert got.sum() == pytest.approx(p3at.weight * math.cos(math.radians(15)), rel=1e-4)


def _settle(vehicle, mass, duration=3.0):
    """The state and outputs after ``duration`` s at rest, wheels held, of the body3d
    parameters of ``vehicle`` with the mass changed to ``mass`` (a payload the wheel
    offsets, set for the nominal mass, do not know)."""
    p = body3d.params(vehicle, Plane())
    p = p._replace(m=mass, ixx=p.ixx * mass / vehicle.mass.mass, iyy=p.iyy * mass / vehicle.mass.mass,
                   izz=p.izz * mass / vehicle.mass.mass)
    y0 = body3d.initial_state(InitialState(), Plane(), vehicle)
    mode = MODE_CODES["hold"]
    sol = solve_ivp(lambda t, y: body3d.rhs(y, 0.0, 0.0, mode, p)[0], (0, duration), y0,
                    method="LSODA", rtol=1e-9, atol=1e-12)
    y = sol.y[:, -1]
    return y, body3d.rhs(y, 0.0, 0.0, mode, p)[1]


def test_static_suspension_deflection_is_load_over_stiffness(p3at):
    """With a [suspension] table and a 30 % payload the body sinks until each wheel's spring
    carries its load: the drop of each wheel centre equals ΔN/k_s (the springs are linear
    and the offsets were set at the nominal load). Held to 20 µm: the settled transient."""
    k_s = 4000.0
    vehicle = dataclasses.replace(p3at, suspension=Suspension(k_s, 300.0, 0.05))
    base = static_loads(vehicle, Plane(), 0.0)
    y, out = _settle(vehicle, 1.3 * vehicle.mass.mass)
    loads = np.array(out[:4])
    assert loads.sum() == pytest.approx(1.3 * vehicle.weight, rel=1e-6)
    # each wheel centre's height from the pose
    rot = body3d.rotations(y[None, :])[0]
    p = body3d.params(vehicle, Plane())
    for i in range(4):
        off = rot @ np.array([(p.x_c1, p.x_c2, p.x_c3, p.x_c4)[i],
                              (p.y_c1, p.y_c2, p.y_c3, p.y_c4)[i],
                              (p.z_c1, p.z_c2, p.z_c3, p.z_c4)[i]])
        centre_z = y[8] + off[2]
        nominal_centre_z = p3at.geometry.wheel_radius - base[i] / k_s  # at the nominal load
        drop = nominal_centre_z - centre_z
        assert drop == pytest.approx((loads[i] - base[i]) / k_s, abs=2e-5)
    # a stiff suspension's sag is tiny, a soft one's is large: the spring, not the tyre
    assert (loads.sum() - sum(base)) / 4 / k_s > 0.005  # 6.6 mm; the tyre's would be 0.6 mm


def _grippy(vehicle):
    """The vehicle on a grippy ground (µ = 1.2 both ways) so that it tips before it slides."""
    return vehicle.with_changes(**{"tyre.friction_coefficient": 1.2,
                                   "contact.law": "friction-circle",
                                   "contact.lateral_friction_coefficient": 1.2})


def test_tip_margin_at_rest_is_the_static_one(p3at):
    """On a 20° side slope at rest the margin is the footprint's half track projected,
    (t/2) cos α − h sin α (own derivation), within the tyres' 2 mm compliance."""
    a = math.radians(20.0)
    tr = simulate(_grippy(p3at), model="body3d", terrain=Plane(a, math.pi / 2),
                  inputs=Hold(), duration=0.5, backend="scipy")
    g = p3at.geometry
    want = g.track / 2 * math.cos(a) - g.cg_height * math.sin(a)
    assert tr.outputs["tip_margin"][-1] == pytest.approx(want, abs=2e-3)
    assert not [e for e in tr.events if e.kind == "tipover"]


@pytest.mark.parametrize("margin_deg, tips", [(-2.0, False), (2.0, True)])
def test_tip_over_past_the_static_limit_and_none_below(margin_deg, tips, p3at, fast_backend):
    """A side slope 2° below the static limit atan(t / 2h) = 39.3° holds, 2° past it the
    robot tips over (a ``tipover`` event, the body rolling past the slope)."""
    g = p3at.geometry
    limit = math.atan(g.track / 2 / g.cg_height)
    a = limit + math.radians(margin_deg)
    tr = simulate(_grippy(p3at), model="body3d", terrain=Plane(a, math.pi / 2), inputs=Hold(),
                  duration=2.0, backend=fast_backend)
    events = [e for e in tr.events if e.kind == "tipover"]
    assert bool(events) is tips
    roll = tr.pose[:, 3]
    if tips:
        assert roll.max() > a + math.radians(10)  # rolled well past the slope: over
        assert events[0].time < 0.1  # past its limit from the start
    else:
        # stands on the slope (left side up: roll +α), rolled 0.4° further on its tyres
        assert abs(roll[-1] - a) < math.radians(1.0)


def _profile_v(step, c, e1, e2, u):
    """The profile's ``v`` at each ``u`` (arrays, m): ``f(v) = c_z + v e2z − S(xy(v))`` rises
    with v; bisection over [−2r, r/2] to 1e-14 m on the vectorised terrain (independent of
    the kernel's Newton steps and of its pieces)."""
    lo, hi = np.full(u.shape, -0.25), np.full(u.shape, 0.06)
    for _ in range(45):
        mid = 0.5 * (lo + hi)
        x = c[0] + u * e1[0] + mid * e2[0]
        y = c[1] + u * e1[1] + mid * e2[1]
        above = c[2] + mid * e2[2] - step.height(x, y) > 0
        hi, lo = np.where(above, mid, hi), np.where(above, lo, mid)
    return 0.5 * (lo + hi)


def _dense_nearest(step, c, e1, e2, r, n=8001):
    """Every local minimum (u, v, distance) of a wheel plane's profile's distance from the
    centre ``c`` over ``|u| ≤ r``, by brute force: ``n`` points in u, and around each discrete
    minimum 4,801 more over its two neighbours' span (12 nm apart)."""
    u = np.linspace(-r, r, n)
    v = _profile_v(step, c, e1, e2, u)
    d = u * u + v * v
    out = []
    for i in np.flatnonzero((d[1:-1] < d[:-2]) & (d[1:-1] <= d[2:])) + 1:
        uf = np.linspace(u[i - 1], u[i + 1], 4801)  # above COMPILE_ABOVE: the compiled kernel
        vf = _profile_v(step, c, e1, e2, uf)
        k = int(np.argmin(uf * uf + vf * vf))
        out.append((uf[k], vf[k], math.hypot(uf[k], vf[k])))
    return out


@pytest.mark.parametrize("heading_deg, roll_deg", [(0.0, 0.0), (30.0, 0.0), (20.0, 8.0)])
def test_a_wheel_meets_a_step_at_its_edges_geometric_contact_point(heading_deg, roll_deg, p3at):
    """A wheel against a 5 cm sill 15 cm wide (both faces, both edges), its centre swept
    along the sill at heights from touching the top to 3 cm into the ground, straight at it,
    30° oblique and rolled 8°: every local minimum of the centre's distance to the profile
    within r (a brute-force search over 8,001 points of it) is a contact found by the
    piecewise search, at the same point to 1 µm (the brute force's spacing, 12 nm, on a
    minimum as flat as an edge's arc seen from near its centre) and the same distance to
    1e-10 m; the nearest of them the first. The
    9-sample search it replaced lost the far edge's minimum (docs/notes/2026-12-24)."""
    r = p3at.geometry.wheel_radius
    step = Step(0.05, distance=0.0, width=0.15)
    g = step.grid(1.0)
    psi, phi = math.radians(heading_deg), math.radians(roll_deg)
    # axle e_y: body y of a body at yaw psi, rolled phi; e1 = (e_y × z)/|·|, e2 = e1 × e_y
    ey = np.array([-math.sin(psi) * math.cos(phi), math.cos(psi) * math.cos(phi),
                   math.sin(phi)])
    e1 = np.cross(ey, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e1, ey)
    checked = 0
    for s in np.linspace(-0.12, 0.27, 14):
        for cz in (r - 0.03, r + 0.01, r + 0.045, r + 0.049):
            c = np.array([s, 0.3, cz])
            count, *cands = body3d.wheel_contacts(*c, e1[0], e1[1], e2[0], e2[1], e2[2], r, 1,
                                                  g)
            found = [(u, v, math.hypot(u, v)) for u, v, _, _ in cands[:count]]
            want = sorted((m for m in _dense_nearest(step, c, e1, e2, r) if m[2] < r),
                          key=lambda m: m[2])[:3]
            for u, v, d in want:
                near = min(found, key=lambda f: math.hypot(f[0] - u, f[1] - v))
                assert math.hypot(near[0] - u, near[1] - v) < 1e-6, (s, cz, want, found)
                assert near[2] == pytest.approx(d, abs=1e-10)
                checked += 1
            if want:
                assert found[0][2] == pytest.approx(want[0][2], abs=1e-10)
    assert checked > 30  # the sweep did put the wheel against edges, faces and flats


def test_the_edge_contact_is_on_the_arcs_radius(p3at):
    """The geometric contact point itself: a wheel whose centre is 40° from the vertical over
    the top edge's arc centre, 1 mm nearer than r + ρ, meets the edge where the line from the
    arc's centre to the wheel centre cuts the arc (to 1 µm: the regula falsi's 1e-12 m
    bracket), at distance r − 1 mm, its normal along that radius."""
    r = p3at.geometry.wheel_radius
    rise, rho, phi = 0.05, 0.01, math.radians(80)
    step = Step(rise, distance=0.0, edge_radius=rho, face_angle=phi)
    half = 0.5 * (rise - 2 * rho * (1 - math.cos(phi))) / math.tan(phi)
    o = np.array([half + rho * math.sin(phi), rise - rho])  # (s, z) of the edge arc's centre
    ang = math.radians(40)  # direction from the arc centre to the wheel centre, from up
    c = o + (rho + r - 0.001) * np.array([-math.sin(ang), math.cos(ang)])
    want = o + rho * np.array([-math.sin(ang), math.cos(ang)])
    count, *cands = body3d.wheel_contacts(c[0], 0.0, c[1], 1.0, 0.0, 0.0, 0.0, 1.0, r, 1,
                                          step.grid(1.0))
    points = [np.array([c[0] + u, c[1] + v]) for u, v, _, _ in cands[:count]]
    edge = min(points, key=lambda pt: np.linalg.norm(pt - want))
    assert np.linalg.norm(edge - want) < 1e-6
    assert np.linalg.norm(c - edge) == pytest.approx(r - 0.001, abs=1e-6)
    n = (c - edge) / np.linalg.norm(c - edge)
    assert n == pytest.approx([-math.sin(ang), math.cos(ang)], abs=1e-6)


def _energy(tr):
    return (tr.outputs["kinetic_energy"] + tr.outputs["potential_energy"]
            + tr.outputs["contact_energy"])


@pytest.mark.parametrize("ground", ["slope", "bumps"])
def test_energy_never_rises_with_the_drive_off(ground, p3at, fast_backend):
    """Drive off (zero torque), starting at 0.5 m/s: on a 10° slope driving across it and
    on random bumps, kinetic + potential + contact energy never rises from one 2 ms sample to
    the next by more than 1e-4 of its drop over the run (the integrator's error at its
    default rtol 1e-6)."""
    terrain = (Plane.from_degrees(10.0, 60.0) if ground == "slope"
               else Bumps.random(0.01, 0.6, seed=3))
    tr = simulate(model="body3d", terrain=terrain, inputs=ConstantTorque(0.0, 0.0),
                  duration=3.0, initial=InitialState(vx=0.5), backend=fast_backend,
                  output_dt=0.002)
    e = _energy(tr)
    drop = e[0] - e.min()
    assert drop > 1.0  # J: friction and rolling resistance took something
    assert np.max(np.diff(e)) <= 1e-4 * drop


def test_results_do_not_depend_on_the_grid(p3at, fast_backend):
    """A smooth bumpy ground (2 cm sine bumps, 1.5 m wavelength) as a heightmap of 5 cm and
    of 2.5 cm cells: the distance, the largest pitch and roll move under 1 %."""
    bumps = Bumps.sine(0.02, 1.5)
    figures = []
    for cell in (0.05, 0.025):
        hm = Heightmap.sample(bumps, cell, (-1.0, 4.0, -1.5, 1.5))
        tr = simulate(model="body3d", terrain=hm, inputs=SpeedCommand.constant(0.5, 0.5),
                      duration=4.0, backend=fast_backend)
        figures.append((tr.distance(), np.abs(tr.pose[:, 4]).max(),
                        np.abs(tr.pose[:, 3]).max()))
    (d1, p1, r1), (d2, p2, r2) = figures
    assert p2 > math.radians(1.0)  # the bumps do pitch the body
    for a, b in ((d1, d2), (p1, p2), (r1, r2)):
        assert abs(a / b - 1) < 0.01, figures


def test_scipy_and_compiled_agree_on_bumps(p3at):
    """The same rhs run by both backends, 1.5 s over random bumps under the PI drive: the
    CG within 1 mm and 0.05° (each at its own default tolerances)."""
    pytest.importorskip("numba")
    kw = {"model": "body3d", "terrain": Bumps.random(0.01, 0.6, seed=1),
          "inputs": SpeedCommand.constant(0.5, 0.5), "duration": 1.5}
    a = simulate(backend="scipy", **kw)
    b = simulate(backend="compiled", **kw)
    assert np.abs(a.pose[-1, :3] - b.pose[-1, :3]).max() < 1e-3
    assert np.abs(a.pose[-1, 3:] - b.pose[-1, 3:]).max() < math.radians(0.05)


def test_a_wheel_lifts_off_and_lands_again(p3at, fast_backend):
    """Driven at 1 m/s over a 4 cm ledge down, the front wheels leave the ground and land:
    a lift-off event, and every wheel loaded at the end."""
    ledge = Step(0.04, distance=0.6, width=10.0)  # up at 0.6 m, down again 10 m later
    tr = simulate(model="body3d", terrain=ledge, inputs=SpeedCommand.constant(1.0, 1.0),
                  duration=1.5, backend=fast_backend,
                  initial=InitialState(x=0.9 + 9.0, vx=1.0))
    assert [e for e in tr.events if e.kind == "liftoff"]
    assert min(tr.outputs[f"N{i}"][-1] for i in range(1, 5)) > 0.2 * p3at.weight / 4
    assert tr.outputs["min_load_ratio"].min() < 0  # a clearance, not only a zero load


def test_the_trajectory_carries_z_roll_pitch_and_contact_heights(fast_backend):
    tr = simulate(model="body3d", terrain=Bumps.sine(0.02, 1.0),
                  inputs=SpeedCommand.constant(0.3, 0.3), duration=2.0, backend=fast_backend)
    cols, units = tr.to_named(), tr.units()
    for name, unit in (("z", "m"), ("roll", "rad"), ("pitch", "rad"), ("contact_z1", "m"),
                       ("tip_margin", "m")):
        assert name in cols and units[name] == unit
    assert np.ptp(cols["contact_z1"]) > 0.005  # the wheel's ground height follows the bumps


def _crawl_at(step, duration=10.0):
    """The ``sill`` scenario's PI crawl (0.1 m/s) against ``step``, compiled."""
    sc = dataclasses.replace(scenarios.get("sill"), terrain=step, duration=duration)
    return simulate(scenario=sc, model="body3d", backend="compiled")


def test_the_simulated_sill_limit_brackets_the_quasi_static_one(p3at):
    """At the ``sill`` scenario's crawl the robot climbs a ledge 15 % below the derived
    rigid-wheel limit for its 1 cm edge radius (docs/terrain.md: the rear axle's, 2.24 cm on
    the lab floor's µ) and not one 15 % above it. A ledge, not the scenario's 15 cm sill: the
    derivation has the front axle on the top while the rear climbs, which a sill narrower
    than the wheelbase does not (its front comes down the far side as the rear goes up). The
    lower one: after 10 s the rear axle is past the top edge by 10 cm. The higher one: the
    rear axle stops in front of the edge and stays there (the CG moves under 3 cm in the last
    4.6 s: it rocks against the edge, the drive at its limit), and the run goes its 10 s well
    inside the evaluation cap (the 9-sample search stalled it at 6.09 s)."""
    pytest.importorskip("numba")
    limit = body3d.climbable_sill(p3at, edge_radius=0.01)
    assert limit["limit"] == limit["rear"] < limit["front"]
    assert limit["limit"] > body3d.climbable_sill(p3at)["limit"]  # the round edge helps
    b = p3at.geometry.cg_to_rear_axle
    ledge = dataclasses.replace(scenarios.get("sill").terrain, width=0.0, edge_radius=0.01)
    over = {}
    for factor in (0.85, 1.15):
        step = dataclasses.replace(ledge, rise=factor * limit["limit"])
        tr = _crawl_at(step)
        assert tr.t[-1] == pytest.approx(10.0)
        assert tr.settings["evaluations"] < 100_000  # 10,000 a simulated second
        edge = step.distance + step.footprint() / 2  # the top edge's far end, m
        over[factor] = tr.pose[:, 0] - b - edge
        if factor > 1:
            assert np.ptp(tr.pose[tr.t >= 5.4, 0]) < 0.03  # held at it, rocking
    assert over[0.85][-1] > 0.1  # the rear axle over, 10 cm on
    assert np.all(over[1.15] < 0)  # the rear axle never over the edge


def test_the_simulated_sill_limit_is_the_quasi_static_one_of_its_compliant_tyre(p3at):
    """With the tyre's own compliance in the derivation (each climbing wheel pressed
    ``N_e/(2 k_t)``, 2.7 mm, into the edge, so it meets it at a smaller angle) the limit is
    2.46 cm, and the simulated crawl climbs a ledge 5 % below it and not one 5 % above (the
    simulated largest is 2.51 cm, 2 % above: 5 % leaves room for what the quasi-static
    picture leaves out, the PI loop's rocking against the edge and the other axle's
    deflection)."""
    pytest.importorskip("numba")
    k_t, _ = body3d._stiffness(p3at)
    limit = body3d.climbable_sill(p3at, edge_radius=0.01, tyre_stiffness=k_t)["limit"]
    assert limit > 1.05 * body3d.climbable_sill(p3at, edge_radius=0.01)["limit"]
    b = p3at.geometry.cg_to_rear_axle
    ledge = dataclasses.replace(scenarios.get("sill").terrain, width=0.0, edge_radius=0.01)
    for factor, climbs in ((0.95, True), (1.05, False)):
        step = dataclasses.replace(ledge, rise=factor * limit)
        tr = _crawl_at(step)
        edge = step.distance + step.footprint() / 2
        assert bool(tr.pose[-1, 0] - b - edge > 0.1) is climbs, factor


@pytest.mark.parametrize("factor", [1.15, 1.5, 2.0])
def test_the_sill_scenario_runs_its_course_against_sills_above_the_limit(factor, p3at):
    """The ``sill`` scenario (a 15 cm sill) at 1.15, 1.5 and 2 times the derived limit
    (2.6 to 4.5 cm): each run goes its 10 s inside 5,000 evaluations a simulated second
    (the 9-sample search stalled the 1.15 one at 6.09 s, 1,000,000 evaluations), and the
    4.5 cm one is not climbed (the rear axle stays in front of the near edge)."""
    pytest.importorskip("numba")
    limit = body3d.climbable_sill(p3at, edge_radius=0.01)["limit"]
    sill = scenarios.get("sill").terrain
    step = dataclasses.replace(sill, rise=factor * limit)
    tr = _crawl_at(step)
    assert tr.t[-1] == pytest.approx(10.0)
    assert tr.settings["evaluations"] < 50_000
    if factor == 2.0:
        edge = step.distance + step.footprint() / 2
        assert np.all(tr.pose[:, 0] - p3at.geometry.cg_to_rear_axle < edge)


@pytest.mark.parametrize("name", ["sill", "bumps", "ramp-entry", "side-slope", "ice-curve"])
def test_the_terrain_scenarios_as_files_are_the_built_ins(name):
    """examples/*.toml hold the built-in terrain scenarios: the same ground (the kernel's
    arrays), inputs, duration and model; `skidsteer run` takes body3d for them."""
    built = scenarios.get(name)
    filed = scenarios.load(f"examples/{name.replace('-', '_')}.toml")
    a, b = built.terrain.grid(0.506), filed.terrain.grid(0.506)
    for x, y in zip(a, b):
        assert np.array_equal(np.asarray(x), np.asarray(y))
    assert (filed.inputs.describe(), filed.duration) == (built.inputs.describe(), built.duration)
    assert scenarios.default_model(filed) == scenarios.default_model(built) == "body3d"


def test_a_wheel_off_the_map_at_the_start_is_a_parameter_error(p3at):
    """The CG on the map (x in [-2, 6] m) but the rear wheels 0.05 m behind its edge: one
    clear error naming the wheel before any work (not the edge's height extended)."""
    ground = _heightmap(tilted=False)
    x = -2.0 + p3at.geometry.cg_to_rear_axle - 0.05
    with pytest.raises(ParameterError, match=r"wheel 3 at the start.*off the terrain map"):
        simulate(model="body3d", terrain=ground, inputs=SpeedCommand.constant(0.3, 0.3),
                 duration=0.5, initial=InitialState(x=x), backend="scipy")


def test_a_run_that_leaves_the_map_is_an_error_naming_when_and_where(p3at, fast_backend):
    """The thesis's straight run (4.6 m in 5 s) on a flat map that ends at x = 3 m: an
    error naming a front wheel and the time its disc's front reached the edge, which the same
    run on a map long enough gives (the first sample with CG x + a + r past 3 m; the error
    names a sample, so they agree to the 0.01 s output spacing)."""
    a, r = p3at.geometry.cg_to_front_axle, p3at.geometry.wheel_radius
    z = np.zeros((17, 21))  # x in [-2, 3], y in [-2, 2], 0.25 m cells
    short = Heightmap(z, 0.25, (-2.0, -2.0))
    full = simulate(scenario="straight", model="body3d", terrain=_heightmap(tilted=False),
                    backend=fast_backend)
    k = int(np.argmax(full.pose[:, 0] + a + r > 3.0))
    with pytest.raises(SimulationError, match=r"wheel [12] left the terrain map") as err:
        simulate(scenario="straight", model="body3d", terrain=short, backend=fast_backend)
    t = float(str(err.value).split("t = ")[1].split(" s")[0])
    assert abs(t - full.t[k]) <= 0.0101


def test_a_pi_turn_in_3d_keeps_the_plane_models_chi_and_every_wheel_loaded(p3at, fast_backend):
    """The drive-in-the-loop turn of docs/mujoco.md (PI, left 0.3 m/s, right commanded to
    stop, friction circle) with the body's vertical dynamics (compliant tyres, roll, pitch,
    heave): χ = ψ̇ t/(v_R − v_L) over 2-4 s is slip's (0.701, to 1 %: both are 0.701 to three
    figures), and no wheel comes near lifting (every load above a quarter of the mean, where
    MuJoCo's wheels carry under 1 N for 20-44 % of the time and its χ falls to 0.613). So
    vertical dynamics alone do not lower χ; MuJoCo's hop does."""
    v = p3at.with_changes(**{"contact.law": "friction-circle"})
    cmd = SpeedCommand.constant(0.3, 0.0)
    chi = {}
    for model in ("slip", "body3d"):
        tr = simulate(v, inputs=cmd, duration=4.0, model=model, backend=fast_backend)
        sel = tr.t >= 2.0
        chi[model] = float(tr.velocity[sel, 2].mean()) * v.geometry.track / -0.3
        if model == "body3d":
            loads = np.column_stack([tr.outputs[f"N{i}"][sel] for i in range(1, 5)])
            assert loads.min() > 0.25 * v.weight / 4
    assert chi["body3d"] == pytest.approx(chi["slip"], rel=0.01)


def test_a_batch_run_that_leaves_the_map_fails_with_the_reason(p3at):
    """In a batch, of two PI runs on a flat map ending at x = 3 m (4 s from x = 0), the one
    at 0.2 m/s stays on it (ok) and the one at 1 m/s leaves it (failed, the reason naming
    a front wheel and the map)."""
    pytest.importorskip("numba")
    from skidsteer.batch import simulate_batch

    short = Heightmap(np.zeros((17, 21)), 0.25, (-2.0, -2.0))  # x in [-2, 3], y in [-2, 2]
    res = simulate_batch(p3at, inputs=[SpeedCommand.constant(0.2, 0.2),
                                       SpeedCommand.constant(1.0, 1.0)],
                         model="body3d", terrain=short, duration=4.0, method="ROS")
    assert list(res.status) == ["ok", "failed"]
    assert "left the terrain map" in res.reasons[1] and res.reasons[1].startswith("wheel ")


def test_the_contact_search_reads_only_the_contact_states(p3at):
    """What the compiled Jacobian's reuse rests on (``body3d.contact_states``): on random
    bumps, moving a velocity, a rate, a wheel spin or a PI integral (by a lot) leaves the
    four wheels' contact candidates as they were, and ``rhs_contacts`` on the old candidates
    is ``rhs`` of the moved state exactly; moving the position or the attitude by 1 mm or
    1 mrad moves them (so the list is not longer than it must be)."""
    terrain = Bumps.random(0.01, 0.6, seed=1)
    p = body3d.params(p3at, terrain)
    y = body3d.initial_state(InitialState(x=0.7, y=0.2, vx=0.4, yaw_rate=0.2), terrain, p3at)
    mode = MODE_CODES["pid"]

    def search(state):
        return body3d.rhs_contacts(list(state), 0.4, 0.5, mode, p, body3d.NO_CONTACTS,
                                   True)

    base = search(y)[2]
    assert all(k[0] >= 1 for k in base)  # every wheel has its candidate
    for j, name in enumerate(body3d.state_names):
        moved = y.copy()
        if name in body3d.contact_states:
            moved[j] += 1e-3
            assert search(moved)[2] != base, name
        else:
            moved[j] += 0.3
            xd, out, found = search(moved)
            assert found == base, name
            assert body3d.rhs_contacts(list(moved), 0.4, 0.5, mode, p, base, False)[:2] == (
                xd, out), name


def _fd_jacobian(deriv, ctx, t, y, lo, hi):
    """Forward differences of ``deriv`` as skidsteer.integrate.jacobian_fd takes them (step
    √eps·max(|y_j|, 1), the step actually taken), written out here."""
    f, g = np.empty(len(y)), np.empty(len(y))
    assert deriv(t, y, f, ctx)
    jac = np.zeros((len(y), len(y)))
    for j in range(lo, hi):
        yp = y.copy()
        yp[j] = y[j] + math.sqrt(np.finfo(float).eps) * max(abs(y[j]), 1.0)
        assert deriv(t, yp, g, ctx)
        jac[:, j] = (g - f) / (yp[j] - y[j])
    return f, jac


def test_the_compiled_jacobian_is_the_finite_differences_bit_for_bit(p3at):
    """The compiled backend's Jacobian for body3d (``compiled.jacobian_contacts``: the
    velocity, rate and wheel-spin columns on the contact search at the unperturbed state)
    against forward differences of the compiled derivative, at states along runs that
    cover the cases: rest with the rims at ground speed (stick), the incline's torque step
    on a tilted heightmap (slip, the front wheels lifted; the smooth profile's search),
    random bumps and a ledge's edge (the piecewise search, a wheel off the ground). The same arithmetic, so equal to the
    last bit (any difference in how a column is formed shows); one evaluation more than
    the columns (the search at the state itself)."""
    pytest.importorskip("numba")
    from skidsteer.backends import compiled

    k = compiled.kernels(body3d)
    lo, hi = compiled.jacobian_columns(body3d)
    runs = [
        {"scenario": "incline", "terrain": _heightmap(tilted=True)},
        {"terrain": Bumps.random(0.01, 0.6, seed=1), "inputs": SpeedCommand.constant(0.5, 0.5),
         "duration": 1.5},
        {"terrain": Step(0.04, distance=0.6, width=10.0), "duration": 1.5,
         "inputs": SpeedCommand.constant(1.0, 1.0), "initial": InitialState(x=9.9, vx=1.0)},
    ]
    lifted, searches = 0, set()
    for kw in runs:
        tr = simulate(model="body3d", backend="compiled", **kw)
        run = scenarios.prepare_run(tr.vehicle, kw.get("scenario"), kw.get("inputs"),
                                    kw["terrain"], kw.get("duration"), kw.get("initial"))
        p = body3d.params(run.vehicle, run.terrain)
        searches.add(p.pieces)
        ctx = compiled.context(run.inputs, p)
        for s in range(0, len(tr.t), max(1, len(tr.t) // 25)):
            y, t = np.ascontiguousarray(tr.states[s]), float(tr.t[s])
            lifted += tr.outputs["min_load_ratio"][s] < 0
            f, want = _fd_jacobian(k.derivative, ctx, t, y, lo, hi)
            jac = np.full((len(y), len(y)), np.nan)
            ok, evals = k.jacobian(ctx, t, y, f, jac, lo, hi, np.empty(len(y)),
                                   np.empty(len(y)))
            assert ok and evals == hi - lo + 1
            assert np.array_equal(jac, want), (kw, s, np.abs(jac - want).max())
    assert lifted and searches == {0, 1}  # a lifted wheel; the smooth and piecewise search
