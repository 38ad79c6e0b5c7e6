"""Drive logs: readers, bad-log errors, resampling rule, baselines, fit round trip, CLI."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.cli import main
from skidsteer.logs import DriveLog, LogError, read_borealtc, read_csv, resample
from skidsteer.logs.fit import fit_logs
from skidsteer.logs.readers import read_bag
from skidsteer.logs.replay import default_backend, differential_drive, replay_window, windows
from skidsteer.logs.score import PREDICTORS

DATA = Path(__file__).parent / "data" / "borealtc"
PRESET = Path(ss.__file__).parent / "data" / "husky_a200.toml"


def husky():
    return ss.load(PRESET)


# ------------------------------------------------------------------------------------------
# preset


def test_husky_preset_loads_and_every_value_is_marked():
    v = husky()
    assert v.name == "husky_a200" and v.motor.motors_per_side == 1
    for line in PRESET.read_text().splitlines():
        if "=" in line and not line.lstrip().startswith("#") and not line.startswith("name"):
            assert re.search(r"#.*\b(vendor|authors|assumed|measured)\b", line), line


# ------------------------------------------------------------------------------------------
# BorealTC reader and the resampling rule


def test_borealtc_reader_uses_the_pro_clock_and_interval_means_of_the_imu():
    log = read_borealtc(DATA / "ICE" / "pro_06.csv")
    assert log.terrain == "ICE" and log.has("current_left") and log.has("wz")
    pro = np.loadtxt(DATA / "ICE" / "pro_06.csv", delimiter=",", skiprows=1)
    imu = np.loadtxt(DATA / "ICE" / "imu_06.csv", delimiter=",", skiprows=1)
    k = 10  # an interior tick: the mean of the IMU rows in (t_{k-1}, t_k], computed directly
    i0 = int(np.searchsorted(pro[:, 0], log.t[k]))
    assert pro[i0, 0] == log.t[k]
    rows = (imu[:, 0] > log.t[k - 1]) & (imu[:, 0] <= log.t[k])
    assert rows.sum() >= 10
    assert log.wz[k] == pytest.approx(imu[rows, 3].mean(), abs=1e-12)
    assert log.wheel_left[k] == pro[i0, 3]


def test_resample_is_causal():
    # a step at t = 1.0 s may not show on any tick before 1.0 s (no look-ahead)
    ts = np.arange(0, 2, 0.01)
    ys = (ts >= 1.0).astype(float)
    grid = np.arange(0, 2, 0.15)
    out = resample(ts, ys, grid)
    assert np.all(out[grid < 1.0] == 0)
    assert np.all(out[grid >= 1.15] == 1)


# ------------------------------------------------------------------------------------------
# bad logs: file, column and row named


def _pair(tmp_path, pro_text, imu_text=None):
    d = tmp_path / "T"
    d.mkdir()
    (d / "pro_00.csv").write_text(pro_text)
    imu = imu_text or "time,wx,wy,wz,ax,ay,az\n" + "".join(
        f"{0.01 * i:.2f},0,0,0.1,0,0,9.8\n" for i in range(200))
    (d / "imu_00.csv").write_text(imu)
    return d / "pro_00.csv"


PRO_OK = "time,curL,curR,velL,velR\n" + "".join(
    f"{0.15 * i:.2f},1,1,0.2,0.3\n" for i in range(12))


@pytest.mark.parametrize("edit, pattern", [
    (lambda s: s.replace("velR", "vR"), r"pro_00.csv: column 'velR' is missing"),
    (lambda s: s.replace("0.45,1,1", "0.2,1,1"), r"column 'time' row 5: time 0.2 s does not"),
    (lambda s: s.replace("0.60,1,1,0.2", "0.60,1,1,nan"), r"column 'velL' row 6: value nan"),
    (lambda s: s.replace("0.75,1,1,0.2", "0.75,1,1,fast"), r"column 'velL' row 7: 'fast' is"),
    # a blank cell was skipped and the previous tick's value held in its place (issue 25)
    (lambda s: s.replace("0.60,1,1,0.2", "0.60,1,1,"), r"pro_00.csv: column 'velL' row 6: empty"),
    (lambda s: s.replace("0.60,1,1,0.2", "0.60,,1,0.2"), r"pro_00.csv: column 'curL' row 6: empty"),
    (lambda s: s.replace("0.60,1,1,0.2", "0.60,1,1, "), r"pro_00.csv: column 'velL' row 6: empty"),
    (lambda s: s.replace("0.90,", "3.90,").replace("1.05,", "4.05,").replace("1.20,", "4.20,")
     .replace("1.35,", "4.35,").replace("1.50,", "4.50,").replace("1.65,", "4.65,"),
     r"column 'velL' row 8: gap of 3.15 s"),
])
def test_bad_borealtc_logs_name_file_column_row(tmp_path, edit, pattern):
    p = _pair(tmp_path, edit(PRO_OK))
    with pytest.raises(LogError, match=pattern):
        read_borealtc(p)


def test_missing_imu_file_is_named(tmp_path):
    p = _pair(tmp_path, PRO_OK)
    (p.parent / "imu_00.csv").unlink()
    with pytest.raises(LogError, match="imu_00.csv"):
        read_borealtc(p)


# ------------------------------------------------------------------------------------------
# generic CSV with a TOML map


MAP = """
wheel_radius = 0.2
dt = 0.1
[columns]
time = { column = "stamp", unit = "ms" }
wheel_left = { column = "wl", unit = "rad/s" }
wheel_right = { column = "vr", unit = "km/h" }
wz = { column = "g", unit = "deg/s", sign = -1 }
"""


def _csv(tmp_path, text, mapping=MAP):
    (tmp_path / "m.toml").write_text(mapping)
    (tmp_path / "run.csv").write_text(text)
    return tmp_path / "run.csv", tmp_path / "m.toml"


def test_csv_map_converts_units_signs_and_skips_empty_cells(tmp_path):
    rows = ["stamp,wl,vr,g"]
    for i in range(40):  # wheels at 20 Hz, gyro at 10 Hz (empty cells between)
        g = "10" if i % 2 == 0 else ""
        rows.append(f"{50 * i},1.5,3.6,{g}")
    p, m = _csv(tmp_path, "\n".join(rows) + "\n")
    log = read_csv(p, m)
    assert np.allclose(np.diff(log.t), 0.1)
    assert np.allclose(log.wheel_left, 1.5 * 0.2)       # rad/s times the wheel radius
    assert np.allclose(log.wheel_right, 1.0)            # 3.6 km/h
    assert np.allclose(log.wz, -np.radians(10))         # deg/s, sign flipped


@pytest.mark.parametrize("mapping, pattern", [
    (MAP.replace('unit = "deg/s"', 'unit = "degrees per second"'),
     r"wz unit 'degrees per second' does not parse"),
    (MAP.replace("wheel_radius = 0.2\n", ""), r"wheel_left in 'rad/s' needs wheel_radius"),
    (MAP.replace('column = "g"', 'column = "gyro"'), r"run.csv: column 'gyro' is missing"),
])
def test_bad_csv_maps_are_named(tmp_path, mapping, pattern):
    p, m = _csv(tmp_path, "stamp,wl,vr,g\n0,1,1,1\n50,1,1,1\n100,1,1,1\n", mapping)
    with pytest.raises(LogError, match=pattern):
        read_csv(p, m)


# ------------------------------------------------------------------------------------------
# ROS bags (optional extra)


def _write_bag(path, version, n=60, payload=0):
    """A bag of ``n`` JointState + Imu message pairs at 20 Hz: ``version`` 1 (ROS 1), 2
    (ROS 2, sqlite3) or ``"mcap"`` (ROS 2, MCAP storage); ``payload`` extra values in each
    JointState's ``position`` (unused by the reader: bulk to make a large bag)."""
    rosbags = pytest.importorskip("rosbags")
    del rosbags
    from rosbags.typesys import Stores, get_typestore

    if version == 1:
        from rosbags.rosbag1 import Writer
        store = get_typestore(Stores.ROS1_NOETIC)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer
        store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    Time = T["builtin_interfaces/msg/Time"]
    Header = T["std_msgs/msg/Header"]
    js_t, imu_t = "sensor_msgs/msg/JointState", "sensor_msgs/msg/Imu"
    vec, quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    if version == 1:
        writer = Writer(path)
    else:
        plugin = StoragePlugin.MCAP if version == "mcap" else StoragePlugin.SQLITE3
        writer = Writer(path, version=8, storage_plugin=plugin)
    names = ["fl", "fr", "rl", "rr"]
    vel = np.array([1.0, 2.0, 1.0, 2.0])
    pos = np.arange(4 + payload, dtype=float)  # read by nothing: bulk (8 bytes a value)
    with writer as w:
        cj = w.add_connection("/joint_states", js_t, typestore=store)
        ci = w.add_connection("/imu", imu_t, typestore=store)
        for k in range(n):
            t_ns = 1_000_000_000 + k * 50_000_000
            st = Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
            hd = Header(seq=k, stamp=st, frame_id="base") if version == 1 else \
                Header(stamp=st, frame_id="base")
            js = T[js_t](header=hd, name=names, position=pos, velocity=vel,
                         effort=np.zeros(0))
            imu = T[imu_t](header=hd, orientation=quat(x=0, y=0, z=0, w=1),
                           orientation_covariance=np.zeros(9),
                           angular_velocity=vec(x=0, y=0, z=0.25),
                           angular_velocity_covariance=np.zeros(9),
                           linear_acceleration=vec(x=0.1, y=0, z=9.8),
                           linear_acceleration_covariance=np.zeros(9))
            ser = store.serialize_ros1 if version == 1 else store.serialize_cdr
            w.write(cj, t_ns, ser(js, js_t))
            w.write(ci, t_ns + 1000, ser(imu, imu_t))


