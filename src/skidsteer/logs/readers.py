"""Readers: BorealTC runs, generic CSV with a TOML column map, ROS 1/ROS 2/MCAP bags.

Each returns a :class:`~skidsteer.logs.drivelog.DriveLog` in SI on one clock (the resampling
rule is in :mod:`skidsteer.logs.drivelog`). Every malformed input is a
:class:`~skidsteer.logs.drivelog.LogError` naming the file, the column and the row (rows
counted as in the file: the header is row 1, the first data row 2).

The map file (TOML) of :func:`read_csv` and :func:`read_bag`::

    wheel_radius = 0.1651     # m: needed only for wheel speeds in rad/s or rpm
    dt = 0.1                  # s: the log clock (default: median wheel-speed interval)
    max_gap = 1.0             # s: longest allowed interval between samples of one signal
    terrain = "asphalt"       # optional label

    [columns]                 # CSV: channel = { column, unit, sign }
    time = { column = "stamp", unit = "ms" }
    wheel_left = { column = "vl", unit = "m/s" }
    wheel_right = { column = "vr", unit = "rad/s", sign = 1 }
    wz = { column = "gyro_z", unit = "deg/s", sign = -1 }   # sign -1: flips a left-handed axis

    [topics]                  # bags: which topic carries what
    joint_states = "/joint_states"      # sensor_msgs/JointState, velocity in rad/s
    imu = "/imu/data"                   # sensor_msgs/Imu
    odometry = "/odom"                  # nav_msgs/Odometry
    cmd_vel = "/cmd_vel"                # geometry_msgs/Twist (or TwistStamped)

    [joints]                  # bags: JointState names of each side (speeds averaged)
    left = ["front_left_wheel", "rear_left_wheel"]
    right = ["front_right_wheel", "rear_right_wheel"]
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
import struct
from pathlib import Path

import numpy as np

from ..vehicle import check_keys, read_text, read_toml
from . import FORMATS
from .drivelog import (
    CHANNELS,
    DEFAULT_MAX_GAP,
    DriveLog,
    LogError,
    assemble,
    check_gaps,
    check_series,
    uniform_clock,
)
from .mcap import mcap_files
from .mcap import messages as mcap_messages

# unit -> (kind, factor to SI); "wheel" kinds need the wheel radius (factor in rad/s)
UNITS: dict[str, tuple[str, float]] = {
    "s": ("time", 1.0), "ms": ("time", 1e-3), "us": ("time", 1e-6), "ns": ("time", 1e-9),
    "m/s": ("speed", 1.0), "km/h": ("speed", 1 / 3.6), "mm/s": ("speed", 1e-3),
    "rad/s": ("rate", 1.0), "deg/s": ("rate", math.pi / 180), "rpm": ("rate", 2 * math.pi / 60),
    "A": ("current", 1.0), "mA": ("current", 1e-3),
    "m/s^2": ("accel", 1.0), "g": ("accel", 9.80665),
    "m": ("length", 1.0), "cm": ("length", 1e-2), "mm": ("length", 1e-3),
    "rad": ("angle", 1.0), "deg": ("angle", math.pi / 180),
}

_KIND = {"time": ("time",), "wheel_left": ("speed", "rate"), "wheel_right": ("speed", "rate"),
         "current_left": ("current",), "current_right": ("current",), "cmd_vx": ("speed",),
         "cmd_wz": ("rate",), "wz": ("rate",), "ax": ("accel",), "ay": ("accel",),
         "x": ("length",), "y": ("length",), "yaw": ("angle",), "vx": ("speed",)}


def _where(path) -> str:
    return str(path)


# --------------------------------------------------------------------------------------------
# CSV tables


def read_table(path: str | os.PathLike) -> tuple[list[str], np.ndarray]:
    """A CSV file as its header and an (N, C) array: floats for a clean numeric table, else
    strings (:func:`column` converts and names the offending row); ragged rows are errors."""
    p = Path(path)
    if not p.exists():
        raise LogError(f"{_where(p)}: file not found")
    text = read_text(p, "log file")
    first = text.split("\n", 1)[0]
    header = [h.strip() for h in next(csv.reader([first]))] if first else []
    try:  # fast path: a clean numeric table (numpy's C parser)
        table = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, dtype=float, ndmin=2)
        if table.shape[0] and table.shape[1] == len(header):
            return header, table
    except ValueError:
        pass  # empty cells, text or ragged rows: the checking path below names the row
    rows = list(csv.reader(io.StringIO(text, newline="")))
    if not rows:
        raise LogError(f"{_where(p)}: empty file (no header row)")
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    for i, r in enumerate(body):
        if len(r) != len(header):
            raise LogError(f"{_where(p)}: row {i + 2} has {len(r)} fields, the header "
                           f"{len(header)}")
    if not body:
        raise LogError(f"{_where(p)}: no data rows")
    return header, np.array(body, dtype=str).reshape(len(body), len(header))


def column(path, header: list[str], table: np.ndarray, name: str,
           allow_empty: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Column ``name`` as floats and the mask of its non-empty cells; text that is not a
    number (``nan`` included) is an error naming the file, the column and the row."""
    if name not in header:
        raise LogError(f"{_where(path)}: column {name!r} is missing; the file has {header}")
    if table.dtype.kind == "f":
        out = table[:, header.index(name)].copy()
        check_series(_where(path), name, out, None, row_offset=2)
        return out, np.ones(len(out), dtype=bool)
    raw = np.char.strip(table[:, header.index(name)])
    present = raw != ""
    if not allow_empty and not present.all():
        i = int(np.flatnonzero(~present)[0])
        raise LogError(f"{_where(path)}: column {name!r} row {i + 2}: empty cell")
    out = np.full(len(raw), np.nan)
    try:
        out[present] = raw[present].astype(float)
    except ValueError:
        for i in np.flatnonzero(present):
            try:
                float(raw[i])
            except ValueError:
                raise LogError(f"{_where(path)}: column {name!r} row {i + 2}: {str(raw[i])!r} is "
                               "not a number") from None
    check_series(_where(path), name, out[present], None, row_offset=2)
    return out, present


