"""body3d against MuJoCo on 3-D ground, with MuJoCo's sensitivity band (skidsteer.workflows.compare):
the Pioneer 3-AT under its PI loop at 0.3 m/s over a 2 cm ledge and over random bumps
(RMS 1 cm, wavelength 0.6 m, seed 1), 2 s each. docs/terrain.md's table is its output.

    PYTHONPATH=src python benchmarks/compare_terrain.py
"""

import skidsteer as ss
from skidsteer.physics.terrain import Bumps, Step
from skidsteer.workflows.compare import compare, sensitivity_band

SCENARIOS = [
    ss.scenarios.Scenario("ledge-2cm", "a 2 cm ledge at 0.3 m/s",
                          ss.SpeedCommand.constant(0.3, 0.3), 2.0,
                          terrain=Step(0.02, distance=0.3)),
    ss.scenarios.Scenario("bumps-1cm", "random bumps, RMS 1 cm, at 0.3 m/s",
                          ss.SpeedCommand.constant(0.3, 0.3), 2.0,
                          terrain=Bumps.random(0.01, 0.6, seed=1)),
]


def main():
    v = ss.pioneer3at()
    print("| scenario | quantity | body3d | MuJoCo | MuJoCo band |")
    print("|---|---|---|---|---|")
    for sc in SCENARIOS:
        res = compare(v, sc, model="body3d")
        band = sensitivity_band(v, sc)
        a, m = res.analytic, res.mujoco
        rows = {"distance (m)": (a.distance(), m.distance(), "distance"),
                "final z (m)": (a.pose[-1, 2], m.pose[-1, 2], "final_z"),
                "max abs pitch (rad)": (abs(a.pose[:, 4]).max(), abs(m.pose[:, 4]).max(),
                                        "max_abs_pitch")}
        for q, (va, vm, key) in rows.items():
            lo, hi = band.band(key)
            inside = "inside" if lo <= va <= hi else "outside"
            print(f"| {sc.name} | {q} | {va:.4f} | {vm:.4f} | {lo:.4f} – {hi:.4f} ({inside}) |",
                  flush=True)


if __name__ == "__main__":
    main()
