"""Why MuJoCo's steady skid turns yaw 1-2 % faster than ``slip``'s: its friction direction
(docs/notes/2026-12-24-mujoco-hop.md, its paragraph "Later the same day").

Wheel speeds prescribed (v_L = 0.3 m/s, v_R = ratio · v_L), 4 s from rest, then every 1 ms
step of the next 0.5 s: each wheel's contact force F (``mj_contactForce``) against the
wheel's material velocity at the contact point v (``mj_jac``) and against MuJoCo's
constraint residual ``J q̈ − a_ref`` of the contact's two friction rows (MuJoCo documentation,
Computation, "Soft contact model": the elliptic-cone force is set against that residual,
``a_ref = −b J q̇`` on the friction rows, ``b = 2/(d_max τ)``). Angles in degrees,
load-weighted means, positive counter-clockwise from −v (seen from above).

Then the steady-turn balance of the friction circle (own derivation: body frame, CG origin,
``m (−ω vy, ω vx) = Σ Fᵢ``, ``Σ (xᵢ Fyᵢ − yᵢ Fxᵢ) = 0``, ``Fᵢ = −µ Nᵢ vᵢ/|vᵢ|`` with
``vᵢ = (vx − ω yᵢ − uᵢ, vy + ω xᵢ)``; rolling resistance is a wheel moment, taken by the
prescribed speed in both models, so it does not enter) solved with MuJoCo's own mean loads,
once as Coulomb and once with each force turned by MuJoCo's measured angle.

Last, the same with the friction rows' time constant at 2 ms, two time steps, the stiffest
MuJoCo allows (explicit contact pairs with ``solreffriction``, MJCF reference ``contact/pair``;
the export's contacts use the normal rows' 20 ms for both): ``b`` ten times larger turns the
force towards −v, and the share of milliseconds in which each wheel carries under 1 N (the
hop, docs/mujoco.md "The drive in the loop") and the torque-driven ``curve``'s final heading
beside ``slip``'s. About 20 s.

    PYTHONPATH=src python benchmarks/mujoco_friction_direction.py
"""

import math

import mujoco
import numpy as np
from scipy.optimize import fsolve

import skidsteer as ss
import skidsteer.backends.mujoco as backend
from skidsteer.physics.terrain import FLAT
from skidsteer.progress import Steps
from skidsteer.scenarios import InitialState
from skidsteer.views import export
from skidsteer.views.export import ContactSettings
from skidsteer.workflows.compare import like_mujoco

SETTLE, WINDOW = 4.0, 0.5  # s: run-up to the steady turn, then the measured window
STIFF_FRICTION = 2e-3  # s: friction rows' time constant of the last rows (two 1 ms steps)


def stiff_friction_mjcf(vehicle, terrain=FLAT, *, friction_tau=STIFF_FRICTION, **kw):
    """The export's MJCF with wheel-ground contact pairs whose friction rows have the time
    constant ``friction_tau`` (s; default :data:`STIFF_FRICTION`; the normal rows keep
    ``solref``)."""
    xml = export.to_mjcf(vehicle, terrain, **kw)
    s = kw.get("settings") or ContactSettings()
    mu = vehicle.tyre.friction_coefficient
    pairs = "\n".join(
        f'    <pair geom1="ground" geom2="{n}_contact" condim="3" friction="{mu} {mu} 0 0 0" '
        f'solref="{s.solref[0]} {s.solref[1]}" solimp="{" ".join(map(str, s.solimp))}" '
        f'solreffriction="{friction_tau} 1"/>' for n in export.WHEEL_NAMES)
    xml = xml.replace('contype="1" conaffinity="2"', 'contype="0" conaffinity="0"')
    return xml.replace("  </worldbody>", f"  </worldbody>\n  <contact>\n{pairs}\n  </contact>")


def _angle(p, q):
    """Angle from 2-vector p to q, degrees, counter-clockwise positive."""
    return math.degrees(math.atan2(p[0] * q[1] - p[1] * q[0], p @ q))


def mujoco_turn(vehicle, ratio):
    """MuJoCo's mean yaw rate (rad/s) over the window, and per wheel the mean load (N), the
    angle of F from −v, the angle of F from −(J q̈ − a_ref) (degrees), the share of the
    window's steps with a load under 1 N (no contact counts as 0 N) and the mean contact
    point in chassis axes from the assembly's CG (m)."""
    inputs = ss.PrescribedSpeed.constant(0.3, 0.3 * ratio)
    s = ContactSettings()
    rows, wz, light = [[] for _ in range(4)], [], np.zeros(4)
    f6, vel6 = np.zeros(6), np.zeros(6)
    with backend._captured_warnings(mujoco) as messages:
        st = backend._Stepper(mujoco, messages, vehicle, FLAT, "speed", "motor", s,
                              InitialState(), 10)
        m, d = st.model, st.data
        start = round(SETTLE / s.timestep)
        st.advance(inputs, start)
        for k in range(1, round(WINDOW / s.timestep) + 1):
            st.advance(inputs, start + k)  # ends with mj_forward at the new state
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, st.chassis, vel6, 0)
            wz.append(vel6[2])
            light += st._contact_loads() < 1.0
            jac = d.efc_J.reshape(d.nefc, m.nv)
            vel, residual = jac @ d.qvel, jac @ d.qacc - d.efc_aref
            rot, cg = d.xmat[st.chassis].reshape(3, 3), d.subtree_com[st.chassis]
            for c in range(d.ncon):
                con = d.contact[c]
                i = st.wheel_geom.get(con.geom1, st.wheel_geom.get(con.geom2))
                a = con.efc_address
                mujoco.mj_contactForce(m, d, c, f6)
                f = d.efc_force[a + 1:a + 3]
                rows[i].append((f6[0], _angle(-vel[a + 1:a + 3], f),
                                _angle(-residual[a + 1:a + 3], f), *(rot.T @ (con.pos - cg))))
    per = [np.array(r) for r in rows]
    return (float(np.mean(wz)), [float(r[:, 0].mean()) for r in per],
            [float(np.average(r[:, 1], weights=r[:, 0])) for r in per],
            [float(np.average(r[:, 2], weights=r[:, 0])) for r in per],
            light / round(WINDOW / s.timestep), [r[:, 3:6].mean(axis=0) for r in per])