BAG_MAP = {"wheel_radius": 0.1, "dt": 0.1,
           "topics": {"joint_states": "/joint_states", "imu": "/imu"},
           "joints": {"left": ["fl", "rl"], "right": ["fr", "rr"]}}


@pytest.mark.parametrize("version", [1, 2, "mcap"])
def test_bag_reader_ros1_ros2_and_mcap(tmp_path, version):
    path = tmp_path / ("run.bag" if version == 1 else "run")
    _write_bag(path, version)
    paths = [path]
    if version == "mcap":  # the rosbag2 folder and the bare .mcap file inside it
        paths.append(next(path.glob("*.mcap")))
    for p in paths:
        log = read_bag(p, BAG_MAP)
        assert np.allclose(log.wheel_left, 0.1) and np.allclose(log.wheel_right, 0.2)
        assert np.allclose(log.wz, 0.25)
        assert log.duration == pytest.approx(2.9, abs=0.11)  # 60 messages at 20 Hz, 0.1 s clock
    with pytest.raises(LogError, match="topic '/odom' .* not in the bag"):
        read_bag(path, {**BAG_MAP, "topics": {**BAG_MAP["topics"], "odometry": "/odom"}})


def test_bag_fields_decoded_in_batches_follow_each_messages_layout(tmp_path):
    """The fast CDR path (readers._cdr_wheels, _cdr_imu) decodes messages of one length with
    one layout. Here every second JointState lists its joints in reverse order (the same
    length, another layout) and the frame_id changes length half-way (another offset): a
    path that reused the first message's layout would give the left side the right's speed
    in half the messages (mean 0.15 m/s, not 0.1) or read the gyro from the wrong bytes."""
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    js_t, imu_t = "sensor_msgs/msg/JointState", "sensor_msgs/msg/Imu"
    vec, quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    path = tmp_path / "run"
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        cj = w.add_connection("/joint_states", js_t, typestore=store)
        ci = w.add_connection("/imu", imu_t, typestore=store)
        for k in range(60):
            t_ns = 1_000_000_000 + k * 50_000_000
            hd = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                frame_id="base" if k < 30 else "base_link_with_a_long_name")
            names, vel = ((["fl", "fr", "rl", "rr"], [1.0, 2.0, 1.0, 2.0]) if k % 2 == 0 else
                          (["rr", "rl", "fr", "fl"], [2.0, 1.0, 2.0, 1.0]))
            js = T[js_t](header=hd, name=names, position=np.zeros(k % 3), velocity=np.array(vel),
                         effort=np.zeros(0))
            imu = T[imu_t](header=hd, orientation=quat(x=0.5, y=0.5, z=0.5, w=0.5),
                           orientation_covariance=np.full(9, 7.0),
                           angular_velocity=vec(x=3.0, y=4.0, z=0.25),
                           angular_velocity_covariance=np.full(9, 8.0),
                           linear_acceleration=vec(x=0.1, y=-0.2, z=9.8),
                           linear_acceleration_covariance=np.full(9, 9.0))
            w.write(cj, t_ns, store.serialize_cdr(js, js_t))
            w.write(ci, t_ns + 1000, store.serialize_cdr(imu, imu_t))
    log = read_bag(path, BAG_MAP)
    # exact: every message carries these values, and a tick's value is a mean of them
    np.testing.assert_allclose(log.wheel_left, 0.1, rtol=1e-12)
    np.testing.assert_allclose(log.wheel_right, 0.2, rtol=1e-12)
    np.testing.assert_allclose(log.wz, 0.25, rtol=1e-12)
    np.testing.assert_allclose(log.ax, 0.1, rtol=1e-12)
    np.testing.assert_allclose(log.ay, -0.2, rtol=1e-12)


