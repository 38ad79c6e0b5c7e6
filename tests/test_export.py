"""MJCF / URDF export: well-formed, mass-consistent, loadable; bad input rejected."""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.vehicle import ParameterError
from skidsteer.views import export
from skidsteer.workflows.cli import add_compare


def test_urdf_links_joints_and_masses(p3at):
    root = ET.fromstring(export.to_urdf(p3at))
    links = {lk.get("name"): lk for lk in root.iter("link")}
    assert set(links) == {"base_link", *export.WHEEL_NAMES}
    masses = {n: float(lk.find("inertial/mass").get("value")) for n, lk in links.items()}
    # the assembly weighs what the vehicle does; each wheel the vendor's 1.2 kg (NOTES.md)
    assert sum(masses.values()) == pytest.approx(p3at.mass.mass, rel=1e-9)
    assert masses["wheel1_fl"] == pytest.approx(1.2, rel=1e-3)
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert len(joints) == 4 and all(j.get("type") == "continuous" for j in joints.values())
    # wheel 1 front-left: +a forward, +t/2 left, r − h below the CG (REP-103)
    g = p3at.geometry
    xyz = [float(v) for v in joints["wheel1_fl_joint"].find("origin").get("xyz").split()]
    assert xyz == pytest.approx([g.cg_to_front_axle, g.track / 2, g.wheel_radius - g.cg_height])
    # the assembly's CG is the vehicle's: Σ m p = 0 over chassis CG and wheel centres
    moment = masses["base_link"] * np.array(
        [float(v) for v in links["base_link"].find("inertial/origin").get("xyz").split()])
    for name, j in joints.items():
        p = np.array([float(v) for v in j.find("origin").get("xyz").split()])
        moment += masses[name.removesuffix("_joint")] * p
    assert moment == pytest.approx(np.zeros(3), abs=1e-9)
    cyl = links["wheel2_fr"].find("collision/geometry/cylinder")
    assert float(cyl.get("radius")) == g.wheel_radius and float(cyl.get("length")) == g.wheel_width


def test_mass_layout_keeps_izz_and_fixes_the_triangle_inequality(p3at):
    lay = export.mass_layout(p3at)
    assert lay.adjusted  # Table 2.3 cannot be a rigid body's inertia with these wheels
    assert lay.vehicle_inertia[2, 2] == pytest.approx(p3at.mass.izz, rel=1e-12)
    ev = np.linalg.eigvalsh(lay.chassis_inertia)
    assert ev[0] > 0 and ev[2] <= ev[0] + ev[1]
    # a plausible vehicle whose inertia already fits is left untouched
    big = p3at.with_changes(**{"mass.ixx": 0.9, "mass.iyy": 0.9, "mass.izz": 1.4})
    lay = export.mass_layout(big)
    assert not lay.adjusted
    assert np.diag(lay.vehicle_inertia) == pytest.approx([0.9, 0.9, 1.4], rel=1e-12)


def test_mass_layout_rejects_impossible_vehicles(p3at):
    with pytest.raises(ParameterError, match="mass.izz"):
        export.mass_layout(p3at.with_changes(**{"mass.izz": 0.1}))
    with pytest.raises(ParameterError, match="cg_height"):
        export.mass_layout(p3at.with_changes(**{"geometry.cg_height": 0.05}))


def test_write_and_bad_formats(p3at, tmp_path):
    out = tmp_path / "robot.urdf"
    export.write(p3at, "urdf", out)
    assert ET.parse(out).getroot().tag == "robot"
    with pytest.raises(ParameterError, match="format"):
        export.write(p3at, "sdf", tmp_path / "x.sdf")
    with pytest.raises(ParameterError, match="slope"):
        export.write(p3at, "urdf", tmp_path / "y.urdf", terrain=ss.Plane.from_degrees(5))
    with pytest.raises(ParameterError, match="mode"):
        export.to_mjcf(p3at, mode="warp")
    assert not (tmp_path / "x.sdf").exists() and not (tmp_path / "y.urdf").exists()


def test_cli_export(p3at, tmp_path):
    import argparse

    parser = argparse.ArgumentParser()
    add_compare(parser.add_subparsers(dest="command"))
    out = tmp_path / "p3at.xml"
    args = parser.parse_args(["export", "--format", "mjcf", "--slope-deg", "10", "-o", str(out)])
    assert args.func(args) == 0
    ground = ET.parse(out).getroot().find("worldbody/geom")
    q = [float(v) for v in ground.get("quat").split()]
    assert 2 * math.degrees(math.acos(q[0])) == pytest.approx(10.0)  # the plane is tilted 10°
    args = parser.parse_args(["export", "--format", "urdf", "-o", str(tmp_path / "no/x.urdf")])
    with pytest.raises(ParameterError, match="does not exist"):
        args.func(args)


@pytest.mark.parametrize("mode", ["torque", "speed", "hold"])
def test_mjcf_loads_in_mujoco_with_the_vehicles_mass(p3at, mode):
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(
        export.to_mjcf(p3at, ss.Plane.from_degrees(10), mode=mode))
    # torque: a motor per wheel, sides chained; hold and speed: four wheel locks (speed moves
    # their targets at run time), no actuators
    assert model.nbody == 6 and model.nu == (4 if mode == "torque" else 0)
    assert model.neq == (2 if mode == "torque" else 4)
    assert model.body_subtreemass[1] == pytest.approx(p3at.mass.mass, rel=1e-9)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # subtree CG of the chassis is the vehicle CG, h above the plane along its normal
    normal = ss.Plane.from_degrees(10).rotation()[:, 2]
    assert data.subtree_com[1] @ normal == pytest.approx(p3at.geometry.cg_height, abs=1e-9)


def test_mjcf_at_mujoco_defaults_keeps_the_physics_only(p3at):
    mujoco = pytest.importorskip("mujoco")
    text = export.to_mjcf(p3at, mujoco_defaults=True)
    assert "solref" not in text and "impratio" not in text and "integrator" not in text
    model = mujoco.MjModel.from_xml_string(text)
    default = mujoco.MjModel.from_xml_string("<mujoco/>")
    assert model.opt.timestep == default.opt.timestep
    assert model.opt.integrator == default.opt.integrator
    assert model.opt.cone == default.opt.cone
    assert model.body_subtreemass[1] == pytest.approx(p3at.mass.mass, rel=1e-9)
    assert model.geom_friction[model.geom("wheel1_fl_contact").id][0] == pytest.approx(
        p3at.tyre.friction_coefficient)
