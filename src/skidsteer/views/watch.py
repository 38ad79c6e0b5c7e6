"""Runs you can watch: a trajectory as an MCAP file for Foxglove, or a rerun recording.

:func:`write_mcap` writes a :class:`~skidsteer.trajectory.Trajectory` with the `mcap`
library, JSON-encoded messages under Foxglove's well-known schemas (the schema encoding
``jsonschema``, the message encoding ``json``: Foxglove reads both without a plugin, and any
MCAP reader can decode them with ``json.loads``). The channels:

==============  =========================  ==================================================
topic           schema                     what
==============  =========================  ==================================================
``/tf``         ``foxglove.FrameTransforms``  the transform tree: ``world`` → ``base_link`` (the
                                           CG: position and attitude) → ``wheel_1..4``
                                           (the wheel centres, spinning with the rim angle)
``/pose``       ``foxglove.PoseInFrame``   the CG's pose in ``world``
``/footprint``  ``foxglove.SceneUpdate``   the body box and the four wheels as entities in
                                           ``base_link`` (``frame_locked``: they move with it)
``/terrain``    ``foxglove.SceneUpdate``   the ground under the run, a triangle mesh in
                                           ``world`` (a plane: two triangles)
``/wheels``     ``skidsteer.WheelForces``  per wheel the normal load ``N`` and tyre forces
                                           ``Fx``, ``Fy`` (N, body axes), per side the
                                           delivered torque (N·m), rim speed (m/s) and
                                           motor current (A); ``null`` where the run has no
                                           such figure (no motor model; a closed-loop run
                                           keeps no loads): plain JSON, plotted field by field
==============  =========================  ==================================================

Frames follow REP-103 as the rest of skidsteer (x forward, y left, z up); quaternions are
``(x, y, z, w)`` of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (:data:`skidsteer.trajectory.POSE_NAMES`).
Wheels are numbered as in the thesis: 1 front-left, 2 front-right, 3 rear-left, 4 rear-right.

:func:`log_rerun` logs the same to `rerun <https://rerun.io>`_ (``pip install
"skidsteer[watch]"``): the transform tree, the footprint, the ground plane and the wheel
forces as scalar time series, into a ``.rrd`` file.
"""

from __future__ import annotations

import json
import math
import os
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from ..models.base import plane_pose
from ..vehicle import ParameterError, atomic_output

if TYPE_CHECKING:
    from ..trajectory import Trajectory

WHEELS = ("wheel_1", "wheel_2", "wheel_3", "wheel_4")
"""Child frames of ``base_link``: front-left, front-right, rear-left, rear-right."""

_TIME = {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0},
                                          "nsec": {"type": "integer", "minimum": 0}}}
_VEC3 = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_QUAT = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}
_POSE = {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}}
_COLOR = {"type": "object", "properties": {k: {"type": "number"} for k in "rgba"}}
_FRAME_TRANSFORM = {
    "type": "object", "title": "foxglove.FrameTransform",
    "properties": {"timestamp": _TIME, "parent_frame_id": {"type": "string"},
                   "child_frame_id": {"type": "string"}, "translation": _VEC3,
                   "rotation": _QUAT}}
_CUBE = {"type": "object", "properties": {"pose": _POSE, "size": _VEC3, "color": _COLOR}}
_CYLINDER = {"type": "object", "properties": {
    "pose": _POSE, "size": _VEC3, "bottom_scale": {"type": "number"},
    "top_scale": {"type": "number"}, "color": _COLOR}}
_TRIANGLES = {"type": "object", "properties": {
    "pose": _POSE, "points": {"type": "array", "items": _VEC3}, "color": _COLOR,
    "colors": {"type": "array", "items": _COLOR},
    "indices": {"type": "array", "items": {"type": "integer", "minimum": 0}}}}
