"""MuJoCo's PI-driven skid turn on rigid wheels and on tyres of several deflections: χ and how
often a wheel leaves the ground (docs/mujoco.md, "The drive in the loop").

One side driven at 0.3 m/s by the PI loop, the other commanded to stop, 4 s; χ = ψ̇ t /
(v_R − v_L) over t ≥ 2 s, and the share of those milliseconds in which each wheel carries
less than 1 N (every MuJoCo step's contact loads). Rows: the export as it is (the tyre joints,
2 mm), rigid wheels (the tyre joints removed), tyres of other deflections (as a
``[suspension]`` of the tyre's stiffness, damping ratio 0.3, travel never reached), the
wheels' rotating inertia ×10, the wheel speeds prescribed, and `slip` (friction circle) for
reference. About 20 s on the shared machine.

    PYTHONPATH=src python benchmarks/mujoco_hop.py
"""

import dataclasses

import numpy as np

import skidsteer as ss
import skidsteer.backends.mujoco as backend
from skidsteer.physics.loads import tyre_spring
from skidsteer.progress import Steps
from skidsteer.vehicle import Suspension
from skidsteer.views import export

STEADY = 2.0  # s: χ and the hop share over t >= STEADY of a 4 s run


def chi_of(tr, vehicle):
    """χ = ψ̇ t / (v_R − v_L) of a run of the one-side turn (v_R − v_L = −0.3 m/s), ψ̇ the
    mean yaw rate over t ≥ :data:`STEADY`."""
    return float(tr.velocity[tr.t >= STEADY, 2].mean()) * vehicle.geometry.track / -0.3


def recorded(vehicle, rigid=False, **kw):
    """``(trajectory, loads)`` of one :func:`simulate_mujoco` run (``kw`` its arguments):
    ``loads`` (steps, 4) every MuJoCo step's contact normal forces, N. ``rigid`` removes the
    tyre joints."""
    loads, contact_loads, slides = [], backend._Stepper._contact_loads, export.suspension_slides

    def record(self, elastic=False):
        out = contact_loads(self, elastic)
        if not elastic:
            loads.append(out.copy())
        return out

    backend._Stepper._contact_loads = record
    if rigid:
        export.suspension_slides = lambda v, m: [""] * 4
    try:
        tr = backend.simulate_mujoco(vehicle, **kw)
    finally:
        backend._Stepper._contact_loads, export.suspension_slides = contact_loads, slides
    return tr, np.array(loads)


def measure(vehicle, inputs, rigid=False):
    """(χ, per-wheel share of steady milliseconds under 1 N) of one MuJoCo run."""
    tr, loads = recorded(vehicle, rigid, inputs=inputs, duration=2 * STEADY)
    steady = loads[-round(STEADY / tr.settings["dt"]):]
    return chi_of(tr, vehicle), (steady < 1.0).mean(axis=0)


def main():
    v = ss.pioneer3at()
    pi, prescribed = ss.SpeedCommand.constant(0.3, 0.0), ss.PrescribedSpeed.constant(0.3, 0.0)
    heavy = v.with_changes(**{"motor.side_inertia": 10 * v.motor.side_inertia})

    def tyre(deflection):
        k, c = tyre_spring(v.mass.mass, deflection)
        return dataclasses.replace(v, suspension=Suspension(k, c, 0.05))

    rows = [("tyre joints (2 mm), as exported", v, pi, False),
            ("rigid wheels", v, pi, True),
            *((f"tyre {1e3 * d:g} mm", tyre(d), pi, False) for d in (4e-3, 1e-3, 5e-4, 2.5e-4,
                                                                     1e-4)),
            ("tyre joints, 10 J", heavy, pi, False), ("rigid wheels, 10 J", heavy, pi, True),
            ("tyre joints, speeds prescribed", v, prescribed, False),
            ("rigid wheels, speeds prescribed", v, prescribed, True)]
    slip = ss.simulate(v.with_changes(**{"contact.law": "friction-circle"}), inputs=pi,
                       duration=2 * STEADY, model="slip")
    chi_slip = chi_of(slip, v)
    print(f"slip (friction circle): chi {chi_slip:.3f}")
    print("| MuJoCo run | chi | share of ms under 1 N, wheels 1-4 |")
    print("|---|---|---|")
    with Steps("PI turns") as steps:
        for i, (label, vehicle, inputs, rigid) in enumerate(rows):
            steps(i, len(rows), label)
            chi, low = measure(vehicle, inputs, rigid)
            print(f"| {label} | {chi:.3f} | {' '.join(f'{100 * x:.0f} %' for x in low)} |",
                  flush=True)
        steps(len(rows), len(rows), "done")


if __name__ == "__main__":
    main()