ROS2_TYPES = {"/joint_states": "sensor_msgs/msg/JointState", "/imu": "sensor_msgs/msg/Imu",
              "/odom": "nav_msgs/msg/Odometry", "/cmd_vel": "geometry_msgs/msg/Twist"}
"""The topics (and their ROS 2 types) of the bags the MCAP tests write."""


def _random_messages(store, rng, n, topics):
    """``n`` ticks at stamps 40–60 ms apart from 1 s: ``(stamp in ns, [(topic, type,
    message), …])``, one message with random values for each of ``topics`` (keys of
    :data:`ROS2_TYPES`), built with the rosbags typestore ``store``."""
    T = store.types
    vec, quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]

    def v3():
        return vec(*rng.normal(size=3))

    def odometry(hd):
        return T[ROS2_TYPES["/odom"]](
            header=hd, child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](*rng.normal(size=3)),
                    orientation=quat(0, 0, math.sin(h := rng.normal()), math.cos(h))),
                covariance=np.zeros(36)),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=v3(), angular=v3()),
                covariance=np.zeros(36)))

    make = {
        "/joint_states": lambda hd: T[ROS2_TYPES["/joint_states"]](
            header=hd, name=["fl", "fr", "rl", "rr"], position=rng.normal(size=4),
            velocity=rng.normal(size=4), effort=np.zeros(0)),
        "/imu": lambda hd: T[ROS2_TYPES["/imu"]](
            header=hd, orientation=quat(0, 0, 0, 1), orientation_covariance=np.zeros(9),
            angular_velocity=v3(), angular_velocity_covariance=np.zeros(9),
            linear_acceleration=v3(), linear_acceleration_covariance=np.zeros(9)),
        "/odom": odometry,
        "/cmd_vel": lambda hd: T[ROS2_TYPES["/cmd_vel"]](linear=v3(), angular=v3()),
    }
    t_ns = 1_000_000_000
    for _ in range(n):
        t_ns += int(rng.integers(40_000_000, 60_000_000))
        hd = T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
            frame_id="base")
        yield t_ns, [(topic, ROS2_TYPES[topic], make[topic](hd)) for topic in topics]


def _write_varied_mcap(path, compression=None, n=300):
    """A ROS 2 MCAP bag of ``n`` JointState, Imu, Odometry and Twist messages each with
    random values, at jittered stamps; ``compression`` a rosbags ``CompressionMode`` name
    (``"STORAGE"``: zstd chunks, ``"MESSAGE"``: rosbag2's per-message zstd)."""
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    w = Writer(path, version=8, storage_plugin=StoragePlugin.MCAP)
    if compression:
        w.set_compression(CompressionMode[compression], CompressionFormat.ZSTD)
    with w:
        conns = {t: w.add_connection(t, ty, typestore=store) for t, ty in ROS2_TYPES.items()}
        for t_ns, msgs in _random_messages(store, np.random.default_rng(7), n, ROS2_TYPES):
            for j, (topic, typ, msg) in enumerate(msgs):
                w.write(conns[topic], t_ns + 1000 * j, store.serialize_cdr(msg, typ))
    return {**BAG_MAP, "topics": {"joint_states": "/joint_states", "imu": "/imu",
                                  "odometry": "/odom", "cmd_vel": "/cmd_vel"}}


@pytest.mark.parametrize("compression", [None, "STORAGE"])
def test_mcap_records_are_rosbags_messages(tmp_path, compression):
    """skidsteer.logs.mcap reads MCAP message records itself (rosbags' iterator is the slow
    part of reading a bag). It must yield exactly rosbags' messages: the same connections,
    stamps and payload bytes, uncompressed and with zstd chunks; and read_bag must give the
    same log, to the bit, with the fast path as without it."""
    from rosbags.highlevel import AnyReader

    from skidsteer.logs import mcap, readers

    path = tmp_path / "run"
    m = _write_varied_mcap(path, compression)
    with AnyReader([path]) as r:
        files = mcap.mcap_files(path, r)
        assert files == sorted(path.glob("*.mcap")) and len(files) == 1
        want = sorted((c.topic, t, bytes(raw)) for c, t, raw in r.messages())
        wanted = {c.topic: c for c in r.connections}
        got = sorted((c.topic, t, bytes(raw)) for c, t, raw in mcap.messages(files[0], wanted))
        # a channel not asked for is left out
        del wanted["/cmd_vel"]
        fewer = list(mcap.messages(files[0], wanted))
    assert got == want and len(got) == 4 * 300
    assert len(fewer) == 3 * 300 and all(c.topic != "/cmd_vel" for c, _, _ in fewer)
    fast = read_bag(path, m)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(readers, "mcap_files", lambda *a: [])
        slow = read_bag(path, m)
    for ch in ("wheel_left", "wheel_right", "wz", "ax", "ay", "x", "y", "yaw", "vx",
               "cmd_vx", "cmd_wz"):
        a, b = getattr(fast, ch), getattr(slow, ch)
        assert a is not None and np.array_equal(a, b), ch