_ENTITY = {"type": "object", "title": "foxglove.SceneEntity", "properties": {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"},
    "lifetime": _TIME, "frame_locked": {"type": "boolean"},
    "metadata": {"type": "array", "items": {"type": "object", "properties": {
        "key": {"type": "string"}, "value": {"type": "string"}}}},
    **{k: {"type": "array", "items": {}} for k in ("arrows", "spheres", "lines", "texts",
                                                   "models")},
    "cubes": {"type": "array", "items": _CUBE},
    "cylinders": {"type": "array", "items": _CYLINDER},
    "triangles": {"type": "array", "items": _TRIANGLES}}}

SCHEMAS = {
    "foxglove.FrameTransforms": {
        "type": "object", "title": "foxglove.FrameTransforms",
        "properties": {"transforms": {"type": "array", "items": _FRAME_TRANSFORM}}},
    "foxglove.PoseInFrame": {
        "type": "object", "title": "foxglove.PoseInFrame",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE}},
    "foxglove.SceneUpdate": {
        "type": "object", "title": "foxglove.SceneUpdate",
        "properties": {"deletions": {"type": "array", "items": {}},
                       "entities": {"type": "array", "items": _ENTITY}}},
    "skidsteer.WheelForces": {
        "type": "object", "title": "skidsteer.WheelForces",
        "properties": {"timestamp": _TIME, **{
            f"{q}{i}": {"type": ["number", "null"]} for q in ("N", "Fx", "Fy")
            for i in range(1, 5)},
            **{f"{q}_{s}": {"type": ["number", "null"]}
               for q in ("tau", "rim", "current") for s in ("left", "right")}}},
    "skidsteer.YawRates": {
        "type": "object", "title": "skidsteer.YawRates",
        "properties": {"timestamp": _TIME},
        "additionalProperties": {"type": ["number", "null"]}},
    "skidsteer.LoggedWheels": {
        "type": "object", "title": "skidsteer.LoggedWheels",
        "properties": {"timestamp": _TIME, **{k: {"type": ["number", "null"]} for k in (
            "wheel_left", "wheel_right", "current_left", "current_right", "model_current_left",
            "model_current_right")}}},
}
"""JSON schemas of the messages, Foxglove's where one exists (the fields skidsteer fills, as
Foxglove's JSON schemas name them; `foxglove/schemas <https://github.com/foxglove/schemas>`_)."""

TOPICS = {"/tf": "foxglove.FrameTransforms", "/pose": "foxglove.PoseInFrame",
          "/footprint": "foxglove.SceneUpdate", "/terrain": "foxglove.SceneUpdate",
          "/wheels": "skidsteer.WheelForces"}
"""Every channel :func:`write_mcap` writes and its schema."""