def _series(path, header, table, col: str, scale: float, max_gap: float, clock,
            allow_empty: bool = True):
    """(t, y) of one column on the file's ``clock``: empty cells skipped (or, with
    ``allow_empty`` False, an error naming the row), gaps checked, non-finite values
    rejected."""
    y, present = column(path, header, table, col, allow_empty=allow_empty)
    rows = np.flatnonzero(present)
    if rows.size < 2:
        raise LogError(f"{_where(path)}: column {col!r} has fewer than two values")
    t = clock[rows]
    check_gaps(_where(path), col, t, max_gap, row_offset=2)
    return t, y[rows] * scale


# --------------------------------------------------------------------------------------------
# BorealTC


def borealtc_pair(pro: str | os.PathLike) -> tuple[Path, Path]:
    """The ``pro_NN.csv`` path and its ``imu_NN.csv`` beside it."""
    p = Path(pro)
    if not p.name.startswith("pro_"):
        raise LogError(f"{_where(p)}: a BorealTC run is named by its pro_NN.csv file")
    if not p.is_file():
        raise LogError(f"{_where(p)}: file not found")
    imu = p.with_name("imu_" + p.name[len("pro_"):])
    if not imu.is_file():
        raise LogError(f"{_where(p)}: its IMU file {imu.name!r} is not beside it")
    return p, imu


