"""MuJoCo on our ground: the MJCF height field is our terrain (MuJoCo's hfield conventions:
extent, [0, 1] rescaling, row order), and the MuJoCo run on it starts on it and stops when
it leaves it."""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.terrain import Bumps, FrictionMap, Heightmap, Plane, Step
from skidsteer.views.export import HFIELD_REFINE, hfield_of, to_mjcf

mujoco = pytest.importorskip("mujoco")


def ground_heights(xml, x, y):
    """MuJoCo's ground height under each (x, y): a ray straight down from z = 10 m."""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    ground = m.geom("ground").id
    gid = np.zeros(1, np.int32)
    out = []
    for xi, yi in zip(x, y):
        # geom group 0 only: the ground (the robot's geoms are in groups 1 and 3)
        dist = mujoco.mj_ray(m, d, np.array([xi, yi, 10.0]), np.array([0.0, 0.0, -1.0]),
                             np.array([1, 0, 0, 0, 0, 0], np.uint8), 1, -1, gid)
        assert gid[0] == ground
        out.append(10.0 - dist)
    return np.array(out)


def test_hfield_nodes_are_our_nodes_rows_along_y():
    """An asymmetric map (rising 3x faster along y than x, offset origin): MuJoCo's ground at
    every node is the node's height (to float32 rounding of the [0, 1] elevation times the
    0.4 m range: 1e-6 m)."""
    xs, ys = np.arange(6) * 0.5 + 1.0, np.arange(4) * 0.5 - 2.0
    xx, yy = np.meshgrid(xs, ys)
    z = 0.02 * (xx - 1.0) + 0.06 * (yy + 2.0) + 0.05 * np.sin(3 * xx) * np.cos(2 * yy)
    hm = Heightmap(z, 0.5, (1.0, -2.0))
    xml = to_mjcf(ss.pioneer3at(), hm)
    hf = hfield_of(hm)
    assert hf.z.shape == (3 * HFIELD_REFINE + 1, 5 * HFIELD_REFINE + 1)
    # the nodes, kept away from the map's outer edge by 1e-7 m so the ray hits the field
    px = np.clip(xx.ravel(), 1.0 + 1e-7, 3.5 - 1e-7)
    py = np.clip(yy.ravel(), -2.0 + 1e-7, -0.5 - 1e-7)
    np.testing.assert_allclose(ground_heights(xml, px, py), hm.height(px, py), atol=1e-6)


def test_mujoco_ground_is_ours_within_the_linear_interpolation_bound():
    """Between nodes MuJoCo's triangles deviate from our bicubic by at most c²/4 · max|z''|
    (linear interpolation's bound h²/8 · max|f''| along a cell diagonal h = c√2), which at
    the refined cell c = 0.1/4 m is 0.3 mm on these 3 cm bumps; plus float32 rounding."""
    b = Bumps.sine(0.03, 1.0)
    extent = (-1.0, 1.0, -1.0, 1.0)
    xml = to_mjcf(ss.pioneer3at(), b, extent=extent)
    c = hfield_of(b, extent).dx
    rng = np.random.default_rng(4)
    x, y = rng.uniform(-0.95, 0.95, (2, 400))
    k = 2 * math.pi / 1.0
    curvature = 0.03 * 2 * k * k  # |∂²z| of h sin(kx) sin(ky) along a diagonal, at most 2hk²
    gap = np.abs(ground_heights(xml, x, y) - b.height(x, y))
    assert gap.max() <= c * c / 4 * curvature + 1e-6
    assert gap.max() > 0  # the triangles are not the bicubic: the test can see a gap


def test_a_step_along_x_is_sampled_finely_along_and_coarsely_across():
    st = Step(0.09, distance=1.0)
    hf = hfield_of(st, (0.0, 2.0, -1.0, 1.0))
    assert hf.dx == pytest.approx(st.edge_radius / 4, rel=0.01) and hf.dy == 0.25
    xml = to_mjcf(ss.pioneer3at(), st, extent=(0.0, 2.0, -1.0, 1.0))
    x = np.array([0.5, 0.99, 1.0, 1.01, 1.5])
    np.testing.assert_allclose(ground_heights(xml, x, 0.3 + 0 * x), st.height(x, 0.3),
                               atol=2e-4)  # the arc of radius 1 cm at 2.5 mm cells: ρ(1-cos)


def test_export_refuses_what_mujoco_cannot_carry():
    with pytest.raises(ss.ParameterError, match="extent: required"):
        to_mjcf(ss.pioneer3at(), Step(0.05))
    with pytest.raises(ss.ParameterError, match="at most"):
        hfield_of(Bumps.sine(0.01, 0.1), (-100, 100, -100, 100))