def quaternion(roll: float, pitch: float, yaw: float) -> dict[str, float]:
    """``(x, y, z, w)`` of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (fixed-axis roll, pitch, yaw, rad)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return {"x": sr * cp * cy - cr * sp * sy, "y": cr * sp * cy + sr * cp * sy,
            "z": cr * cp * sy - sr * sp * cy, "w": cr * cp * cy + sr * sp * sy}


def _stamp(t: float) -> dict[str, int]:
    ns = round(t * 1e9)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def wheel_centres(traj: Trajectory) -> np.ndarray:
    """(4, 3) wheel centres in ``base_link`` (m): ahead of the CG by ``cg_to_front_axle``
    (behind by ``cg_to_rear_axle``), ``±track/2`` to the side, ``wheel_radius − cg_height``
    above it (the ground is ``cg_height`` below the CG)."""
    g = traj.vehicle.geometry
    z = g.wheel_radius - g.cg_height
    a, b, t = g.cg_to_front_axle, -g.cg_to_rear_axle, g.track / 2
    return np.array([(a, t, z), (a, -t, z), (b, t, z), (b, -t, z)])


def wheel_angles(traj: Trajectory) -> np.ndarray:
    """(N, 2) rim angle of the left and right wheels (rad, positive rolling forward): the
    integral of the rim speed over the wheel radius (trapezoidal rule); zero where the model
    reports no rim speed."""
    r = traj.vehicle.geometry.wheel_radius
    out = np.zeros((len(traj.t), 2))
    for k, side in enumerate(("rim_left", "rim_right")):
        u = np.nan_to_num(np.asarray(traj.outputs.get(side, np.zeros_like(traj.t)), float))
        out[1:, k] = np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(traj.t)) / r
    return out


def _footprint(traj: Trajectory, frame: str = "base_link", colour: dict | None = None) -> dict:
    """The body box and the four wheels as one entity locked to ``frame``."""
    g = traj.vehicle.geometry
    body_z = g.wheel_radius - g.cg_height + g.body_height / 2
    grey = colour or {"r": 0.55, "g": 0.57, "b": 0.6, "a": 0.8}
    black = {"r": 0.1, "g": 0.1, "b": 0.1, "a": 1.0}
    # a cylinder's axis is its z: turn it onto the axle (body y) by -90° about x
    axle = quaternion(-math.pi / 2, 0.0, 0.0)
    wheels = [{"pose": {"position": dict(zip("xyz", map(float, c))), "orientation": axle},
               "size": {"x": 2 * g.wheel_radius, "y": 2 * g.wheel_radius, "z": g.wheel_width},
               "bottom_scale": 1.0, "top_scale": 1.0, "color": black}
              for c in wheel_centres(traj)]
    body = {"pose": {"position": {"x": 0.0, "y": 0.0, "z": body_z},
                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            "size": {"x": g.body_length, "y": g.body_width, "z": g.body_height}, "color": grey}
    return {"deletions": [], "entities": [{
        "timestamp": _stamp(float(traj.t[0])), "frame_id": frame, "id": f"footprint {frame}",
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": True,
        "metadata": [{"key": "vehicle", "value": traj.vehicle.name}],
        "arrows": [], "spheres": [], "lines": [], "texts": [], "models": [], "triangles": [],
        "cubes": [body], "cylinders": wheels}]}


def terrain_mesh(traj: Trajectory, margin: float = 1.0,
                 nodes: int = 41) -> tuple[np.ndarray, list[int]]:
    """The ground under the run as a triangle mesh: vertices (n, 3) in ``world`` (m) on the
    terrain's surface (:meth:`skidsteer.physics.terrain.Terrain.height`) over the square that holds
    the CG's world path with ``margin`` (m) around it, and the triangles' vertex indices. A
    plane is two triangles (exact); any other ground a ``nodes`` × ``nodes`` grid."""
    xy = np.asarray(traj.pose, float)[:, :2]
    lo, hi = xy.min(axis=0) - margin, xy.max(axis=0) + margin
    n = 2 if traj.terrain.is_plane else nodes
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
    z = np.asarray(traj.terrain.height(gx, gy), float)
    vertices = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()])
    indices = []
    for r in range(n - 1):
        for c in range(n - 1):
            k = r * n + c
            indices += [k, k + 1, k + n + 1, k, k + n + 1, k + n]
    return vertices, indices


def _terrain(traj: Trajectory) -> dict:
    corners, indices = terrain_mesh(traj)
    return {"deletions": [], "entities": [{
        "timestamp": _stamp(float(traj.t[0])), "frame_id": "world", "id": "terrain",
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
        "metadata": [{"key": "terrain", "value": traj.terrain.describe()}],
        "arrows": [], "spheres": [], "lines": [], "texts": [], "models": [], "cubes": [],
        "cylinders": [], "triangles": [{
            "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            "points": [dict(zip("xyz", map(float, c))) for c in corners],
            "color": {"r": 0.45, "g": 0.6, "b": 0.4, "a": 0.6}, "colors": [],
            "indices": indices}]}]}


def _number(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _messages(traj: Trajectory):
    """``(topic, time s, message dict)`` of every message, in time order."""
    t0 = float(traj.t[0])
    yield "/footprint", t0, _footprint(traj)
    yield "/terrain", t0, _terrain(traj)
    centres = wheel_centres(traj)
    angles = wheel_angles(traj)
    out = traj.outputs
    nan = np.full(len(traj.t), np.nan)
    for j, t in enumerate(map(float, traj.t)):
        stamp = _stamp(t)
        x, y, z, roll, pitch, yaw = map(float, traj.pose[j])
        q = quaternion(roll, pitch, yaw)
        tfs = [{"timestamp": stamp, "parent_frame_id": "world", "child_frame_id": "base_link",
                "translation": {"x": x, "y": y, "z": z}, "rotation": q}]
        for i, name in enumerate(WHEELS):
            tfs.append({"timestamp": stamp, "parent_frame_id": "base_link",
                        "child_frame_id": name,
                        "translation": dict(zip("xyz", map(float, centres[i]))),
                        "rotation": quaternion(0.0, float(angles[j, i % 2]), 0.0)})
        yield "/tf", t, {"transforms": tfs}
        yield "/pose", t, {"timestamp": stamp, "frame_id": "world", "pose": {
            "position": {"x": x, "y": y, "z": z}, "orientation": q}}
        wheels = {"timestamp": stamp}
        for q_ in ("N", "Fx", "Fy"):
            for i in range(1, 5):
                wheels[f"{q_}{i}"] = _number(out.get(f"{q_}{i}", nan)[j])
        for q_ in ("tau", "rim", "current"):
            for s in ("left", "right"):
                wheels[f"{q_}_{s}"] = _number(out.get(f"{q_}_{s}", nan)[j])
        yield "/wheels", t, wheels


def from_tracking(res) -> SimpleNamespace:
    """A closed-loop run (:class:`skidsteer.control.loop.TrackingResult`) as the fields
    :func:`write_mcap` reads: the world pose of its plane path (:func:`plane_pose`, the CG at
    ``cg_height`` above the plane), its rim speeds and delivered torques as outputs (no
    wheel loads: the closed loop does not keep them)."""
    v = res.vehicle
    ws, tq = np.asarray(res.wheel_speeds, float), np.asarray(res.torques, float)
    outputs = {"rim_left": ws[:, 0], "rim_right": ws[:, 1]}
    if tq.shape == ws.shape:
        outputs.update(tau_left=tq[:, 0], tau_right=tq[:, 1])
    return SimpleNamespace(
        t=np.asarray(res.t, float), plane_xy=np.asarray(res.xy, float), outputs=outputs,
        pose=plane_pose(res.terrain, np.asarray(res.xy, float), np.asarray(res.heading, float),
                        v.geometry.cg_height), vehicle=v, terrain=res.terrain)


def write_mcap(traj: Trajectory, path: str | os.PathLike) -> dict[str, int]:
    """Write ``traj`` to ``path`` as MCAP (module docstring: channels, schemas, frames),
    atomically; returns the number of messages per topic."""
    return write_messages(path, TOPICS, _messages(traj))


def write_messages(path: str | os.PathLike, topics: dict[str, str], messages) -> dict[str, int]:
    """Write ``messages`` (``(topic, time s, message dict)``, in time order) to ``path`` as
    MCAP, atomically: each topic a JSON channel of its schema in :data:`SCHEMAS`
    (``topics``: topic → schema name). Returns the number of messages per topic."""
    try:
        from mcap.writer import Writer
    except ImportError as e:
        raise ImportError("--mcap needs the mcap package: pip install 'skidsteer[watch]'") from e
    if not str(path).endswith(".mcap"):
        raise ParameterError(f"--mcap = {str(path)!r}: the file name must end in .mcap")
    counts = dict.fromkeys(topics, 0)
    with atomic_output(path) as tmp, open(tmp, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="skidsteer")
        schema_ids = {name: w.register_schema(name=name, encoding="jsonschema",
                                              data=json.dumps(SCHEMAS[name]).encode())
                      for name in sorted(set(topics.values()))}
        channels = {topic: w.register_channel(topic=topic, message_encoding="json",
                                              schema_id=schema_ids[name])
                    for topic, name in topics.items()}
        for topic, t, msg in messages:
            ns = round(t * 1e9)
            w.add_message(channels[topic], log_time=ns, publish_time=ns,
                          data=json.dumps(msg, allow_nan=False).encode(),
                          sequence=counts[topic])
            counts[topic] += 1
        w.finish()
    return counts


ROBOT_COLOURS = ({"r": 0.1, "g": 0.1, "b": 0.1, "a": 0.5},  # the log: dark
                 {"r": 0.84, "g": 0.15, "b": 0.16, "a": 0.8},  # the model: red
                 {"r": 0.12, "g": 0.47, "b": 0.71, "a": 0.6},  # kinematic baselines: blue
                 {"r": 0.17, "g": 0.63, "b": 0.17, "a": 0.6},
                 {"r": 1.0, "g": 0.5, "b": 0.05, "a": 0.6},
                 {"r": 0.58, "g": 0.4, "b": 0.74, "a": 0.6},
                 {"r": 0.55, "g": 0.34, "b": 0.29, "a": 0.6})
"""Footprint colours of a drive-log MCAP's robots, in the order of their frames."""