def read_borealtc(pro: str | os.PathLike, max_gap: float = DEFAULT_MAX_GAP) -> DriveLog:
    """A BorealTC run (``pro_NN.csv`` + ``imu_NN.csv``, layout in the dataset's README).

    The log clock is the ``pro`` file's (about 6.5 Hz, uniform): wheel speeds and currents as
    logged, the 100 Hz gyro and accelerometer as their mean over each preceding interval
    (:func:`~skidsteer.logs.drivelog.resample`), cropped to the span both files cover.
    The terrain label is the folder's name. Each file logs every column in every row at one
    rate, so an empty cell is a value missing, not a sample of another rate: an error naming
    the file, the column and the row (a generic CSV, :func:`read_csv`, skips them).
    """
    p, imu = borealtc_pair(pro)
    hp, tp = read_table(p)
    hi, ti = read_table(imu)
    t_pro = column(p, hp, tp, "time")[0]
    t_imu = column(imu, hi, ti, "time")[0]
    check_series(_where(p), "time", t_pro, None, clock=True, row_offset=2)
    check_series(_where(imu), "time", t_imu, None, clock=True, row_offset=2)
    series = {}
    for ch, col in (("wheel_left", "velL"), ("wheel_right", "velR"),
                    ("current_left", "curL"), ("current_right", "curR")):
        series[ch] = _series(p, hp, tp, col, 1.0, max_gap, clock=t_pro, allow_empty=False)
    for ch in ("wz", "ax", "ay"):
        series[ch] = _series(imu, hi, ti, ch, 1.0, max_gap, clock=t_imu, allow_empty=False)
    return assemble(series, t_pro, name=f"{p.parent.name}/{p.stem}",
                    source=f"{p} + {imu.name}", terrain=p.parent.name,
                    meta={"format": "borealtc"})


# --------------------------------------------------------------------------------------------
# map files


def read_map(path: str | os.PathLike) -> dict:
    """Parse and check a map TOML (module docstring); errors name the file and key."""
    data = read_toml(path, "log map")
    where = f"log map {str(path)!r}"
    check_keys(data, where, {"wheel_radius", "dt", "max_gap", "terrain", "columns", "topics",
                             "joints"})
    for k in ("wheel_radius", "dt", "max_gap"):
        v = data.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))
                              or not v > 0 or not math.isfinite(v)):
            raise LogError(f"{where}: {k} = {v!r}: must be a positive number")
    cols = data.get("columns", {})
    for ch, spec in cols.items():
        if ch not in _KIND:
            raise LogError(f"{where}: [columns] {ch!r} is not a channel; allowed: "
                           f"{sorted(_KIND)}")
        if not isinstance(spec, dict):
            raise LogError(f"{where}: columns.{ch} must be a table {{column, unit, sign}}")
        check_keys(spec, f"{where} columns.{ch}", {"column", "unit", "sign"}, {"column", "unit"})
        unit_factor(spec["unit"], ch, where, data.get("wheel_radius"))
        if spec.get("sign", 1) not in (1, -1):
            raise LogError(f"{where}: columns.{ch}.sign = {spec['sign']!r}: must be 1 or -1")
    if "topics" in data:
        check_keys(data["topics"], f"{where} [topics]",
                   {"joint_states", "imu", "odometry", "cmd_vel"})
    if "joints" in data:
        check_keys(data["joints"], f"{where} [joints]", {"left", "right"}, {"left", "right"})
    return data


def unit_factor(unit, channel: str, where: str, wheel_radius=None) -> float:
    """Factor from ``unit`` to the SI unit of ``channel``; a unit that does not parse, or of
    the wrong kind, is an error naming the channel and the allowed units."""
    kinds = _KIND[channel]
    entry = UNITS.get(unit) if isinstance(unit, str) else None
    allowed = sorted(u for u, (k, _) in UNITS.items() if k in kinds)
    if entry is None or entry[0] not in kinds:
        raise LogError(f"{where}: {channel} unit {unit!r} does not parse as a "
                       f"{'/'.join(kinds)} unit; allowed: {allowed}")
    kind, factor = entry
    if channel.startswith("wheel_") and kind == "rate":
        if wheel_radius is None:
            raise LogError(f"{where}: {channel} in {unit!r} needs wheel_radius (m) in the map "
                           "to become a rim speed")
        factor *= float(wheel_radius)
    return factor