def test_mujoco_run_on_a_heightmap_starts_on_it_and_reports_leaving_it():
    """A tilted 5° heightmap along x: the robot settles at the ground height under it (CG
    cg_height above the slope within 1 cm: the pitch moves the CG by ~h·sin 5°) and driving off
    the 2 m map stops with the time and place."""
    from skidsteer.backends.mujoco import simulate_mujoco
    plane = Plane.from_degrees(5.0)
    hm = Heightmap.sample(plane, 0.25, (-1.0, 1.0, -1.0, 1.0))
    v = ss.pioneer3at()
    tr = simulate_mujoco(v, inputs=ss.Hold(), terrain=hm, duration=0.2)
    z_expected = v.geometry.cg_height / math.cos(plane.slope)
    assert tr.pose[0, 2] == pytest.approx(z_expected, abs=0.01)
    with pytest.raises(ss.SimulationError, match=r"left the terrain map at t = .* s: CG at"):
        simulate_mujoco(v, inputs=ss.SpeedCommand.constant(0.8, 0.8), terrain=hm, duration=3.0)


def test_compare_takes_any_model_with_a_mujoco_drive_law(monkeypatch):
    """compare goes through the protocol: a model module naming its ``mujoco_drive`` is
    comparable; one without is refused by name; a plane model refuses other ground."""
    from skidsteer.backends.mujoco import comparable_models, drive_for
    from skidsteer.models import MODELS
    from skidsteer.workflows.compare import compare

    assert comparable_models() == sorted(set(comparable_models()) | {"coulomb", "slip"})
    with pytest.raises(ss.ParameterError, match="'thesis-listing': MuJoCo has no drive law"):
        drive_for("thesis-listing")
    monkeypatch.setattr(MODELS["thesis-listing"], "mujoco_drive", "envelope", raising=False)
    assert drive_for("thesis-listing") == "envelope"
    assert "thesis-listing" in comparable_models()
    sc = ss.scenarios.Scenario("ledge", "", ss.SpeedCommand.constant(0.2, 0.2), 0.5,
                               terrain=Step(0.03))
    with pytest.raises(ss.ParameterError, match="model 'slip' runs on a plane with one µ only"):
        compare(ss.pioneer3at(), sc, model="slip")


def test_mujocos_p3at_at_0_5_m_s_climbs_a_5_5_cm_ledge_and_not_7_5_cm():
    """The two sides of the bracket benchmarks/sill_mujoco.py finds at 0.5 m/s (6.61 climbed,
    6.74 cm not, 2026-12-24; docs/terrain.md), a centimetre either side of it: the rear axle
    stalls at the 10 N*m side-torque limit on the higher one."""
    from skidsteer.workflows.compare import sill_run

    v = ss.pioneer3at()
    assert sill_run(v, 0.055, 0.5)[0]
    climbed, tr = sill_run(v, 0.075, 0.5)
    assert not climbed
    assert np.abs(tr.outputs["tau_left"]).max() >= 0.99 * v.drive.max_side_torque


def test_mujocos_crawl_brackets_the_rigid_wheel_sill_limit():
    """At a crawl (0.1 m/s under the PI loop) MuJoCo's P3-AT climbs a ledge 15 % below the
    derived quasi-static rigid-wheel limit for its 1 cm edge radius (body3d.climbable_sill:
    2.24 cm, the rear axle) and not one 15 % above it. benchmarks/sill_mujoco.py bisects it to
    2.23 cm climbed, 2.37 cm not (2026-12-24, on the tyre joints; the same as on rigid wheels
    on 2026-12-23), 0.4 % below and 6 % above the limit: ±15 % is the bracket's width with
    room for MuJoCo's soft contact, and a model that lost the rear axle's stall (climbing
    2.6 cm) or could not lift the front (failing at 1.9 cm) would fail it."""
    from skidsteer.models.body3d import climbable_sill
    from skidsteer.workflows.compare import sill_run

    v = ss.pioneer3at()
    limit = climbable_sill(v, edge_radius=0.01)["limit"]
    assert limit == pytest.approx(0.0224, abs=5e-5)
    assert sill_run(v, 0.85 * limit, 0.1)[0]
    climbed, tr = sill_run(v, 1.15 * limit, 0.1)
    assert not climbed
    assert np.abs(tr.outputs["tau_left"]).max() >= 0.99 * v.drive.max_side_torque  # stalled