def log_topics(run: str) -> dict[str, str]:
    """The channels of one run of :func:`prediction_messages` (topic → schema name)."""
    return {f"/{run}/tf": "foxglove.FrameTransforms",
            f"/{run}/footprint": "foxglove.SceneUpdate",
            f"/{run}/yaw_rate": "skidsteer.YawRates",
            f"/{run}/heading": "skidsteer.YawRates",
            f"/{run}/wheels": "skidsteer.LoggedWheels"}


def prediction_messages(pred, names, vehicle, t_offset: float = 0.0):
    """``(topic, time s, message)`` of one replayed drive log (:class:`skidsteer.logs.fit.
    Prediction`) for Foxglove: one robot per heading, ``<run>/gyro`` (the logged gyro's) and
    ``<run>/<name>`` for each predictor in ``names``, each driven at the logged mean wheel
    speed ``(v_L + v_R)/2`` (m/s) along its own heading ``ψ_k = Σ ψ̇_j Δt_j`` (rad, integrated
    from the run's first scored tick, as the heading drift is scored;
    :mod:`skidsteer.logs.score`): the robots start together and part as their headings
    drift, the picture of the 5 s heading drift. The positions share the wheel odometry's
    speed, slip included, so only their headings are predictions. Also: the yaw rates and
    headings (rad/s, rad) as plots, and the logged wheel speeds (m/s) and motor currents (A)
    beside the model's currents."""
    t = np.asarray(pred.t, float)
    series = pred.series()
    dts = series.intervals()
    rates = {"gyro": np.asarray(pred.wz, float), **{k: pred.predictions[k] for k in names}}
    heads = {k: v for k, v in series.headings().items() if k in rates}
    speed = 0.5 * (np.asarray(pred.wheel_left, float) + np.asarray(pred.wheel_right, float))
    xy = {k: np.column_stack([np.cumsum(speed * np.cos(h) * dts),
                              np.cumsum(speed * np.sin(h) * dts)]) for k, h in heads.items()}
    run = pred.name
    shape = SimpleNamespace(vehicle=vehicle, t=t)
    for i, k in enumerate(heads):
        yield (f"/{run}/footprint", t_offset + t[0],
               _footprint(shape, f"{run}/{k}", ROBOT_COLOURS[i % len(ROBOT_COLOURS)]))
    z = vehicle.geometry.cg_height
    nan = np.full((len(t), 2), np.nan)
    cur = pred.current if pred.current is not None else nan
    mcur = pred.model_current if pred.model_current is not None else nan
    for j in range(len(t)):
        tj = t_offset + float(t[j])
        stamp = _stamp(tj)
        yield f"/{run}/tf", tj, {"transforms": [
            {"timestamp": stamp, "parent_frame_id": "world", "child_frame_id": f"{run}/{k}",
             "translation": {"x": float(xy[k][j, 0]), "y": float(xy[k][j, 1]), "z": z},
             "rotation": quaternion(0.0, 0.0, float(heads[k][j]))} for k in heads]}
        yield f"/{run}/yaw_rate", tj, {"timestamp": stamp,
                                       **{k: _number(v[j]) for k, v in rates.items()}}
        yield f"/{run}/heading", tj, {"timestamp": stamp,
                                      **{k: _number(v[j]) for k, v in heads.items()}}
        yield f"/{run}/wheels", tj, {
            "timestamp": stamp, "wheel_left": _number(pred.wheel_left[j]),
            "wheel_right": _number(pred.wheel_right[j]),
            "current_left": _number(cur[j, 0]), "current_right": _number(cur[j, 1]),
            "model_current_left": _number(mcur[j, 0]),
            "model_current_right": _number(mcur[j, 1])}