def _recompress_chunks(data: bytes, codec: str, compress) -> bytes:
    """``data`` (an MCAP file with uncompressed chunks) with every chunk's records compressed
    by ``compress`` and labelled ``codec`` (the MCAP spec's Chunk layout; the summary's
    chunk offsets go stale, which the record reader does not use)."""
    import struct

    out, pos = [data[:8]], 8
    while True:
        op, n = struct.unpack_from("<BQ", data, pos)
        content = data[pos + 9:pos + 9 + n]
        if op == 0x06:
            head = content[:28]
            (k,) = struct.unpack_from("<I", content, 28)
            assert content[32:32 + k] == b""  # written uncompressed
            (m,) = struct.unpack_from("<Q", content, 32 + k)
            packed = compress(content[40 + k:40 + k + m])
            content = (head + struct.pack("<I", len(codec)) + codec.encode()
                       + struct.pack("<Q", len(packed)) + packed)
        out.append(struct.pack("<BQ", op, len(content)) + content)
        pos += 9 + n
        if op == 0x02:  # the footer: the closing magic follows
            out.append(data[pos:])
            break
    return b"".join(out)


def test_mcap_reader_decodes_lz4_chunks(tmp_path):
    """rosbags writes zstd chunks or none; MCAP also allows lz4. The same bag with its chunks
    recompressed as lz4 yields the same messages as the uncompressed one."""
    lz4_frame = pytest.importorskip("lz4.frame")
    from skidsteer.logs import mcap

    _write_varied_mcap(tmp_path / "plain", None, n=40)
    src = next((tmp_path / "plain").glob("*.mcap"))
    packed = tmp_path / "lz4.mcap"
    packed.write_bytes(_recompress_chunks(src.read_bytes(), "lz4", lz4_frame.compress))
    assert packed.stat().st_size < src.stat().st_size  # the chunks really are compressed
    wanted = {"/imu": "imu", "/joint_states": "js"}
    want = list(mcap.messages(src, wanted))
    assert len(want) == 80 and list(mcap.messages(packed, wanted)) == want


def _write_foxglove_mcap(path, compression: str, n=60):
    """A bare ROS 2 MCAP file written by Foxglove's own ``mcap`` writer (not rosbags): ros2msg
    schemas, CDR payloads from rosbags' serialiser, chunk CRCs on, ``compression`` one of
    its ``CompressionType`` names, or ``"UNCHUNKED"``: every record at the top level."""
    writer_mod = pytest.importorskip("mcap.writer")
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    topics = ("/joint_states", "/imu")
    with open(path, "wb") as f:
        w = writer_mod.Writer(  # several chunks in a small file, or none
            f, chunk_size=4096, use_chunking=compression != "UNCHUNKED",
            compression=writer_mod.CompressionType[
                "NONE" if compression == "UNCHUNKED" else compression])
        w.start(profile="ros2", library="skidsteer tests")
        ids = {}
        for topic in topics:
            typ = ROS2_TYPES[topic]
            sid = w.register_schema(name=typ, encoding="ros2msg",
                                    data=store.generate_msgdef(typ, ros_version=2)[0].encode())
            ids[topic] = w.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
        for t_ns, msgs in _random_messages(store, np.random.default_rng(3), n, topics):
            for j, (topic, typ, msg) in enumerate(msgs):
                w.add_message(channel_id=ids[topic], log_time=t_ns + 1000 * j,
                              publish_time=t_ns + 1000 * j,
                              data=store.serialize_cdr(msg, typ))
        w.finish()


@pytest.mark.parametrize("compression", ["NONE", "LZ4", "ZSTD", "UNCHUNKED"])
def test_mcap_reader_reads_another_writers_files(tmp_path, compression):
    """A file from Foxglove's reference writer (chunk CRCs on, lz4 or zstd or no
    compression, or no chunks at all; its own record order) yields rosbags' messages, and
    read_bag gives the same log to the bit with and without the fast path."""
    from rosbags.highlevel import AnyReader

    from skidsteer.logs import mcap, readers

    path = tmp_path / "run.mcap"
    _write_foxglove_mcap(path, compression)
    with AnyReader([path]) as r:
        assert mcap.mcap_files(path, r) == [path]
        want = sorted((c.topic, t, bytes(raw)) for c, t, raw in r.messages())
        got = sorted((c.topic, t, raw) for c, t, raw in mcap.messages(
            path, {c.topic: c for c in r.connections}))
    assert got == want and len(got) == 120
    m = {**BAG_MAP, "dt": 0.2}
    fast = read_bag(path, m)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(readers, "mcap_files", lambda *a: [])
        slow = read_bag(path, m)
    for ch in ("wheel_left", "wheel_right", "wz", "ax", "ay"):
        assert np.array_equal(getattr(fast, ch), getattr(slow, ch)), ch


def test_mcap_reader_checks_the_chunk_crc(tmp_path):
    """Foxglove's writer records each chunk's CRC-32. One byte changed inside an
    uncompressed chunk's records still parses, so only the CRC can tell: it must."""
    from skidsteer.logs import mcap

    path = tmp_path / "run.mcap"
    _write_foxglove_mcap(path, "NONE")
    data = path.read_bytes()
    at = data.index(b"base") + 2  # inside the first frame_id, in the first chunk
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(data[:at] + bytes([data[at] ^ 0x01]) + data[at + 1:])
    with pytest.raises(LogError, match=r"MCAP chunk at byte \d+ is corrupt"):
        list(mcap.messages(bad, {"/imu": "imu", "/joint_states": "js"}))


def test_mcap_reader_leaves_message_compressed_bags_to_rosbags(tmp_path):
    """rosbag2's per-message compression zstd-compresses each payload, which the record
    reader does not undo: such a bag must go through rosbags, and read the same as the
    uncompressed one."""
    from rosbags.highlevel import AnyReader

    from skidsteer.logs import mcap

    m = _write_varied_mcap(tmp_path / "z", "MESSAGE", n=40)
    _write_varied_mcap(tmp_path / "plain", None, n=40)
    with AnyReader([tmp_path / "z"]) as r:
        assert mcap.mcap_files(tmp_path / "z", r) == []
    a, b = read_bag(tmp_path / "z", m), read_bag(tmp_path / "plain", m)
    assert np.array_equal(a.wz, b.wz) and np.array_equal(a.x, b.x)


