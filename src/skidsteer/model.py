"""The corrected Coulomb skid-steer model (thesis chapter 3, corrected): a pure ``f(t, x, u, p)``.

State (named, :data:`STATE_NAMES`), frames REP-103:

======== ====== ==========================================================================
name     unit   meaning
======== ====== ==========================================================================
x, y     m      CG position in the terrain plane frame P (:mod:`skidsteer.terrain`)
yaw      rad    heading ψ about the plane normal, from plane x (counter-clockwise)
vx, vy   m/s    CG velocity in body axes (x forward, y left)
wz       rad/s  yaw rate ψ̇
======== ====== ==========================================================================

Equations (thesis 3.1.3 in REP-103 axes; rotating-frame terms from ``v̇ + ω × v``)::

    m (v̇x − ψ̇ vy) = ΣFxᵢ + m g_x          ẋ = vx cos ψ − vy sin ψ
    m (v̇y + ψ̇ vx) = ΣFyᵢ + m g_y          ẏ = vx sin ψ + vy cos ψ
    Izz ψ̈        = Σ (xᵢ Fyᵢ − yᵢ Fxᵢ)   ψ̇ = wz
                 = a(Fy₁+Fy₂) − b(Fy₃+Fy₄) − t/2 (Fx₁+Fx₃) + t/2 (Fx₂+Fx₄)

with gravity ``g_B`` in body axes from the terrain (it follows the heading), wheel contact
velocities (thesis 3.1.2, REP-103 signs) ``vxᵢ = vx − ψ̇ yᵢ``, ``vyᵢ = vy + ψ̇ xᵢ``, and normal
loads from :mod:`skidsteer.loads` (static split + load transfer). Tyre forces (thesis 3.1.2):

* traction: side torque ``τ = 2 r Fx`` delivered through the controller's envelope
  (:mod:`skidsteer.drive`), the side's force ``τ/r`` limited by the friction available,
  ``µ (N_front + N_rear)`` of that side, and shared equally by its two wheels where each can
  carry it (the chain makes them one rotating body);
* rolling resistance ``−fr Nᵢ sign(vxᵢ)`` on each wheel's *own* load;
* lateral Coulomb friction ``−µ Nᵢ sign(vyᵢ)``;
* with the wheels held (:class:`~skidsteer.drive.Hold`) no traction and isotropic sliding
  friction ``−µ Nᵢ vᵢ/|vᵢ|``.

The sign functions are regularised below ``ε`` (:func:`skidsteer.friction.smooth_sign`).
Static friction is the thesis's "if the static ground-plane force is below µ Zᵢ the wheel
holds", made exact with Karnopp's stick model (Karnopp 1985, ASME J. Dyn. Sys. 107): while every
contact moves slower than ``ε``, the model asks what tyre forces would bring the body to rest
(``ν̇ = −ν/τ_s``, so a residual creep decays instead of drifting), distributes that generalised
force over the wheels by weighted least squares in proportion to each contact's capacity
(``fr Nᵢ`` or ``µ Nᵢ`` along x, ``µ Nᵢ`` along y), and uses it if no contact then exceeds its
capacity; otherwise the contacts slide. A robot parked below the friction angle therefore
has exactly zero acceleration, not a slow regularisation creep.

Because the loads depend on the tyre forces through ``A = ΣF/m`` and the forces on the loads,
the sliding branch solves that loop by fixed-point iteration. The loop gain is at most
``2µh/L · 2h/t · max(fr, µ)`` (front/rear transfer changes lateral force, left/right transfer
changes rolling resistance or saturated traction): 0.05 for the Pioneer 3-AT with unsaturated
traction, 0.56 when both sides are friction-limited; :attr:`CoulombOptions.load_iterations`
passes make the residual negligible next to the integration tolerance.

Loads that come out negative (a wheel lifting off) are clipped by
:func:`skidsteer.loads.clip_liftoff`, which keeps the total normal load, and reported
(``min_load_ratio`` < 0); the simulator records lift-off as an event and can stop there
(see :func:`skidsteer.simulate.simulate`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .drive import envelope_clip
from .friction import smooth_sign
from .loads import clip_liftoff, wheel_loads
from .vehicle import STANDARD_GRAVITY, ParameterError, Vehicle

STATE_NAMES = ("x", "y", "yaw", "vx", "vy", "wz")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s")
OUTPUT_NAMES = (
    "N1", "N2", "N3", "N4", "Fx1", "Fx2", "Fx3", "Fx4", "Fy1", "Fy2", "Fy3", "Fy4",
    "tau_left", "tau_right", "stuck", "min_load_ratio",
)
"""Outputs: normal loads N (N, after lift-off clipping), tyre forces in body axes Fx, Fy (N;
Fx is traction minus rolling resistance), delivered side torques (N·m), ``stuck`` (1 while
static friction holds), ``min_load_ratio`` (smallest raw load / weight, < 0 after lift-off)."""


@dataclass(frozen=True)
class CoulombOptions:
    """Numerical settings of the Coulomb model (not physical parameters).

    Attributes
    ----------
    slip_velocity : float
        ``ε``, m/s: below it Coulomb's sign is smoothed and the stick test applies. 1 cm/s is
        slow next to the runs (≈1 m/s) yet keeps the sliding contact's time constant
        ``ε/(1.5 µ g)`` ≈ 1.4 ms within reach of an explicit solver.
    stick_time_constant : float
        ``τ_s``, s: time constant with which a stuck body's residual velocity (< ε) decays.
    load_iterations : int
        Fixed-point passes of the load ↔ force loop in the sliding branch.
    """

    slip_velocity: float = 0.01
    stick_time_constant: float = 0.02
    load_iterations: int = 6

    def __post_init__(self) -> None:
        for n in ("slip_velocity", "stick_time_constant"):
            v = getattr(self, n)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"options.{n} = {v!r}: must be a positive finite number")
        if not (isinstance(self.load_iterations, int) and self.load_iterations >= 1):
            raise ParameterError(
                f"options.load_iterations = {self.load_iterations!r}: must be an integer >= 1")


class CoulombParams(NamedTuple):
    """Flat, precomputed parameters for the right-hand side (SI)."""

    m: float
    izz: float
    a: float
    b: float
    half_track: float
    h: float
    r: float
    mu: float
    fr: float
    tau_max: float
    v0: float
    g: float
    sin_slope: float
    cos_slope: float
    uphill: float
    eps: float
    k_stick: float
    n_iter: int


def make_params(vehicle: Vehicle, terrain, options: CoulombOptions | None = None) -> CoulombParams:
    """Flatten a vehicle, terrain and options into :class:`CoulombParams`."""
    o = options or CoulombOptions()
    g = vehicle.geometry
    return CoulombParams(
        m=vehicle.mass.mass, izz=vehicle.mass.izz, a=g.cg_to_front_axle, b=g.cg_to_rear_axle,
        half_track=g.track / 2, h=g.cg_height, r=g.wheel_radius,
        mu=vehicle.tyre.friction_coefficient, fr=vehicle.tyre.rolling_resistance,
        tau_max=vehicle.drive.max_side_torque, v0=vehicle.drive.no_load_speed,
        g=STANDARD_GRAVITY, sin_slope=math.sin(terrain.slope), cos_slope=math.cos(terrain.slope),
        uphill=terrain.uphill, eps=o.slip_velocity, k_stick=1.0 / o.stick_time_constant,
        n_iter=o.load_iterations)


def _split_side(force: float, nf: float, nr: float, mu: float) -> tuple[float, float]:
    """Side traction ``force`` (N) limited to ``µ(nf+nr)`` and shared by its front/rear wheel.

    Equal shares (thesis: ``τ = 2 r Fx``) where each wheel's ``µN`` allows; otherwise the
    chained partner takes the excess.
    """
    cf, cr = mu * nf, mu * nr
    cap = cf + cr
    force = min(max(force, -cap), cap)
    lo, hi = max(-cf, force - cr), min(cf, force + cr)
    tf = min(max(0.5 * force, lo), hi)
    return tf, force - tf


def _sliding_forces(n, vxl, vxr, vyf, vyr, tl, tr, locked, p: CoulombParams):
    """Tyre forces (Fx₁..₄, Fy₁..₄), N, for (lift-off-clipped) loads ``n`` while sliding."""
    n1, n2, n3, n4 = n
    mu, eps = p.mu, p.eps
    if locked:
        out_x, out_y = [], []
        for ni, vxi, vyi in ((n1, vxl, vyf), (n2, vxr, vyf), (n3, vxl, vyr), (n4, vxr, vyr)):
            sp = math.hypot(vxi, vyi)
            k = -mu * ni * smooth_sign(sp, eps) / sp if sp > 0.0 else 0.0
            out_x.append(k * vxi)
            out_y.append(k * vyi)
        return out_x, out_y
    t1, t3 = _split_side(tl / p.r, n1, n3, mu)
    t2, t4 = _split_side(tr / p.r, n2, n4, mu)
    sl, sr = smooth_sign(vxl, eps), smooth_sign(vxr, eps)
    sf, sb = smooth_sign(vyf, eps), smooth_sign(vyr, eps)
    fr = p.fr
    fx = [t1 - fr * n1 * sl, t2 - fr * n2 * sr, t3 - fr * n3 * sl, t4 - fr * n4 * sr]
    fy = [-mu * n1 * sf, -mu * n2 * sf, -mu * n3 * sb, -mu * n4 * sb]
    return fx, fy


def _stick_forces(n, tl, tr, locked, qx, qy, mz, p: CoulombParams):
    """Tyre forces that supply the generalised force (qx, qy, mz) by static friction, or None.

    Weighted least squares (capacity-weighted minimum norm): ``f = C Jᵀ λ``,
    ``(J C Jᵀ) λ = Q − Q_traction``; each contact's utilisation is then ``(Jᵀλ)ᵢ``, uniform
    for a pure force at static equilibrium, so holding fails exactly at the friction angle.
    Feasible when every utilisation is at most 1 (box for rolling wheels, circle for held ones).
    """
    nn = list(n)
    xs = (p.a, p.a, -p.b, -p.b)
    ys = (p.half_track, -p.half_track, p.half_track, -p.half_track)
    if locked:
        tx = [0.0] * 4
        cx = [p.mu * v for v in nn]
    else:
        t1, t3 = _split_side(tl / p.r, nn[0], nn[2], p.mu)
        t2, t4 = _split_side(tr / p.r, nn[1], nn[3], p.mu)
        tx = [t1, t2, t3, t4]
        cx = [p.fr * v for v in nn]
    cy = [p.mu * v for v in nn]
    rx = qx - sum(tx)
    rm = mz + sum(y * t for y, t in zip(ys, tx))
    q = np.array([rx, qy, rm])
    jcj = np.array([
        [sum(cx), 0.0, -sum(c * y for c, y in zip(cx, ys))],
        [0.0, sum(cy), sum(c * x for c, x in zip(cy, xs))],
        [0.0, 0.0, sum(c * y * y for c, y in zip(cx, ys)) + sum(c * x * x for c, x in zip(cy, xs))],
    ])
    jcj[1, 0], jcj[2, 0], jcj[2, 1] = jcj[0, 1], jcj[0, 2], jcj[1, 2]
    lam = np.linalg.lstsq(jcj, q, rcond=None)[0]
    scale = max(1.0, float(np.abs(q).max()))
    if float(np.abs(jcj @ lam - q).max()) > 1e-9 * scale:
        return None  # the requirement is outside what the contacts can supply at all
    ux = [lam[0] - y * lam[2] for y in ys]
    uy = [lam[1] + x * lam[2] for x in xs]
    for i in range(4):
        if locked:
            util = math.hypot(ux[i], uy[i]) if nn[i] > 0 else 0.0
        else:
            util = max(abs(ux[i]) if cx[i] > 0 else 0.0, abs(uy[i]) if cy[i] > 0 else 0.0)
        if util > 1.0:
            return None
    fx = [tx[i] + cx[i] * ux[i] for i in range(4)]
    fy = [cy[i] * uy[i] for i in range(4)]
    return fx, fy


def evaluate(x, command: tuple[float, float], locked: bool, p: CoulombParams):
    """State derivative and outputs at state ``x`` for commanded side torques ``command``.

    Returns ``(xdot, outputs)`` with ``xdot`` ordered as :data:`STATE_NAMES` and ``outputs`` as
    :data:`OUTPUT_NAMES`. Pure: no hidden state.
    """
    _, _, psi, vx, vy, wz = (float(v) for v in x)
    d = psi - p.uphill
    gx = -p.g * p.sin_slope * math.cos(d)
    gy = p.g * p.sin_slope * math.sin(d)
    gz = -p.g * p.cos_slope
    ht = p.half_track
    vxl, vxr = vx - wz * ht, vx + wz * ht
    vyf, vyr = vy + wz * p.a, vy - wz * p.b
    if locked:
        tl = tr = 0.0
    else:
        tl = envelope_clip(command[0], vxl, p.tau_max, p.v0)
        tr = envelope_clip(command[1], vxr, p.tau_max, p.v0)
    c, s = math.cos(psi), math.sin(psi)
    kin = (vx * c - vy * s, vx * s + vy * c, wz)
    m, h = p.m, p.h

    eps2 = p.eps * p.eps
    slow = max(vxl * vxl, vxr * vxr) + max(vyf * vyf, vyr * vyr) < eps2
    if slow:
        k = p.k_stick
        dvx, dvy, dwz = -k * vx, -k * vy, -k * wz
        ax = dvx - wz * vy - gx
        ay = dvy + wz * vx - gy
        n = wheel_loads(m, p.a, p.b, 2 * ht, h, gz, ax, ay)
        held = _stick_forces(clip_liftoff(n), tl, tr, locked, m * ax, m * ay, p.izz * dwz, p)
        if held is not None:
            fx, fy = held
            xdot = (*kin, dvx, dvy, dwz)
            return xdot, _outputs(n, fx, fy, tl, tr, 1.0, m, gz)

    ax, ay = -gx, -gy  # start the load loop from the static split
    for _ in range(p.n_iter):
        n = wheel_loads(m, p.a, p.b, 2 * ht, h, gz, ax, ay)
        fx, fy = _sliding_forces(clip_liftoff(n), vxl, vxr, vyf, vyr, tl, tr, locked, p)
        ax, ay = sum(fx) / m, sum(fy) / m
    n = wheel_loads(m, p.a, p.b, 2 * ht, h, gz, ax, ay)
    fx, fy = _sliding_forces(clip_liftoff(n), vxl, vxr, vyf, vyr, tl, tr, locked, p)
    mz = p.a * (fy[0] + fy[1]) - p.b * (fy[2] + fy[3]) - ht * (fx[0] + fx[2]) + ht * (fx[1] + fx[3])
    xdot = (*kin, sum(fx) / m + gx + wz * vy, sum(fy) / m + gy - wz * vx, mz / p.izz)
    return xdot, _outputs(n, fx, fy, tl, tr, 0.0, m, gz)


def _outputs(n, fx, fy, tl, tr, stuck, m, gz):
    w = -m * gz
    return (*clip_liftoff(n), *fx, *fy, tl, tr, stuck, min(n) / w)