def write_log_mcap(preds, names, vehicle, path: str | os.PathLike) -> dict[str, int]:
    """Replayed drive logs (:func:`prediction_messages`, one run after another on the clock:
    each starts where the last ended) to ``path`` as MCAP, atomically."""
    topics, parts, offset = {}, [], 0.0
    for p in preds:
        topics.update(log_topics(p.name))
        parts.append(list(prediction_messages(p, names, vehicle, offset - float(p.t[0]))))
        offset += float(p.t[-1] - p.t[0]) + 1.0  # 1 s apart
    return write_messages(path, topics, (m for part in parts for m in part))


def log_rerun(traj: Trajectory, path: str | os.PathLike) -> None:
    """Log ``traj`` to a rerun recording ``path`` (``.rrd``): the transform tree
    (``world/base_link`` and its wheels), the footprint boxes and wheel cylinders, the ground
    plane as a mesh, and the wheel loads and forces as scalars (``wheels/N1`` ...)."""
    try:
        import rerun as rr
    except ImportError as e:
        raise ImportError("--rerun needs rerun-sdk: pip install 'skidsteer[watch]'") from e
    if not str(path).endswith(".rrd"):
        raise ParameterError(f"--rerun = {str(path)!r}: the file name must end in .rrd")
    with atomic_output(path) as tmp:
        rec = rr.RecordingStream("skidsteer")
        rec.save(tmp)
        _log_rerun(rr, rec, traj)
        rec.flush()
        rec.disconnect()


