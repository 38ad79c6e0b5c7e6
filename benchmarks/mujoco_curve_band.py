"""Every MuJoCo setting tried to bring ``compare curve --model slip`` inside MuJoCo's own band
(docs/notes/2026-12-24-mujoco-curve-band.md; docs/mujoco.md, "The drive in the loop").

Each row reruns, at one changed setting, the torque-driven ``curve`` (5 s: final heading,
path length, distance) and the PI skid turn of ``benchmarks/mujoco_hop.py`` (χ over
t = 2–4 s), and gives each run's largest share, over the wheels, of MuJoCo steps in which a
wheel carries under 1 N (the whole curve; the PI turn's last 2 s). ``slip`` with the friction
circle, the documented sensitivity band (``compare.sensitivity_band``) and the same band
around RK4 head the table.

Rows: the export as it is; the noslip post-solver off and at 100 iterations to tolerance 0;
impratio 1, 100, 1000; the Newton solver to tolerance 1e-12 in up to 1000 iterations, PGS, CG;
the time step /2 and /4; RK4 (1 ms and 0.25 ms) and MuJoCo's discrete integrator; the normal
rows' damping ratio 2 and a harder impedance (solimp 0.99, 0.999); the pyramidal cone; the
friction rows' own time constant (explicit contact pairs with ``solreffriction``, MJCF
reference ``contact/pair``; the export's rows share the normal rows' 20 ms) at 40, 10, 5 and
2 ms, and 2 ms at a quarter of the time step and with the discrete integrator. About 3 min.

    PYTHONPATH=src python benchmarks/mujoco_curve_band.py
"""

import dataclasses

import numpy as np
from mujoco_friction_direction import stiff_friction_mjcf
from mujoco_hop import STEADY, chi_of, recorded

import skidsteer as ss
import skidsteer.backends.mujoco as backend
from skidsteer.physics.terrain import FLAT
from skidsteer.progress import Steps
from skidsteer.views import export
from skidsteer.views.export import ContactSettings
from skidsteer.workflows.compare import like_mujoco, sensitivity_band

DOC = ContactSettings()


def _with(**changes):
    return dataclasses.replace(DOC, **changes)


ROWS = (  # (label, contact settings, friction rows' time constant s or None, <option> extras)
    ("as exported", DOC, None, ""),
    ("noslip off", _with(noslip_iterations=0), None, ""),
    ("noslip 100 iterations, tolerance 0", _with(noslip_iterations=100), None,
     'noslip_tolerance="0"'),
    ("impratio 1", _with(impratio=1.0), None, ""),
    ("impratio 100", _with(impratio=100.0), None, ""),
    ("impratio 1000", _with(impratio=1000.0), None, ""),
    ("Newton, tolerance 1e-12, 1000 iterations", DOC, None,
     'tolerance="1e-12" iterations="1000"'),
    ("PGS, 1000 iterations", DOC, None, 'solver="PGS" iterations="1000"'),
    ("CG", DOC, None, 'solver="CG"'),
    ("time step /2", _with(timestep=DOC.timestep / 2), None, ""),
    ("time step /4", _with(timestep=DOC.timestep / 4), None, ""),
    ("RK4", _with(integrator="RK4"), None, ""),
    ("RK4, time step /4", _with(integrator="RK4", timestep=DOC.timestep / 4), None, ""),
    ("discrete integrator", _with(integrator="discrete"), None, ""),
    ("normal rows' damping ratio 2", _with(solref=(DOC.solref[0], 2.0)), None, ""),
    ("solimp (0.99, 0.999, 1 mm)", _with(solimp=(0.99, 0.999, 0.001)), None, ""),
    ("pyramidal cone", _with(cone="pyramidal"), None, ""),
    ("friction rows 40 ms", DOC, 0.04, ""),
    ("friction rows 10 ms", DOC, 0.01, ""),
    ("friction rows 5 ms", DOC, 0.005, ""),
    ("friction rows 2 ms", DOC, 0.002, ""),
    ("friction rows 2 ms, time step /4", _with(timestep=DOC.timestep / 4), 0.002, ""),
    ("friction rows 2 ms, discrete integrator", _with(integrator="discrete"), 0.002, ""),
)