def read_csv(path: str | os.PathLike, mapping: dict | str | os.PathLike) -> DriveLog:
    """A generic CSV log: one table, channels named by the map's ``[columns]``.

    Empty cells mean "not sampled in this row" (logs merged from several rates); anything
    else that is not a number is an error. Each channel is resampled onto a uniform clock
    of step ``dt`` (default: the wheel-speed channel's median interval).
    """
    m = read_map(mapping) if not isinstance(mapping, dict) else mapping
    p = Path(path)
    cols = m.get("columns", {})
    where = str(p)
    for need in ("time", "wheel_left", "wheel_right"):
        if need not in cols:
            raise LogError(f"{where}: the map's [columns] has no {need!r} entry")
    header, table = read_table(p)
    tspec = cols["time"]
    tscale = unit_factor(tspec["unit"], "time", where)
    t_all = column(p, header, table, tspec["column"])[0] * tscale
    check_series(where, tspec["column"], t_all, None, clock=True, row_offset=2)
    max_gap = float(m.get("max_gap", DEFAULT_MAX_GAP))
    series = {}
    for ch, spec in cols.items():
        if ch == "time":
            continue
        f = unit_factor(spec["unit"], ch, where, m.get("wheel_radius")) * spec.get("sign", 1)
        series[ch] = _series(p, header, table, spec["column"], f, max_gap, clock=t_all)
    clock = uniform_clock(series["wheel_left"][0], m.get("dt"))
    return assemble(series, clock, name=p.stem, source=where, terrain=m.get("terrain", ""),
                    meta={"format": "csv"})


# --------------------------------------------------------------------------------------------
# bags (rosbags, optional extra skidsteer[logs])


def _yaw(q) -> float:
    """Yaw (rad) of a quaternion (x, y, z, w): rotation about z, ZYX convention."""
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


CDR_BATCH = 4096
"""Messages of one topic decoded together by the fast path (a bounded buffer: at most this
many raw messages, or :data:`CDR_BATCH_BYTES`, are held at once)."""
CDR_BATCH_BYTES = 1 << 20
"""Raw bytes of one topic held before its batch is decoded."""
_IMU_DOUBLES = 37
"""sensor_msgs/Imu after its header: orientation (4), its covariance (9), angular velocity
(3), covariance (9), linear acceleration (3), covariance (9), all float64."""


def _align(pos: int, n: int) -> int:
    return pos + (-pos) % n


def _plain_cdr(a: np.ndarray) -> np.ndarray:
    """Rows of stacked messages ``a`` that are plain CDR, the ROS 2 rmw serialisation: a
    4-byte encapsulation header 0x0000 (big-endian) or 0x0001 (little-endian) (OMG
    DDS-XTypes 1.3, 7.6.3.1.2), followed by the body, aligned from its own start."""
    return (a[:, 0] == 0) & (a[:, 1] <= 1)


def _order(raw) -> str:
    return "<" if raw[1] == 1 else ">"


def _u4(raw, order: str, pos: int) -> int:
    """The uint32 at body offset ``pos`` (the body starts after the 4-byte header)."""
    return int(np.frombuffer(raw, dtype=order + "u4", count=1, offset=4 + pos)[0])


def _after_header(raw, order: str) -> int:
    """Body offset just past a std_msgs/Header: ``int32 sec, uint32 nanosec, string
    frame_id`` (a uint32 length, the NUL counted, then the bytes)."""
    return 12 + _u4(raw, order, 8)