def _log_rerun(rr, rec, traj: Trajectory) -> None:
    g = traj.vehicle.geometry
    corners, indices = terrain_mesh(traj)
    rec.log("world/terrain", rr.Mesh3D(vertex_positions=corners,
                                       triangle_indices=np.reshape(indices, (-1, 3))),
            static=True)
    body_z = g.wheel_radius - g.cg_height + g.body_height / 2
    rec.log("world/base_link/body", rr.Boxes3D(centers=[(0, 0, body_z)], sizes=[
        (g.body_length, g.body_width, g.body_height)]), static=True)
    centres = wheel_centres(traj)
    angles = wheel_angles(traj)
    for name in WHEELS:
        rec.log(f"world/base_link/{name}/tyre", rr.Cylinders3D(
            lengths=[g.wheel_width], radii=[g.wheel_radius],
            rotation_axis_angles=[rr.RotationAxisAngle(axis=(1, 0, 0), degrees=90)]),
            static=True)
    for j, t in enumerate(map(float, traj.t)):
        rec.set_time("t", duration=t)
        x, y, z, roll, pitch, yaw = map(float, traj.pose[j])
        q = quaternion(roll, pitch, yaw)
        rec.log("world/base_link", rr.Transform3D(
            translation=(x, y, z), quaternion=rr.Quaternion(xyzw=[q[k] for k in "xyzw"])))
        for i, name in enumerate(WHEELS):
            qi = quaternion(0.0, float(angles[j, i % 2]), 0.0)
            rec.log(f"world/base_link/{name}", rr.Transform3D(
                translation=tuple(map(float, centres[i])),
                quaternion=rr.Quaternion(xyzw=[qi[k] for k in "xyzw"])))
        for q_ in ("N", "Fx", "Fy"):
            for i in range(1, 5):
                v = _number(traj.outputs.get(f"{q_}{i}", [math.nan] * len(traj.t))[j])
                if v is not None:
                    rec.log(f"wheels/{q_}{i}", rr.Scalars(v))


__all__ = ["SCHEMAS", "TOPICS", "WHEELS", "from_tracking", "log_rerun", "quaternion", "terrain_mesh",
           "wheel_angles", "wheel_centres", "write_mcap"]