def mjcf_with(friction_tau, option):
    """:func:`export.to_mjcf` with the friction rows' time constant ``friction_tau`` (s; None:
    the export's) and ``option`` added to MJCF ``<option>``."""
    def to_mjcf(vehicle, terrain=FLAT, **kw):
        xml = (export.to_mjcf(vehicle, terrain, **kw) if friction_tau is None else
               stiff_friction_mjcf(vehicle, terrain, friction_tau=friction_tau, **kw))
        return xml.replace("<option ", f"<option {option} ", 1) if option else xml
    return to_mjcf


def row(vehicle, settings, friction_tau, option):
    """(heading rad, path length m, distance m, largest share under 1 N on the curve, χ,
    largest share under 1 N in the PI turn's steady part) at one setting."""
    backend.to_mjcf = mjcf_with(friction_tau, option)
    try:
        curve, loads = recorded(vehicle, scenario="curve", contact=settings)
        pi, pi_loads = recorded(vehicle, inputs=ss.SpeedCommand.constant(0.3, 0.0),
                                duration=2 * STEADY, contact=settings)
    finally:
        backend.to_mjcf = export.to_mjcf
    chi = chi_of(pi, vehicle)
    steady = pi_loads[-round(STEADY / settings.timestep):]
    return (float(curve.heading[-1]), curve.path_length(), curve.distance(),
            float((loads < 1.0).mean(axis=0).max()), chi,
            float((steady < 1.0).mean(axis=0).max()), steady)


def events(loads, dt):
    """Of the wheel that is most often under 1 N in ``loads`` ((steps, 4), N, steps ``dt``
    s apart): the longest such event (steps) and the mean time between their starts (s)."""
    low = loads[:, int(np.argmax((loads < 1.0).mean(axis=0)))] < 1.0
    edges = np.diff(np.r_[0, low.astype(int), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return int((ends - starts).max()), float(np.diff(starts).mean() * dt)


def main():
    vehicle = like_mujoco(ss.pioneer3at())
    with Steps("MuJoCo settings") as steps:
        steps(0, len(ROWS) + 1, "slip and the documented band")
        slip = ss.simulate(vehicle, "curve", model="slip")
        pi = ss.simulate(vehicle, inputs=ss.SpeedCommand.constant(0.3, 0.0),
                         duration=2 * STEADY, model="slip")
        chi = chi_of(pi, vehicle)
        band = sensitivity_band(vehicle, "curve", drive="motor")
        rk4 = sensitivity_band(vehicle, "curve", drive="motor", base=_with(integrator="RK4"))
        print(f"slip (friction circle): heading {slip.heading[-1]:.3f} rad, path "
              f"{slip.path_length():.4f} m, distance {slip.distance():.4f} m, PI turn chi "
              f"{chi:.3f}")
        print("MuJoCo's documented band: heading {:.3f}-{:.3f} rad, path {:.4f}-{:.4f} m, "
              "distance {:.4f}-{:.4f} m".format(*band.band("final_heading"),
                                                 *band.band("path_length"),
                                                 *band.band("distance")))
        print("the same band around RK4: heading {:.3f}-{:.3f} rad, path {:.4f}-{:.4f} m".format(
            *rk4.band("final_heading"), *rk4.band("path_length")))
        print("| MuJoCo setting | curve heading (rad) | path (m) | distance (m) | steps under "
              "1 N, curve | PI turn chi | steps under 1 N, PI turn |")
        print("|---|---|---|---|---|---|---|")
        for i, (label, settings, friction_tau, option) in enumerate(ROWS):
            steps(i + 1, len(ROWS) + 1, label)
            h, p, d, hop, c, hop_pi, steady = row(vehicle, settings, friction_tau, option)
            print(f"| {label} | {h:.3f} | {p:.4f} | {d:.4f} | {100 * hop:.0f} % | {c:.3f} | "
                  f"{100 * hop_pi:.0f} % |", flush=True)
            if i == 0:
                longest, apart = events(steady, settings.timestep)
        print(f"as exported, PI turn: the wheel most often under 1 N is so for at most "
              f"{longest} step(s) at a time, {1e3 * apart:.0f} ms apart on average")
        steps(len(ROWS) + 1, len(ROWS) + 1, "done")


if __name__ == "__main__":
    main()