def _cdr_joint_layout(raw):
    """``(names, velocity offset, velocity count offset, position offset)`` of one plain-CDR
    sensor_msgs/JointState (offsets into the raw message): header, ``string[] name``,
    ``float64[] position``, ``float64[] velocity``; each sequence a uint32 count at 4-byte
    alignment, its doubles at 8-byte alignment (an empty sequence has no padding after its
    count), strings as in :func:`_after_header`. Everything before the position values but
    the stamp fixes the layout of a message of the same length."""
    order = _order(raw)
    pos = _align(_after_header(raw, order), 4)
    count = _u4(raw, order, pos)
    pos += 4
    names = []
    for _ in range(count):
        pos = _align(pos, 4)
        n = _u4(raw, order, pos)
        names.append(bytes(raw[4 + pos + 4:4 + pos + 3 + n]).decode())
        pos += 4 + n
    pos = _align(pos, 4)
    n_pos = _u4(raw, order, pos)
    pos = _align(pos + 4, 8) if n_pos else pos + 4
    p_off = pos
    pos = _align(pos + 8 * n_pos, 4)
    c_off = pos
    n_vel = _u4(raw, order, pos)
    pos = _align(pos + 4, 8) if n_vel else pos + 4
    return tuple(names), n_vel, 4 + pos, 4 + c_off, 4 + p_off


def _stack(raws: list, idx: np.ndarray, length: int) -> np.ndarray:
    return np.frombuffer(b"".join([raws[i] for i in idx]), dtype=np.uint8).reshape(-1, length)


def _by_length(raws: list):
    """``(length, indices)`` of ``raws`` grouped by message length: one layout candidate."""
    lengths = np.fromiter(map(len, raws), dtype=np.int64, count=len(raws))
    for length in np.unique(lengths):
        yield int(length), np.flatnonzero(lengths == length)


def _cdr_imu(raws: list, deserialize) -> np.ndarray:
    """``(N, 3)``: angular_velocity.z, linear_acceleration.x and .y (SI) of
    sensor_msgs/Imu messages. Messages of one length share one layout (the header's
    frame_id length sets the doubles' offset; after it 37 float64: orientation and its
    covariance, angular velocity and its covariance, linear acceleration and its
    covariance), so each field is a strided view of the stacked bytes. A message that is
    not plain CDR with the group's header layout goes through ``deserialize`` (rosbags)."""
    out = np.empty((len(raws), 3))
    for length, idx in _by_length(raws):
        a = _stack(raws, idx, length)
        ok = _plain_cdr(a)
        slow = idx[~ok]
        if ok.any():
            j = int(np.flatnonzero(ok)[0])
            order = _order(a[j])
            off = 4 + _align(_after_header(a[j], order), 8)
            ok &= (a[:, 1] == a[j, 1]) & np.all(a[:, 12:16] == a[j, 12:16], axis=1)
            if length >= off + 8 * _IMU_DOUBLES:
                d = np.ascontiguousarray(a[ok, off:off + 8 * _IMU_DOUBLES]).view(order + "f8")
                out[idx[ok]] = d[:, [15, 25, 26]]  # angular_velocity.z, linear_acceleration.x, .y
                slow = idx[~ok]
            else:
                slow = idx
        for i in slow:
            msg = deserialize(raws[i])
            out[i] = (msg.angular_velocity.z, msg.linear_acceleration.x,
                      msg.linear_acceleration.y)
    return out