def coulomb_turn(vehicle, u_left, u_right, loads, turn_deg=(0.0, 0.0, 0.0, 0.0)):
    """Steady yaw rate (rad/s) of the friction-circle balance (module docstring) with the
    given wheel loads (N, wheels 1-4) and each force turned by ``turn_deg``."""
    p = np.array(vehicle.wheel_positions())
    mu, mass = vehicle.tyre.friction_coefficient, vehicle.mass.mass
    u = np.array([u_left, u_right, u_left, u_right])
    c, s = np.cos(np.radians(turn_deg)), np.sin(np.radians(turn_deg))
    n = np.asarray(loads)

    def residual(x):
        vx, vy, wz = x
        v = np.column_stack([vx - wz * p[:, 1] - u, vy + wz * p[:, 0]])
        f = -mu * n[:, None] * v / np.linalg.norm(v, axis=1, keepdims=True)
        f = np.column_stack([c * f[:, 0] - s * f[:, 1], s * f[:, 0] + c * f[:, 1]])
        return [f[:, 0].sum() + mass * wz * vy, f[:, 1].sum() - mass * wz * vx,
                (p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]).sum()]

    guess = [(u_left + u_right) / 2, 0.0, 0.7 * (u_right - u_left) / vehicle.geometry.track]
    x, _, ok, msg = fsolve(residual, guess, xtol=1e-12, full_output=True)
    if ok != 1:
        raise RuntimeError(f"steady balance did not converge: {msg}")
    return float(x[2])


def table(v, ratios):
    """Print the rows of :func:`mujoco_turn` beside ``slip`` and the steady balances; returns
    each ratio's mean contact points."""
    points = []
    print("| v_R/v_L | slip | MuJoCo | Coulomb, MuJoCo's loads | same, forces turned by "
          "MuJoCo's angles | angle F from -v, wheels 1-4 (deg) | from -(Jq''-aref) "
          "| ms under 1 N, wheels 1-4 |")
    print("|---|---|---|---|---|---|---|---|")
    for ratio in ratios:
        slip = ss.simulate(v, inputs=ss.PrescribedSpeed.constant(0.3, 0.3 * ratio),
                           duration=SETTLE + WINDOW, model="slip")
        wz_slip = float(slip.velocity[slip.t > SETTLE, 2].mean())
        wz, loads, turn, res, light, where = mujoco_turn(v, ratio)
        points.append(where)
        plain = coulomb_turn(v, 0.3, 0.3 * ratio, loads)
        turned = coulomb_turn(v, 0.3, 0.3 * ratio, loads, turn)
        print(f"| {ratio:g} | {wz_slip:.4f} | {wz:.4f} | {plain:.4f} | {turned:.4f} | "
              + " ".join(f"{x:+.2f}" for x in turn) + " | "
              + " ".join(f"{x:+.2f}" for x in res) + " | "
              + " ".join(f"{100 * x:.0f} %" for x in light) + " |", flush=True)
    return points


def main():
    v = like_mujoco(ss.pioneer3at())
    ratios = (0.0, 0.5, 3.0)
    with Steps("MuJoCo runs") as steps:
        steps(0, 4, "steady turns, as exported")
        print("As exported (friction rows 20 ms, as the normal rows):")
        points = table(v, ratios)
        print("\ncontact points, v_R/v_L = 0, chassis axes from the CG (mm): " + "; ".join(
            " ".join(f"{1e3 * c:+.2f}" for c in p) for p in points[0]) + "; the vehicle's "
            "wheels: " + "; ".join(f"{1e3 * x:+.2f} {1e3 * y:+.2f}" for x, y in
                                   v.wheel_positions()) + f", {-1e3 * v.geometry.cg_height:.2f}")
        steps(1, 4, "Izz x1.5")
        heavy = v.with_changes(**{"mass.izz": 1.5 * v.mass.izz})
        print(f"\nratio 0, MuJoCo yaw rate with Izz x1.5: {mujoco_turn(heavy, 0.0)[0]:.4f} "
              "rad/s (a Coulomb steady turn does not depend on Izz)\n")
        curve = {"slip": ss.simulate(v, "curve", model="slip").heading[-1],
                 "as exported": backend.simulate_mujoco(v, "curve").heading[-1]}
        steps(2, 4, "steady turns, stiff friction rows")
        backend.to_mjcf = stiff_friction_mjcf
        try:
            print(f"Friction rows {1e3 * STIFF_FRICTION:g} ms (contact pairs, solreffriction):")
            table(v, ratios)
            steps(3, 4, "curve, stiff friction rows")
            curve["friction rows 2 ms"] = backend.simulate_mujoco(v, "curve").heading[-1]
        finally:
            backend.to_mjcf = export.to_mjcf
        print("\ncurve, final heading (rad): " + ", ".join(f"{k} {h:.3f}"
                                                          for k, h in curve.items()))
        steps(4, 4, "done")


if __name__ == "__main__":
    main()