def test_mcap_reader_names_a_truncated_or_corrupt_file(tmp_path):
    from skidsteer.logs import mcap

    _write_varied_mcap(tmp_path / "zs", "STORAGE", n=40)
    data = next((tmp_path / "zs").glob("*.mcap")).read_bytes()
    wanted = {"/imu": "imu"}
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(LogError, match=r"bad\.mcap: MCAP file truncated at byte \d+"):
        list(mcap.messages(bad, wanted))
    # one byte flipped inside the first chunk's zstd data
    at = data.index(b"zstd") + 40
    bad.write_bytes(data[:at] + bytes([data[at] ^ 0xFF]) + data[at + 1:])
    with pytest.raises(LogError, match=r"bad\.mcap: MCAP chunk at byte \d+ is corrupt"):
        list(mcap.messages(bad, wanted))
    bad.write_bytes(b"not an mcap file")
    with pytest.raises(LogError, match="not an MCAP file"):
        list(mcap.messages(bad, wanted))
    # a wanted topic whose channel is not CDR (uncompressed chunks: the channel records are
    # plain bytes, so its encoding string can be rewritten in place)
    _write_varied_mcap(tmp_path / "plain", None, n=5)
    data = next((tmp_path / "plain").glob("*.mcap")).read_bytes()
    cdr = b"\x03\x00\x00\x00cdr"
    assert cdr in data
    bad.write_bytes(data.replace(cdr, b"\x03\x00\x00\x00xyz"))
    with pytest.raises(LogError, match="topic '/imu' is encoded as 'xyz', not 'cdr'"):
        list(mcap.messages(bad, wanted))


def test_a_large_bag_is_streamed_not_loaded(tmp_path):
    """Peak memory while reading stays far below the bag's size: the messages are read one
    MCAP chunk at a time (skidsteer.logs.mcap), decoded a bounded batch at a time, and only
    a few numbers per message are kept."""
    import tracemalloc

    path = tmp_path / "big"
    _write_bag(path, "mcap", n=400, payload=6000)  # 48 kB per JointState: a 19 MB bag
    size = sum(f.stat().st_size for f in path.iterdir())
    assert size > 15e6
    tracemalloc.start()
    try:
        log = read_bag(path, BAG_MAP)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(log) > 150 and np.allclose(log.wheel_right, 0.2)
    # a reader that held every message (or the file) would peak above the bag's size; a
    # streamed one holds one MCAP chunk (rosbags writes ~1 MB chunks) plus ~30 bytes per
    # kept number
    assert peak < size / 5, (peak, size)


# ------------------------------------------------------------------------------------------
# baselines and replay


