"""The largest ledge MuJoCo's Pioneer 3-AT climbs under its PI wheel-speed loop, at a crawl
(0.1 m/s) and at 0.5 m/s: bisection to 2.5 mm (skidsteer.workflows.compare.largest_sill), each run a
full MuJoCo simulation (about 20-40 s each on the shared 2-core machine). docs/terrain.md's
table is its output.

    PYTHONPATH=src python benchmarks/sill_mujoco.py
"""

import numpy as np

import skidsteer as ss
from skidsteer.progress import Steps
from skidsteer.workflows.compare import largest_sill, sill_run


def main():
    v = ss.pioneer3at()
    r = v.geometry.wheel_radius
    for speed in (0.1, 0.5):
        with Steps(f"sill at {speed} m/s") as steps:
            yes, no = largest_sill(v, speed, 0.01, 0.0975, progress=steps)
        _, tr = sill_run(v, no, speed)
        tau = max(np.abs(tr.outputs["tau_left"]).max(), np.abs(tr.outputs["tau_right"]).max())
        print(f"| {speed:g} m/s | {100 * yes:.2f} cm ({yes / r:.2f} r) | {100 * no:.2f} cm "
              f"({no / r:.2f} r) | largest side torque on the failed climb "
              f"{tau:.2f} N*m (limit {v.drive.max_side_torque:g}) |", flush=True)


if __name__ == "__main__":
    main()
