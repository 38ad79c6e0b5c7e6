"""How long reading a 10-minute drive log takes (issue 11: "well under a second").

Writes synthetic logs of ``--minutes`` minutes into a temporary folder and times each reader,
best of ``--repeat`` (a fresh read every time, the OS file cache warm):

``borealtc``
    a ``pro_NN.csv`` at 6.5 Hz (time, currents, rim speeds) and its ``imu_NN.csv`` at 100 Hz
    (time, three rates, three accelerations), the dataset's own layout and number format;
``csv``
    one generic 100 Hz CSV (time in ms, wheel speeds in rad/s, gyro in deg/s, currents) read
    through a TOML column map, every channel resampled onto a 0.01 s clock;
``bag``
    (with ``rosbags``) a ROS 2 bag (MCAP storage) of the same 100 Hz JointState and Imu
    messages: the reader streams it message by message (``bag, rosbags iter.``: the same
    bag with its messages iterated by ``rosbags`` instead of :mod:`skidsteer.logs.mcap`).

::

    PYTHONPATH=src python benchmarks/bench_logs_read.py [--minutes 10] [--repeat 5] [--json out.json]

Prints one line per reader: rows (or messages) read, file size and the best wall time.
Not part of the unit tests (timings are measured here, never asserted in tests).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from skidsteer.logs import readers
from skidsteer.logs.readers import read_bag, read_borealtc, read_csv

MAP = """
wheel_radius = 0.1651
dt = 0.01
[columns]
time = { column = "stamp_ms", unit = "ms" }
wheel_left = { column = "wl", unit = "rad/s" }
wheel_right = { column = "wr", unit = "rad/s" }
wz = { column = "gz", unit = "deg/s" }
current_left = { column = "il", unit = "A" }
current_right = { column = "ir", unit = "A" }
"""


def _signals(t, rng):
    vl = 0.4 + 0.3 * np.sin(0.21 * t)
    vr = 0.4 + 0.3 * np.sin(0.17 * t + 1.0)
    wz = 0.65 * (vr - vl) / 0.57 + rng.normal(0, 0.01, t.size)
    return vl, vr, wz


def write_borealtc(folder: Path, minutes: float, rng) -> list[Path]:
    t = np.arange(0, 60 * minutes, 1 / 6.5)
    vl, vr, _ = _signals(t, rng)
    q = 0.0157
    pro = np.column_stack([t, 5 + rng.normal(0, 1, t.size), 5 + rng.normal(0, 1, t.size),
                           np.round(vl / q) * q, np.round(vr / q) * q])
    ti = np.arange(0, 60 * minutes, 0.01)
    _, _, wz = _signals(ti, rng)
    imu = np.column_stack([ti, rng.normal(0, 0.01, ti.size), rng.normal(0, 0.01, ti.size), wz,
                           rng.normal(0, 0.1, ti.size), rng.normal(0, 0.1, ti.size),
                           9.81 + rng.normal(0, 0.1, ti.size)])
    folder.mkdir(parents=True, exist_ok=True)
    p, i = folder / "pro_00.csv", folder / "imu_00.csv"
    np.savetxt(p, pro, delimiter=",", header="time,curL,curR,velL,velR", comments="",
               fmt="%.9g")
    np.savetxt(i, imu, delimiter=",", header="time,wx,wy,wz,ax,ay,az", comments="", fmt="%.9g")
    return [p, i]


def write_csv(folder: Path, minutes: float, rng) -> tuple[Path, Path]:
    t = np.arange(0, 60 * minutes, 0.01)
    vl, vr, wz = _signals(t, rng)
    table = np.column_stack([1000 * t, vl / 0.1651, vr / 0.1651, np.degrees(wz),
                             5 + rng.normal(0, 1, t.size), 5 + rng.normal(0, 1, t.size)])
    p, m = folder / "run.csv", folder / "map.toml"
    np.savetxt(p, table, delimiter=",", header="stamp_ms,wl,wr,gz,il,ir", comments="",
               fmt="%.9g")
    m.write_text(MAP)
    return p, m


def write_bag(folder: Path, minutes: float, rng) -> Path | None:
    try:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        return None
    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    js_t, imu_t = "sensor_msgs/msg/JointState", "sensor_msgs/msg/Imu"
    vec, quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    t = np.arange(0, 60 * minutes, 0.01)
    vl, vr, wz = _signals(t, rng)
    path = folder / "run_bag"
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        cj = w.add_connection("/joint_states", js_t, typestore=store)
        ci = w.add_connection("/imu", imu_t, typestore=store)
        for k in range(t.size):
            ns = 10**9 + round(float(t[k]) * 1e9)
            hd = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                frame_id="base")
            js = T[js_t](header=hd, name=["l", "r"], position=np.zeros(2),
                         velocity=np.array([vl[k], vr[k]]) / 0.1651, effort=np.zeros(0))
            imu = T[imu_t](header=hd, orientation=quat(x=0, y=0, z=0, w=1),
                           orientation_covariance=np.zeros(9),
                           angular_velocity=vec(x=0, y=0, z=float(wz[k])),
                           angular_velocity_covariance=np.zeros(9),
                           linear_acceleration=vec(x=0, y=0, z=9.81),
                           linear_acceleration_covariance=np.zeros(9))
            w.write(cj, ns, store.serialize_cdr(js, js_t))
            w.write(ci, ns + 1000, store.serialize_cdr(imu, imu_t))
    return path


def best(fn, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def size(p: Path) -> int:
    return sum(f.stat().st_size for f in p.rglob("*")) if p.is_dir() else p.stat().st_size


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-bag", action="store_true", help="skip the bag (slow to write)")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        pro, imu = write_borealtc(d / "T", args.minutes, rng)
        log = read_borealtc(pro)
        rows.append({"reader": "borealtc", "rows": sum(1 for _ in imu.open()) - 1
                     + sum(1 for _ in pro.open()) - 1, "bytes": size(pro) + size(imu),
                     "ticks": len(log), "best_s": best(lambda: read_borealtc(pro), args.repeat)})
        p, m = write_csv(d, args.minutes, rng)
        log = read_csv(p, m)
        rows.append({"reader": "csv", "rows": sum(1 for _ in p.open()) - 1, "bytes": size(p),
                     "ticks": len(log), "best_s": best(lambda: read_csv(p, m), args.repeat)})
        bag = None if args.no_bag else write_bag(d, args.minutes, rng)
        if bag is not None:
            mp = {"wheel_radius": 0.1651, "dt": 0.01,
                  "topics": {"joint_states": "/joint_states", "imu": "/imu"},
                  "joints": {"left": ["l"], "right": ["r"]}}
            log = read_bag(bag, mp)
            rows.append({"reader": "bag (ROS 2, MCAP)", "rows": 2 * len(log), "bytes": size(bag),
                         "ticks": len(log),
                         "best_s": best(lambda: read_bag(bag, mp), max(1, args.repeat // 2))})
            # the same bag with the messages iterated by rosbags instead of skidsteer.logs.mcap
            files = readers.mcap_files
            readers.mcap_files = lambda *a: []
            try:
                rows.append({**rows[-1], "reader": "bag, rosbags iter.", "best_s": best(
                    lambda: read_bag(bag, mp), max(1, args.repeat // 2))})
            finally:
                readers.mcap_files = files
    for r in rows:
        print(f"{r['reader']:18s} {r['rows']:8d} rows/messages  {r['bytes'] / 1e6:6.1f} MB  "
              f"-> {r['ticks']} ticks  best {r['best_s'] * 1e3:8.1f} ms", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps({"minutes": args.minutes, "rows": rows},
                                              indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