def _cdr_wheels(raws: list, ks: list, left: list, right: list, deserialize, where: str,
                topic: str) -> np.ndarray:
    """``(N, 2)``: the mean ``velocity`` (rad/s) of the left and of the right joints of
    sensor_msgs/JointState messages. Messages of one length whose bytes before the position
    values (the stamp aside: frame_id, joint names, counts) and whose velocity count equal
    the group's first share its layout (:func:`_cdr_joint_layout`), so the velocities are one
    strided view; any other message is laid out on its own, and one that is not plain CDR
    goes through ``deserialize``. ``ks``: each message's index in the bag, for errors."""
    out = np.empty((len(raws), 2))
    sides: dict = {}

    def check(names, n_vel, k):
        if names not in sides:
            missing = [j for j in left + right if j not in names]
            if missing:
                raise LogError(f"{where}: topic {topic!r} message {k}: joint "
                               f"{missing[0]!r} not in its names {list(names)}")
            sides[names] = ([names.index(j) for j in left], [names.index(j) for j in right])
        if n_vel != len(names):
            raise LogError(f"{where}: topic {topic!r} message {k}: velocity has {n_vel} "
                           f"values for {len(names)} joints")
        return sides[names]

    for length, idx in _by_length(raws):
        a = _stack(raws, idx, length)
        plain = _plain_cdr(a)
        done = np.zeros(len(idx), dtype=bool)
        if plain.any():
            j = int(np.flatnonzero(plain)[0])
            names, n_vel, v_off, c_off, p_off = _cdr_joint_layout(a[j])
            il, ir = check(names, n_vel, ks[idx[j]])
            same = (plain & (a[:, 1] == a[j, 1])
                    & np.all(a[:, 12:p_off] == a[j, 12:p_off], axis=1)
                    & np.all(a[:, c_off:c_off + 4] == a[j, c_off:c_off + 4], axis=1))
            vel = np.ascontiguousarray(a[same, v_off:v_off + 8 * n_vel]).view(
                _order(a[j]) + "f8")
            out[idx[same], 0] = vel[:, il].mean(axis=1)
            out[idx[same], 1] = vel[:, ir].mean(axis=1)
            done = same
        for jj in np.flatnonzero(~done):
            i = idx[jj]
            if plain[jj]:
                names, n_vel, v_off, _, _ = _cdr_joint_layout(a[jj])
                il, ir = check(names, n_vel, ks[i])
                vel = np.frombuffer(raws[i], _order(a[jj]) + "f8", n_vel, v_off)
            else:
                msg = deserialize(raws[i])
                names = tuple(msg.name)
                il, ir = check(names, len(msg.velocity), ks[i])
                vel = np.asarray(msg.velocity, dtype=float)
            out[i] = vel[il].mean(), vel[ir].mean()
    return out