def test_an_ice_patch_reaches_each_wheel_in_mujoco():
    """A friction map in MuJoCo: each wheel meets its own copy of the ground, whose µ is set
    every step to the map's under that wheel. Held wheels pushed at 0.5 m/s on a map of ice
    (µ 0.1 under the whole robot) stop where the same robot stops on a plain plane of µ 0.1
    (1e-3: the same run but for the ground copies) and in Coulomb's v²/(2 µ g) = 12.7 cm
    (measured −0.8 %; 3 % for MuJoCo's soft contacts and the body's braking pitch on its
    tyres, at most 5 mrad here; at µ 0.506 the pitch reaches 30 mrad and lifts the rear wheels, and
    the robot stops 15 % short of the point mass's 2.5 cm, as body3d on the same tyre does
    (2.06 cm, 36 mrad, measured), so that µ is not checked against the formula); and the
    export alone refuses the map."""
    from skidsteer.backends.mujoco import simulate_mujoco

    v = ss.pioneer3at()
    ice = FrictionMap(np.full((5, 5), 0.1), 1.0, (-2.0, -2.0))
    stops = []
    for vehicle, ground in ((v, Plane(friction_map=ice)),
                            (v.with_changes(**{"tyre.friction_coefficient": 0.1}), Plane())):
        tr = simulate_mujoco(vehicle, inputs=ss.Hold(), terrain=ground, duration=2.0,
                             initial=ss.scenarios.InitialState(vx=0.5))
        assert abs(tr.velocity[-1, 0]) < 1e-4  # stopped (the rocking on the tyres settled)
        stops.append(tr.pose[-1, 0])
    assert stops[0] == pytest.approx(stops[1], rel=1e-3)
    assert stops[0] == pytest.approx(0.25 / (2 * 0.1 * 9.80665), rel=0.03)
    with pytest.raises(ss.ParameterError, match="an MJCF file cannot carry it"):
        to_mjcf(v, Plane(friction_map=ice))


def test_sensitivity_band_on_3d_ground_reports_height_and_pitch():
    """The MuJoCo side of compare on a terrain scenario: its band over the numerical settings
    carries the CG's final height and largest pitch. A 2 cm ledge at 0.3 m/s, 1.5 s: the robot
    is on top in every variant (z = cg_height + 2 cm within 5 mm: the settling sinkage and
    pitch), pitching by 2-15° on the way."""
    from skidsteer.workflows.compare import sensitivity_band

    sc = ss.scenarios.Scenario("ledge", "", ss.SpeedCommand.constant(0.3, 0.3), 1.5,
                               terrain=Step(0.02, distance=0.3))
    band = sensitivity_band(ss.pioneer3at(), sc)
    h = ss.pioneer3at().geometry.cg_height
    for z in band.values["final_z"].values():
        assert z == pytest.approx(h + 0.02, abs=0.005)
    for p in band.values["max_abs_pitch"].values():
        assert math.radians(2) < p < math.radians(15)


def test_the_suspension_is_exported_as_sprung_slide_joints():
    """A ``[suspension]`` becomes one slide joint per wheel with the spring's stiffness,
    damping and travel, starting at its static compression, the sprung load over the
    stiffness (the static split less the wheel's own weight); held on level ground in MuJoCo it
    stays there, and the chassis stands where the rigid one stands. 2 % covers MuJoCo's soft contact (the tyre's penetration
    moves the whole body, not the springs) and the settling left after 3 s (damping ratio
    about 0.3 at this stiffness)."""
    import dataclasses

    from skidsteer.physics.loads import static_loads
    from skidsteer.vehicle import STANDARD_GRAVITY, Suspension
    from skidsteer.views.export import mass_layout

    k_s = 20_000.0
    vehicle = dataclasses.replace(ss.pioneer3at(), suspension=Suspension(k_s, 300.0, 0.03))
    xml = to_mjcf(vehicle, mode="hold")
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    for i in range(4):
        j = model.joint(f"susp{i + 1}")
        assert j.type[0] == mujoco.mjtJoint.mjJNT_SLIDE
        assert model.jnt_stiffness[j.id] == k_s and model.dof_damping[j.dofadr[0]] == 300.0
        assert tuple(model.jnt_range[j.id]) == (0.0, 0.03)
    m_w = mass_layout(vehicle).wheel_mass
    want = [(n - m_w * STANDARD_GRAVITY) / k_s for n in static_loads(vehicle, ss.FLAT, 0.0)]
    susp = [model.joint(f"susp{i + 1}").qposadr[0] for i in range(4)]
    # the model starts at its static compression (qpos0 = ref), the chassis at cg_height
    np.testing.assert_allclose(data.qpos[susp], want, rtol=1e-9)
    assert data.qpos[2] == pytest.approx(vehicle.geometry.cg_height, abs=1e-12)
    mujoco.mj_forward(model, data)
    z = []
    while data.time < 3.0:
        mujoco.mj_step(model, data)
        z.append(data.qpos[2])
    np.testing.assert_allclose(data.qpos[susp], want, rtol=0.02)
    # the chassis at rest where the rigid vehicle's stands: within 0.5 mm, a third of the
    # 1.5 mm the springs' compression would lower it if the wheels were not at its rest
    rigid = mujoco.MjModel.from_xml_string(to_mjcf(ss.pioneer3at(), mode="hold"))
    rest = mujoco.MjData(rigid)
    rz = []
    while rest.time < 3.0:
        mujoco.mj_step(rigid, rest)
        rz.append(rest.qpos[2])
    assert abs(data.qpos[2] - rest.qpos[2]) < 5e-4
    # and it starts there: over the 3 s it moves under a quarter of the springs' 3.5-4.1 mm
    # compression (0.65 mm: the contacts' own 0.3 mm sink, which the rigid one shows too,
    # rings on the springs), where from full droop it fell through 2.3 mm and rose again
    assert np.ptp(z) < 0.25 * min(want)
