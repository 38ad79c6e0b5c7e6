"""Runs you can watch (skidsteer.views.watch): the MCAP file opens with the `mcap` reader, every
channel has its Foxglove schema and holds what the run computed, in REP-103 frames."""

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.cli import main
from skidsteer.physics.frames import rot_x, rot_y, rot_z
from skidsteer.views import watch

pytest.importorskip("mcap")
from mcap.reader import make_reader


def read_back(path):
    """{topic: (schema name, schema encoding, message encoding, [(log_time ns, dict)])}."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        out = {}
        for schema, channel, message in reader.iter_messages():
            entry = out.setdefault(channel.topic, (schema.name, schema.encoding,
                                                   channel.message_encoding, []))
            entry[3].append((message.log_time, json.loads(message.data)))
        return out


def quat_matrix(q):
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.fixture(scope="module")
def slope_run():
    # a turn on a 10° slope, so that roll, pitch and yaw all move
    return ss.simulate(ss.pioneer3at(), inputs=ss.ConstantTorque(3.0, 6.0), duration=1.0,
                       terrain=ss.Plane.from_degrees(10, uphill_deg=30))


def test_every_channel_has_its_foxglove_schema_and_a_message_per_sample(slope_run, tmp_path):
    path = tmp_path / "run.mcap"
    counts = watch.write_mcap(slope_run, path)
    got = read_back(path)
    assert set(got) == set(watch.TOPICS) == {"/tf", "/pose", "/footprint", "/terrain",
                                             "/wheels"}
    for topic, (schema, sch_enc, msg_enc, msgs) in got.items():
        assert schema == watch.TOPICS[topic] and (sch_enc, msg_enc) == ("jsonschema", "json")
        assert len(msgs) == counts[topic]
    assert got["/tf"][0] == "foxglove.FrameTransforms"
    assert got["/pose"][0] == "foxglove.PoseInFrame"
    assert got["/footprint"][0] == got["/terrain"][0] == "foxglove.SceneUpdate"
    n = len(slope_run.t)
    assert counts["/tf"] == counts["/pose"] == counts["/wheels"] == n
    times = [t for t, _ in got["/pose"][3]]
    np.testing.assert_allclose(np.array(times) * 1e-9, slope_run.t, atol=1e-9)  # 1 ns stamps


def test_the_pose_is_the_runs_world_pose_as_a_transform_tree(slope_run, tmp_path):
    path = tmp_path / "run.mcap"
    watch.write_mcap(slope_run, path)
    got = read_back(path)
    for j in (0, len(slope_run.t) // 2, len(slope_run.t) - 1):
        tfs = {tf["child_frame_id"]: tf for tf in got["/tf"][3][j][1]["transforms"]}
        assert set(tfs) == {"base_link", *watch.WHEELS}
        base = tfs["base_link"]
        assert base["parent_frame_id"] == "world"
        x, y, z, roll, pitch, yaw = slope_run.pose[j]
        assert [base["translation"][k] for k in "xyz"] == pytest.approx([x, y, z], abs=1e-12)
        # R = Rz(yaw) Ry(pitch) Rx(roll) (skidsteer.physics.frames), rebuilt from the quaternion
        np.testing.assert_allclose(quat_matrix(base["rotation"]),
                                   rot_z(yaw) @ rot_y(pitch) @ rot_x(roll), atol=1e-12)
        pose = got["/pose"][3][j][1]
        assert pose["frame_id"] == "world" and pose["pose"]["orientation"] == base["rotation"]
        # the wheel frames sit at the wheel centres, front-left first (REP-103: y left)
        g = slope_run.vehicle.geometry
        fl = tfs["wheel_1"]["translation"]
        assert (fl["x"], fl["y"], fl["z"]) == pytest.approx(
            (g.cg_to_front_axle, g.track / 2, g.wheel_radius - g.cg_height))
        assert tfs["wheel_4"]["translation"]["y"] < 0 < tfs["wheel_3"]["translation"]["y"]


def test_footprint_terrain_and_loads(slope_run, tmp_path):
    path = tmp_path / "run.mcap"
    watch.write_mcap(slope_run, path)
    got = read_back(path)
    g = slope_run.vehicle.geometry
    (_, fp), = got["/footprint"][3]
    ent, = fp["entities"]
    assert ent["frame_id"] == "base_link" and ent["frame_locked"]
    assert len(ent["cubes"]) == 1 and len(ent["cylinders"]) == 4
    assert ent["cubes"][0]["size"] == {"x": g.body_length, "y": g.body_width,
                                       "z": g.body_height}
    assert {c["size"]["x"] for c in ent["cylinders"]} == {2 * g.wheel_radius}
    # the terrain mesh lies in the plane: every corner normal to the plane's z axis
    (_, ter), = got["/terrain"][3]
    tri, = ter["entities"][0]["triangles"]
    normal = slope_run.terrain.rotation()[:, 2]
    pts = np.array([[p[k] for k in "xyz"] for p in tri["points"]])
    np.testing.assert_allclose(pts @ normal, 0.0, atol=1e-12)
    assert len(tri["indices"]) == 6
    # the loads: the four normal loads carry the weight's component normal to the plane
    # (no motion along the normal); 1 % for the run's load transfer under acceleration,
    # which moves load between wheels but not their sum
    m = slope_run.vehicle.mass.mass
    wheels = [msg for _, msg in got["/wheels"][3]]
    total = np.array([sum(w[f"N{i}"] for i in range(1, 5)) for w in wheels])
    np.testing.assert_allclose(total, m * 9.80665 * math.cos(math.radians(10)), rtol=1e-2)
    # the coulomb model has no motor: its currents are null, not NaN (JSON has no NaN)
    assert all(w["current_left"] is None for w in wheels)
    assert all(isinstance(w["tau_left"], float) for w in wheels)


def test_run_and_track_take_mcap_on_the_command_line(tmp_path, capsys):
    out = tmp_path / "c.mcap"
    assert main(["run", "curve", "--duration", "0.3", "--mcap", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert f"wrote {out}" in stdout and "Foxglove" in stdout
    assert set(read_back(out)) == set(watch.TOPICS)
    assert main(["run", "curve", "--duration", "0.3", "--mcap", str(tmp_path / "c.txt")]) == 2
    assert "--mcap" in capsys.readouterr().err
    assert not (tmp_path / "c.txt").exists()


def test_rerun_recording(slope_run, tmp_path):
    pytest.importorskip("rerun")
    path = tmp_path / "run.rrd"
    watch.log_rerun(slope_run, path)
    # read back with rerun's own command line (`rerun rrd print`, shipped with rerun-sdk)
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    done = subprocess.run([exe, "rrd", "print", str(path)], capture_output=True, text=True,
                          check=False, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    paths = set(re.findall(r"/(?:world|wheels)[\w/]*", done.stdout))
    assert {"/world/base_link", "/world/base_link/body", "/world/terrain",
            *(f"/world/base_link/{w}" for w in watch.WHEELS),
            *(f"/wheels/N{i}" for i in range(1, 5))} <= paths


def test_a_closed_loop_run_as_mcap(tmp_path, capsys):
    """track --mcap: the closed loop's plane path as the world pose (flat ground: the CG at
    cg_height, level), its rim speeds and torques on /wheels (no loads: not kept)."""
    out = tmp_path / "t.mcap"
    assert main(["track", "line", "--model", "unicycle", "--backend", "scipy", "--mcap",
                 str(out)]) == 0
    capsys.readouterr()
    got = read_back(out)
    assert set(got) == set(watch.TOPICS)
    h = ss.pioneer3at().geometry.cg_height
    poses = [m["pose"] for _, m in got["/pose"][3]]
    assert all(p["position"]["z"] == pytest.approx(h) for p in poses)
    assert all(abs(p["orientation"]["x"]) < 1e-12 and abs(p["orientation"]["y"]) < 1e-12
               for p in poses)  # level: a rotation about z only
    xs = [p["position"]["x"] for p in poses]
    assert xs[-1] - xs[0] > 1.0  # it drove along the line
    wheels = [m for _, m in got["/wheels"][3]]
    assert all(w["N1"] is None for w in wheels) and wheels[-1]["rim_left"] is not None


def test_the_terrain_mesh_follows_3d_ground(slope_run):
    """On ground other than a plane the mesh is a grid on the terrain's own surface: every
    vertex at the terrain's height there, the step's rise between its two sides."""
    import dataclasses

    from skidsteer.physics.terrain import Step

    step = Step(rise=0.05, distance=0.5)
    run = dataclasses.replace(slope_run, terrain=step)
    verts, idx = watch.terrain_mesh(run)
    np.testing.assert_allclose(verts[:, 2], step.height(verts[:, 0], verts[:, 1]), atol=1e-12)
    assert len(idx) == 6 * 40 * 40 and max(idx) == len(verts) - 1
    # nodes lie on both plateaus, away from the 1 cm edge rounding: the whole rise, to 1 mm
    assert verts[:, 2].max() - verts[:, 2].min() == pytest.approx(0.05, abs=1e-3)