def test_differential_drive_and_replay_on_a_spin_in_place():
    log = read_borealtc(DATA / "ICE" / "pro_06.csv")
    w = windows(log, 6.0, 1)[0]
    v = husky()
    dd = differential_drive(v, w)
    assert np.allclose(dd, (w.wheel_right[1:] - w.wheel_left[1:]) / v.geometry.track)
    rp = replay_window(v, w)
    # spinning in place, the skidding model turns slower than the no-slip kinematics but in
    # the same direction
    late = slice(len(rp.wz) // 2, None)
    assert np.all(rp.wz[late] > 0) and np.all(rp.wz[late] < dd[late])
    assert np.all(np.isfinite(rp.currents(v)[0]))


def test_torque_replay_turns_logged_currents_into_the_motion_of_a_known_torque_run():
    """A truth run driven by known side torques (reversing, three torque steps) is logged
    like BorealTC (current magnitudes ``|τ|/(n K_t G)``, interval-mean rim speeds); the
    torque replay must rebuild the signed torques through the motor model and predict the
    rim speeds and yaw rate of the truth run."""
    v = husky()
    dt, per = 0.15625, 13  # s: 6.4 Hz (a binary fraction, exact clock); 13 ticks a step
    tau = -np.repeat([4.0, 5.5, 3.0], per)  # N·m a side, reversing (above rolling resistance)
    n = tau.size
    edges = dt * np.arange(n + 1)
    truth = ss.simulate(v, inputs=ss.PiecewiseTorque(tuple(edges[:-1]), tuple(tau), tuple(tau)),
                        duration=float(edges[-1]), model="slip", output_dt=dt / 4,
                        backend=default_backend())

    def ticks(x):  # log value at t_k: mean over (t_{k-1}, t_k]
        return np.concatenate([[x[0]], x[1:].reshape(n, 4).mean(axis=1)])

    names, r = truth.state_names, v.geometry.wheel_radius
    speed = ticks(truth.states[:, names.index("omega_left")] * r)
    assert speed[-1] < -0.5  # the run really moves (backwards), so the signs matter
    k = v.motor.motors_per_side * v.motor.torque_constant * v.motor.gear_ratio
    amps = np.abs(np.concatenate([[tau[0]], tau])) / k
    log = DriveLog(t=edges, wheel_left=speed, wheel_right=speed,
                   wz=ticks(truth.velocity[:, 2]), current_left=amps, current_right=amps,
                   name="torque-truth")
    rp = replay_window(v, log, drive="current")
    # the same equations integrated twice (rtol 1e-6): agreement to 1 mm/s; a one-tick shift
    # of the torque hold would be 0.16 m/s² x 0.156 s = 25 mm/s off, a 5 % error in n K_t G
    # about 40 mm/s by the end
    assert np.abs(rp.wheel_left - speed[1:]).max() < 1e-3
    assert np.abs(rp.wheel_right - speed[1:]).max() < 1e-3
    assert np.abs(rp.wz - log.wz[1:]).max() < 1e-3
    with pytest.raises(ss.ParameterError, match="torque replay needs logged currents"):
        replay_window(v, DriveLog(t=edges, wheel_left=speed, wheel_right=speed), drive="current")


def test_anisotropic_coulomb_turns_with_one_steering_efficiency_at_every_turn_ratio():
    """Why the fitted model ties the constant-χ baseline on prescribed-speed logs: with the
    anisotropic Coulomb law the tyre forces depend on the slip directions only, and the steady
    yaw rate is χ (v_R − v_L)/t with the same χ from a gentle turn to a spin in place. The
    shear-displacement law (forces grow with the slip) does not have that property."""
    base = husky().with_changes(**{"contact.lateral_friction_coefficient": 0.4})

    def chi(v, kappa):  # steady yaw rate over the differential-drive one
        d, vx = 0.3 * kappa, 0.3 * (1 - kappa)
        tr = ss.simulate(v, inputs=ss.PrescribedSpeed((0.0,), (vx - d,), (vx + d,)),
                         duration=3.0, model="slip", output_dt=0.05,
                         initial=ss.InitialState(vx=vx))
        return tr.velocity[-1, 2] / (2 * d / v.geometry.track)

    coulomb = [chi(base, k) for k in (0.2, 0.5, 1.0)]
    assert 0.4 < coulomb[0] < 0.95  # it does skid (χ < 1)
    # steady state to the integrator's tolerance; 0.5 % is far below the 5 % change below
    assert max(coulomb) - min(coulomb) < 0.005 * coulomb[0]
    shear = base.with_changes(**{"contact.law": "shear-displacement",
                                 "contact.shear_modulus": 0.02})
    assert chi(shear, 0.5) < 0.95 * chi(shear, 1.0)


# ------------------------------------------------------------------------------------------
# round trip: logs simulated by skidsteer from a known vehicle are fitted back


def _synthetic_log(truth, rng):
    dt = 0.15625  # s, 6.4 Hz like BorealTC (a binary fraction: exact clock)
    levels = [(0.3, 0.3), (0.1, 0.4), (-0.2, 0.2), (0.35, 0.05), (0.25, -0.25), (0.2, 0.35)]
    per = 13
    vl = np.repeat([a for a, _ in levels], per)
    vr = np.repeat([b for _, b in levels], per)
    n = len(vl)
    times = dt * np.arange(n)
    sub = 4
    # simulate picks a stiff method for a lag or a dig-in (models.slip.method_for)
    tr = ss.simulate(truth, inputs=ss.PrescribedSpeed(tuple(times), tuple(vl), tuple(vr)),
                     duration=float(n * dt), model="slip", output_dt=dt / sub,
                     initial=ss.InitialState(vx=0.3, rim_left=0.3, rim_right=0.3),
                     backend=default_backend())
    wz = tr.velocity[1:, 2].reshape(n, sub).mean(axis=1)
    kt = truth.motor.torque_constant * truth.motor.gear_ratio
    il = np.abs(tr.outputs["tau_left"][1:].reshape(n, sub).mean(axis=1)) / kt
    ir = np.abs(tr.outputs["tau_right"][1:].reshape(n, sub).mean(axis=1)) / kt
    q_v, q_i = 0.0157, 0.131  # BorealTC's steps: rim speed m/s, current A
    t = times + dt  # the value at t_k describes (t_{k-1}, t_k]
    return DriveLog(
        t=np.concatenate([[0.0], t]),
        wheel_left=np.round(np.concatenate([[vl[0]], vl]) / q_v) * q_v,
        wheel_right=np.round(np.concatenate([[vr[0]], vr]) / q_v) * q_v,
        wz=np.concatenate([[0.0], wz + rng.normal(0, 0.01, n)]),   # gyro noise 0.01 rad/s
        current_left=np.round(np.concatenate([[il[0]], il + rng.normal(0, 0.3, n)]) / q_i) * q_i,
        current_right=np.round(np.concatenate([[ir[0]], ir + rng.normal(0, 0.3, n)]) / q_i) * q_i,
        name="synthetic", terrain="synthetic")


def _known(tau, dig=0.0):
    return husky().with_changes(**{"tyre.friction_coefficient": 0.3,
                                   "contact.lateral_friction_coefficient": 0.21,
                                   "tyre.rolling_resistance": 0.1, "contact.tread_lag": tau,
                                   "contact.dig_length": dig})


@pytest.mark.parametrize("tau", [0.0, 0.2])
def test_round_trip_fit_recovers_known_parameters_within_their_intervals(tau):
    """The fit of logs simulated from a known vehicle, without and with a tread lag τ (s);
    offered a dig-in of 0.5 m, the fit must leave it out (the truth has none)."""
    start = husky()  # anisotropic Coulomb, µx = µy = 0.5, f_r = 0.05, τ = 0: all wrong
    truth = _known(tau)
    log = _synthetic_log(truth, np.random.default_rng(1))
    fit = fit_logs(start, [log], window=6.0, max_windows=2, digs=(0.0, 0.5))
    assert fit.parameters["dig_length"].value == 0.0
    e = fit.parameters["tread_lag"]
    # τ within 0.02 s (a tenth of 0.2 s; at τ = 0 the same bound, so a lag fitted where there
    # is none fails). Not its 95 % interval: on this seed τ comes out 4 % low (0.192 s,
    # ± 0.003 s), a bias of the quantised wheel speeds (as µy/µx's, docs/logs.md) that the
    # interval does not cover
    assert abs(e.value - tau) < 0.02 and e.stderr < 0.02, e
    want = {"friction_coefficient": 0.3, "lateral_ratio": 0.7, "rolling_resistance": 0.1}
    for k, true in want.items():
        e = fit.parameters[k]
        lo, hi = e.ci95
        assert lo <= true <= hi, (k, e)
        # the interval must be informative, or the check above could not fail: 95 % CI
        # half-width within 25 % of the value (noise 0.01 rad/s, 0.3 A over ~60 ticks).
        # Over 20 seeds the intervals hold the truth 17-19 times in 20
        # (benchmarks/logs_round_trip.py): this seed is not a lucky one
        assert (hi - lo) / 2 < 0.25 * true, (k, e)


def test_round_trip_fit_finds_a_known_dig_in():
    """Logs simulated from a vehicle that digs in (L = 0.5 m, τ = 0.2 s; the synthetic run
    spins in place for 2 s): offered no dig-in or 0.5 m, the fit picks 0.5 m, and µy/µx comes
    back within 2 % of the truth, twice the bias of about 1 % that the wheel-speed
    quantisation gives it (docs/logs.md, section 3), which its interval does not cover (on
    this seed 0.692 ± 0.003 for 0.7)."""
    log = _synthetic_log(_known(0.2, 0.5), np.random.default_rng(1))
    fit = fit_logs(husky(), [log], window=6.0, max_windows=2, digs=(0.0, 0.5))
    assert fit.parameters["dig_length"].value == 0.5
    assert fit.parameters["lateral_ratio"].value == pytest.approx(0.7, rel=0.02)
    assert fit.parameters["tread_lag"].value == pytest.approx(0.2, abs=0.02)


def test_replay_windows_on_threads_are_a_loop_of_replays(monkeypatch):
    """replay_windows runs the windows on one thread per core (compiled backend): each is
    its own simulation, so the results must be the loop's to the bit, in order; a failing
    window raises, or with errors="return" stands in its place as the error."""
    from skidsteer.backends import SimulationError
    from skidsteer.logs import replay as replay_mod

    log = read_borealtc(DATA / "ICE" / "pro_06.csv")
    wins = windows(log, 3.0)
    assert len(wins) >= 3
    v = husky().with_changes(**{"contact.tread_lag": 0.2})
    got = replay_mod.replay_windows(v, wins)
    for w, r in zip(wins, got):
        want = replay_window(v, w)
        assert np.array_equal(r.wz, want.wz) and np.array_equal(r.tau_left, want.tau_left)
    real = replay_mod.replay_window

    def second_fails(vehicle, w, *a, **kw):
        if w.t[0] == wins[1].t[0]:
            raise SimulationError("solver stalled")
        return real(vehicle, w, *a, **kw)

    monkeypatch.setattr(replay_mod, "replay_window", second_fails)
    out = replay_mod.replay_windows(v, wins, errors="return")
    assert isinstance(out[1], SimulationError)
    assert all(np.array_equal(o.wz, g.wz) for i, (o, g) in enumerate(zip(out, got)) if i != 1)
    with pytest.raises(SimulationError, match="stalled"):
        replay_mod.replay_windows(v, wins)
    with pytest.raises(ss.ParameterError, match="errors = 'skip'"):
        replay_mod.replay_windows(v, wins, errors="skip")


def test_the_grid_count_runs_over_every_law_and_dig_length_at_once(monkeypatch):
    """``logs fit`` shows one count with time left over the whole grid (issue 26: it counted
    per grid): one total, every replay counted once, in order, ending at the total."""
    from skidsteer.logs import fit as fit_mod
    from skidsteer.logs import replay as replay_mod

    log = read_borealtc(DATA / "ICE" / "pro_04.csv")
    # the replays stubbed (what is counted, not what is simulated, is under test)
    stub = replay_mod.replay_window(husky(), windows(log, 6.0, 1)[0])
    monkeypatch.setattr(replay_mod, "replay_window", lambda *a, **kw: stub)
    calls = []
    laws, digs = fit_mod.LAWS[:2], (0.0, 0.5)
    total = fit_mod.grid_simulations([log], max_windows=1, lags=(0.0, 0.2), laws=laws,
                                     digs=digs)
    assert total == 1 * 2 * len(fit_mod.RHO_GRID) * len(laws) * len(digs)
    count = fit_mod.GridCount(lambda d, t, what: calls.append((d, t)), total)
    fit_mod.simulate_laws(husky(), [log], laws=laws, max_windows=1, lags=(0.0, 0.2),
                          digs=digs, count=count)
    assert {t for _, t in calls} == {total}
    assert [d for d, _ in calls] == list(range(1, total + 1))  # one window a grid point


def test_a_grid_point_that_cannot_be_simulated_is_held_at_the_lower_ratio(monkeypatch):
    """The grid's high µy/µx end can ask for more lateral friction than the model can be
    integrated at (a dug-in vehicle there stalls its solver). Such a window keeps its
    predictions at the next lower ratio, the fit says so in its notes, and the other windows
    are simulated as ever; a window that fails at the lowest ratio still raises."""
    from skidsteer.backends import SimulationError
    from skidsteer.logs import fit as fit_mod
    from skidsteer.logs import replay as replay_mod

    log = read_borealtc(DATA / "ICE" / "pro_04.csv")
    real = replay_mod.replay_window
    bad_start = windows(log, 6.0, 2)[1].t[0]

    def tipping(vehicle, w, *a, **kw):  # the second window fails above µy/µx = 2
        rho = vehicle.contact.lateral_friction_coefficient / vehicle.tyre.friction_coefficient
        if w.t[0] == bad_start and rho > 2.0:
            raise SimulationError("solver stalled at t = 0.0007 s of 6 s")
        return real(vehicle, w, *a, **kw)

    monkeypatch.setattr(replay_mod, "replay_window", tipping)
    s = fit_mod.simulate_grid(husky(), [log], max_windows=2, lags=(0.0,))
    rho = fit_mod.RHO_GRID
    first_bad = int(np.argmax(rho > 2.0))
    n0 = len(windows(log, 6.0, 2)[0]) - 1  # ticks of the first window
    g = s.grid_wz[0]
    # the failing window's ticks hold the last good ratio's values; the first window's move on
    np.testing.assert_array_equal(g[first_bad:, n0:], np.broadcast_to(g[first_bad - 1, n0:],
                                                                      g[first_bad:, n0:].shape))
    assert not np.allclose(g[first_bad, :n0], g[first_bad - 1, :n0])
    assert len(s.held) == len(rho) - first_bad
    assert f"held at µy/µx = {rho[first_bad - 1]:.3g}" in s.held[0]
    notes = fit_mod.fit_samples(husky(), s).notes
    assert sum(n.startswith("grid point not simulated: ") for n in notes) == len(s.held)

    def always(vehicle, w, *a, **kw):
        raise SimulationError("solver stalled")

    monkeypatch.setattr(replay_mod, "replay_window", always)
    with pytest.raises(SimulationError):
        fit_mod.simulate_grid(husky(), [log], max_windows=1, lags=(0.0,))


# ------------------------------------------------------------------------------------------
# CLI


def test_cli_fit_predict_crossval_on_the_shipped_sample(tmp_path, capsys):
    runs = [str(DATA / "ICE" / f"pro_{n}.csv") for n in ("04", "06")]
    out = tmp_path / "ice.toml"
    # one dig length, given, not the six of the default: the option's path at 1/6 of the time
    # (crossval below offers two, so that one is chosen)
    assert main(["logs", "fit", *runs, "-o", str(out), "--max-windows", "1",
                 "--dig-lengths", "0.5"]) == 0
    v = ss.load(out)
    assert v.tyre.friction_coefficient != husky().tyre.friction_coefficient
    assert v.contact.dig_length == 0.5
    # the vehicle file says where each value came from: the dig length was given, not
    # fitted nor kept from the start vehicle (the start Husky has none)
    text = out.read_text()
    assert "# dig_length = 0.5: given, not fitted" in text
    # fitted from the logs, not measured (issue 26)
    assert "# lateral_ratio = " in text and "fitted, 95% CI [" in text
    # and which yaw rate it uses: two runs are too few to judge a residual by
    assert "# yaw rate used: physics alone" in text and "(fewer than three runs)" in text
    assert (tmp_path / "ice.fit.json").is_file()
    js = tmp_path / "pred.json"
    csv_out = tmp_path / "pred.csv"
    assert main(["logs", "predict", str(out), runs[0], "-o", str(js),
                 "--plot", str(tmp_path / "p.png"), "--csv", str(csv_out),
                 "--mcap", str(tmp_path / "pred.mcap")]) == 0
    row = json.loads(js.read_text())["runs"][0]
    # every predictor, fitted by `logs fit` on the same runs, and the intervals
    assert set(row["yaw_rate_rmse"]) == set(PREDICTORS) | {"ci95"}
    assert set(row["heading_drift_5s_deg"]["ci95"]) == set(PREDICTORS)
    assert "current_rmse" in row and (tmp_path / "p.png").stat().st_size > 0
    # every tick 1 .. n-1 of the run, each predictor beside the logged signals
    log = read_borealtc(runs[0])
    table = np.genfromtxt(csv_out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert len(table) == len(log) - 1 == row["ticks"]
    np.testing.assert_array_equal(table["t_s"], log.t[1:])
    np.testing.assert_array_equal(table["gyro_wz_rad_per_s"], log.wz[1:])
    for k in PREDICTORS:
        assert f"{k}_wz_rad_per_s" in table.dtype.names and f"{k}_heading_rad" in table.dtype.names
    err = table["model_wz_rad_per_s"] - table["gyro_wz_rad_per_s"]
    assert np.sqrt(np.mean(err ** 2)) == pytest.approx(row["yaw_rate_rmse"]["model"], rel=1e-12)
    _check_prediction_mcap(tmp_path / "pred.mcap", log, table)
    cj = tmp_path / "cv.json"
    assert main(["logs", "crossval", str(DATA / "ICE"), "--max-windows", "1",
                 "--dig-lengths", "0,0.5", "-o", str(cj)]) == 0
    t = json.loads(cj.read_text())["terrains"][0]
    assert len(t["folds"]) == 3 and "constant_icr" in t["pooled"]
    for key in ("yaw_rate_rmse", "heading_drift_5s_deg"):
        assert set(t[key]["ci95"]) == set(t[key]["run_mean"]["ci95"]) == set(PREDICTORS)
    # the held-out runs are scored on every tick, whatever --max-windows the fit used
    assert t["ticks"] == sum(len(read_borealtc(DATA / "ICE" / f"pro_{n}.csv")) - 1
                             for n in ("04", "06", "07"))
    printed = capsys.readouterr().out
    # the targets table first, then the full table and the parameters, each with its ICE row
    assert printed.count("| ICE |") == 3
    assert printed.index("targets met") < printed.index("best kinematic (folds)")


def _check_prediction_mcap(path, log, table):
    """``logs predict --mcap``: per tick a transform per heading (the gyro's and each
    predictor's), each robot's yaw the CSV's integrated heading, the yaw rates as plots."""
    from mcap.reader import make_reader

    run = log.name
    with open(path, "rb") as f:
        msgs = [(s.name, c.topic, json.loads(m.data))
                for s, c, m in make_reader(f).iter_messages()]
    topics = {t: n for n, t, _ in msgs}
    assert topics == {f"/{run}/tf": "foxglove.FrameTransforms",
                      f"/{run}/footprint": "foxglove.SceneUpdate",
                      f"/{run}/yaw_rate": "skidsteer.YawRates",
                      f"/{run}/heading": "skidsteer.YawRates",
                      f"/{run}/wheels": "skidsteer.LoggedWheels"}
    tfs = [m for _, t, m in msgs if t == f"/{run}/tf"]
    assert len(tfs) == len(table)
    last = {tf["child_frame_id"]: tf for tf in tfs[-1]["transforms"]}
    assert set(last) == {f"{run}/{k}" for k in ("gyro", *PREDICTORS)}
    for k in ("gyro", *PREDICTORS):
        q = last[f"{run}/{k}"]["rotation"]
        yaw = 2 * math.atan2(q["z"], q["w"])  # a rotation about z only
        want = table[f"{k}_heading_rad"][-1]
        assert math.remainder(yaw - want, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    rates = [m for _, t, m in msgs if t == f"/{run}/yaw_rate"]
    np.testing.assert_allclose([r["model"] for r in rates], table["model_wz_rad_per_s"],
                               rtol=1e-12)
    footprints = [m for _, t, m in msgs if t == f"/{run}/footprint"]
    assert {e["frame_id"] for f in footprints for e in f["entities"]} == set(last)


def test_cli_bad_log_exits_2_and_writes_nothing(tmp_path, capsys):
    p = _pair(tmp_path, PRO_OK.replace("velR", "vR"))
    out = tmp_path / "v.toml"
    assert main(["logs", "fit", str(p), "-o", str(out)]) == 2
    assert "column 'velR' is missing" in capsys.readouterr().err
    assert not out.exists()
    # zero windows a run is refused before anything runs, in the CLI and the library
    assert main(["logs", "fit", str(p), "-o", str(out), "--max-windows", "0"]) == 2
    assert "--max-windows: '0': a whole number of windows per run" in capsys.readouterr().err
    with pytest.raises(ss.ParameterError, match=r"max_windows = 0: must be a whole number"):
        windows(read_borealtc(DATA / "ICE" / "pro_04.csv"), 6.0, 0)
    assert len(windows(read_borealtc(DATA / "ICE" / "pro_04.csv"), 6.0, np.int64(1))) == 1
    # a run that does not exist is named as such (not as a run without its IMU file)
    gone = tmp_path / "pro_09.csv"
    assert main(["logs", "fit", str(gone), "-o", str(out)]) == 2
    assert f"{gone}: file not found" in capsys.readouterr().err
    (tmp_path / "pro_08.csv").write_text(PRO_OK)  # its imu_08.csv is missing
    assert main(["logs", "fit", str(tmp_path / "pro_08.csv"), "-o", str(out)]) == 2
    assert "its IMU file 'imu_08.csv' is not beside it" in capsys.readouterr().err
    assert not out.exists()