def read_bag(path: str | os.PathLike, mapping: dict | str | os.PathLike) -> DriveLog:
    """A ROS 1 bag, ROS 2 bag (sqlite3 or MCAP storage) or MCAP file through ``rosbags``.

    Messages are streamed (``AnyReader.messages``), so a 1 GB bag is never held in memory:
    only the few numbers kept per message are, and at most a batch of
    :data:`CDR_BATCH` raw messages (:data:`CDR_BATCH_BYTES`) per topic. Times are the bag's
    receive stamps (ns), the one clock every topic shares. Wheel speeds: the mean JointState
    ``velocity`` (rad/s) of each side's joints times ``wheel_radius``.

    Speed: ROS 2 (CDR) JointState and Imu messages are not deserialised one by one; a batch
    of raw messages is stacked and only the fields used are decoded, as strided float64 views
    (:func:`_cdr_wheels`, :func:`_cdr_imu`). Everything else (ROS 1 bags, odometry,
    commands) goes through rosbags' deserialiser. The messages of MCAP storage are read by
    :mod:`skidsteer.logs.mcap` (rosbags still opens the bag and lists its connections).
    """
    try:
        from rosbags.highlevel import AnyReader, AnyReaderError
    except ImportError:
        raise ImportError("reading ROS bags needs the optional extra: pip install "
                          "'skidsteer[logs]' (rosbags)") from None
    m = read_map(mapping) if not isinstance(mapping, dict) else mapping
    p = Path(path)
    where = str(p)
    topics = m.get("topics", {})
    if "joint_states" not in topics:
        raise LogError(f"{where}: the map's [topics] has no 'joint_states' (wheel speeds)")
    if "joints" not in m or "wheel_radius" not in m:
        raise LogError(f"{where}: the map needs [joints] left/right names and wheel_radius")
    if not p.exists():
        raise LogError(f"{where}: file not found")
    r = float(m["wheel_radius"])
    left, right = list(m["joints"]["left"]), list(m["joints"]["right"])
    if not left or not right:
        raise LogError(f"{where}: the map's [joints] left = {left!r}, right = {right!r}: each "
                       "side needs at least one JointState name")
    cols: dict[str, tuple[list, list, list, list]] = {}
    index_of: dict[tuple, tuple[list[int], list[int]]] = {}

    def put(ch, t, v):
        """One message's value (the deserialised path)."""
        cols.setdefault(ch, ([], [], [], []))
        cols[ch][0].append(t)
        cols[ch][1].append(v)

    def put_batch(ch, t, v):
        """A decoded batch's values (arrays)."""
        cols.setdefault(ch, ([], [], [], []))
        cols[ch][2].append(t)
        cols[ch][3].append(v)

    fast_types = {"joint_states": "sensor_msgs/msg/JointState", "imu": "sensor_msgs/msg/Imu"}
    # per fast connection: [message indices in the bag, stamps, raw messages, bytes held]
    batches: dict[int, list] = {}

    def flush(conn, reader):
        b = batches[conn.id]
        ks, stamps, raws = b[0], b[1], b[2]
        batches[conn.id] = [[], [], [], 0]
        if not raws:
            return
        t = np.asarray(stamps, dtype=np.int64) * 1e-9

        def deserialize(raw):
            return reader.deserialize(raw, conn.msgtype)

        if role_of[conn.topic] == "imu":
            v = _cdr_imu(raws, deserialize)
            for c, ch in enumerate(("wz", "ax", "ay")):
                put_batch(ch, t, v[:, c])
        else:
            v = r * _cdr_wheels(raws, ks, left, right, deserialize, where, conn.topic)
            put_batch("wheel_left", t, v[:, 0])
            put_batch("wheel_right", t, v[:, 1])

    paths = [p]
    try:
        with AnyReader(paths) as reader:
            by_topic = {c.topic: c for c in reader.connections}
            for role, topic in topics.items():
                if topic not in by_topic:
                    raise LogError(f"{where}: topic {topic!r} ({role}) is not in the bag; it has "
                                   f"{sorted(by_topic)}")
            role_of = {topic: role for role, topic in topics.items()}
            conns = [c for c in reader.connections if c.topic in role_of]
            batches.update({c.id: [[], [], [], 0] for c in conns
                            if reader.is2 and fast_types.get(role_of[c.topic]) == c.msgtype})
            conn_of = {c.id: c for c in conns}
            # MCAP: records read by logs.mcap, not rosbags' iterator (5 µs a message); a topic
            # with several connections (types) is left to rosbags
            files = mcap_files(p, reader) if len({c.topic for c in conns}) == len(conns) else []
            if files:
                wanted = {c.topic: c for c in conns}
                stream = itertools.chain.from_iterable(mcap_messages(f, wanted) for f in files)
            else:
                stream = reader.messages(connections=conns)
            for k, (conn, stamp, raw) in enumerate(stream):
                b = batches.get(conn.id)
                if b is not None:  # kept raw, decoded a batch at a time (flush)
                    b[0].append(k)
                    b[1].append(stamp)
                    b[2].append(raw)
                    b[3] += len(raw)
                    if b[3] >= CDR_BATCH_BYTES or len(b[2]) >= CDR_BATCH:
                        flush(conn, reader)
                    continue
                role = role_of[conn.topic]
                msg = reader.deserialize(raw, conn.msgtype)
                t = stamp * 1e-9
                if role == "joint_states":
                    names = tuple(msg.name)
                    if names not in index_of:  # the joint order, looked up once per name list
                        missing = [j for j in left + right if j not in names]
                        if missing:
                            raise LogError(f"{where}: topic {conn.topic!r} message {k}: joint "
                                           f"{missing[0]!r} not in its names {list(names)}")
                        index_of[names] = ([names.index(j) for j in left],
                                           [names.index(j) for j in right])
                    il, ir = index_of[names]
                    vel = msg.velocity
                    if len(vel) != len(names):
                        raise LogError(f"{where}: topic {conn.topic!r} message {k}: velocity has "
                                       f"{len(vel)} values for {len(names)} joints")
                    put("wheel_left", t, r * sum(float(vel[i]) for i in il) / len(il))
                    put("wheel_right", t, r * sum(float(vel[i]) for i in ir) / len(ir))
                elif role == "imu":
                    put("wz", t, msg.angular_velocity.z)
                    put("ax", t, msg.linear_acceleration.x)
                    put("ay", t, msg.linear_acceleration.y)
                elif role == "odometry":
                    put("x", t, msg.pose.pose.position.x)
                    put("y", t, msg.pose.pose.position.y)
                    put("yaw", t, _yaw(msg.pose.pose.orientation))
                    put("vx", t, msg.twist.twist.linear.x)
                else:
                    tw = msg.twist if hasattr(msg, "twist") else msg
                    put("cmd_vx", t, tw.linear.x)
                    put("cmd_wz", t, tw.angular.z)
            for cid in list(batches):
                flush(conn_of[cid], reader)
    except LogError:
        raise
    except (AnyReaderError, UnicodeDecodeError, FileNotFoundError, EOFError,
            struct.error) as e:
        # rosbags' own errors on a damaged file (truncated, empty, bad magic, a
        # malformed database or metadata.yaml, a rosbag2 folder without one) and the
        # decoding errors of bytes that are not what their record says
        raise LogError(f"{where}: not a readable ROS bag or MCAP file "
                       f"({type(e).__name__}: {e})") from None
    max_gap = float(m.get("max_gap", DEFAULT_MAX_GAP))
    series = {}
    for ch, (ts, vs, tb, vb) in cols.items():
        t = np.concatenate([np.asarray(ts, dtype=float), *tb])
        v = np.concatenate([np.asarray(vs, dtype=float), *vb])
        order = np.argsort(t, kind="stable")
        t, v = t[order], v[order]
        check_series(where, ch, v, None)
        keep = np.concatenate([[True], np.diff(t) > 0])  # duplicate stamps: keep the first
        t, v = t[keep], v[keep]
        if t.size < 2:
            raise LogError(f"{where}: channel {ch!r} has fewer than two messages")
        check_gaps(where, ch, t, max_gap)
        series[ch] = (t, v)
    if "wheel_left" not in series:
        raise LogError(f"{where}: no JointState messages on {topics['joint_states']!r}")
    clock = uniform_clock(series["wheel_left"][0], m.get("dt"))
    return assemble(series, clock, name=p.stem, source=where, terrain=m.get("terrain", ""),
                    meta={"format": "bag"})


def read_log(path: str | os.PathLike, fmt: str | None = None, mapping=None,
             max_gap: float = DEFAULT_MAX_GAP) -> DriveLog:
    """Read one run in ``fmt`` (default: ``borealtc`` for ``pro_*.csv``, ``csv`` for other
    ``.csv`` files, else ``bag``); ``csv`` and ``bag`` need ``mapping`` (a map file)."""
    p = Path(path)
    if fmt is None:
        fmt = ("borealtc" if p.name.startswith("pro_") else "csv") if p.suffix == ".csv" else "bag"
    if fmt not in FORMATS:
        raise LogError(f"--format = {fmt!r}: must be one of {list(FORMATS)}")
    if fmt == "borealtc":
        return read_borealtc(p, max_gap=max_gap)
    if mapping is None:
        raise LogError(f"{p}: format {fmt!r} needs a column/topic map (--map map.toml)")
    return read_csv(p, mapping) if fmt == "csv" else read_bag(p, mapping)


__all__ = ["CHANNELS", "FORMATS", "UNITS", "borealtc_pair", "read_bag", "read_borealtc",
           "read_csv", "read_log", "read_map", "read_table", "unit_factor"]
