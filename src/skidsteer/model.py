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
traction, 0.56 when both sides are friction-limited; at most
:attr:`CoulombOptions.load_iterations` passes, stopping once converged to 1e-12 g, make the
residual negligible next to the integration tolerance.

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
        Most fixed-point passes of the load ↔ force loop in the sliding branch; it stops
        early once the tyre force per unit mass changes by less than 1e-12 g.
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


def _slip_factors(vxl, vxr, vyf, vyr, locked, p: CoulombParams):
    """Friction per newton of load of each wheel, from the contact velocities alone.

    Held wheels: ``(kxᵢ, kyᵢ) = −µ σ(|vᵢ|) vᵢ/|vᵢ|`` for wheels 1..4. Rolling wheels: the signs
    ``σ(vx_left), σ(vx_right), σ(vy_front), σ(vy_rear)`` (and four unused zeros). They do not
    depend on the loads, so the load↔force loop computes them once.
    """
    mu, eps = p.mu, p.eps
    if locked:
        out = [0.0] * 8
        for i, (vxi, vyi) in enumerate(((vxl, vyf), (vxr, vyf), (vxl, vyr), (vxr, vyr))):
            sp = math.hypot(vxi, vyi)
            k = -mu * smooth_sign(sp, eps) / sp if sp > 0.0 else 0.0
            out[2 * i], out[2 * i + 1] = k * vxi, k * vyi
        return (out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7])
    return (smooth_sign(vxl, eps), smooth_sign(vxr, eps), smooth_sign(vyf, eps),
            smooth_sign(vyr, eps), 0.0, 0.0, 0.0, 0.0)


def _sliding_forces(n, k, tl, tr, locked, p: CoulombParams):
    """Tyre forces (Fx₁..₄, Fy₁..₄), N, for (lift-off-clipped) loads ``n`` while sliding;
    ``k`` from :func:`_slip_factors`."""
    n1, n2, n3, n4 = n
    if locked:
        return ((n1 * k[0], n2 * k[2], n3 * k[4], n4 * k[6]),
                (n1 * k[1], n2 * k[3], n3 * k[5], n4 * k[7]))
    mu, fr = p.mu, p.fr
    t1, t3 = _split_side(tl / p.r, n1, n3, mu)
    t2, t4 = _split_side(tr / p.r, n2, n4, mu)
    sl, sr, sf, sb = k[0], k[1], k[2], k[3]
    fx = (t1 - fr * n1 * sl, t2 - fr * n2 * sr, t3 - fr * n3 * sl, t4 - fr * n4 * sr)
    fy = (-mu * n1 * sf, -mu * n2 * sf, -mu * n3 * sb, -mu * n4 * sb)
    return fx, fy


def _solve_stick(sx, sy, cxy, cyx, szz, rx, qy, rm):
    """Multipliers λ of ``(J C Jᵀ) λ = q`` and whether the system is consistent.

    ``J C Jᵀ = [[sx, 0, −cxy], [0, sy, cyx], [−cxy, cyx, szz]]`` (symmetric, positive
    semi-definite). Regular case: block elimination of λ₀, λ₁ (Schur complement of the 2×2
    diagonal block). Singular case (a capacity sum or the complement vanishes, e.g. ``fr = 0``):
    the least-squares minimum-norm solution, consistent when its residual is negligible.
    """
    if sx > 0.0 and sy > 0.0:
        schur = szz - cxy * cxy / sx - cyx * cyx / sy
        if schur > 1e-12 * szz:
            l2 = (rm + cxy * rx / sx - cyx * qy / sy) / schur
            return True, (rx + cxy * l2) / sx, (qy - cyx * l2) / sy, l2
    jcj = np.array([[sx, 0.0, -cxy], [0.0, sy, cyx], [-cxy, cyx, szz]])
    q = np.array([rx, qy, rm])
    lam = np.linalg.lstsq(jcj, q, rcond=-1.0)[0]
    scale = max(1.0, np.abs(q).max())
    ok = np.abs(jcj @ lam - q).max() <= 1e-9 * scale
    return ok, lam[0], lam[1], lam[2]


def _stick_forces(n, tl, tr, locked, qx, qy, mz, p: CoulombParams):
    """Tyre forces that supply the generalised force (qx, qy, mz) by static friction.

    Weighted least squares (capacity-weighted minimum norm): ``f = C Jᵀ λ``,
    ``(J C Jᵀ) λ = Q − Q_traction``; each contact's utilisation is then ``(Jᵀλ)ᵢ``, uniform
    for a pure force at static equilibrium, so holding fails exactly at the friction angle.
    Feasible when every utilisation is at most 1 (box for rolling wheels, circle for held ones).

    Returns ``(held, fx, fy)``: ``held`` is False where the contacts cannot hold the body
    (the forces are then zeros and unused).
    """
    n1, n2, n3, n4 = n
    a, b, ht, mu = p.a, p.b, p.half_track, p.mu
    xs = (a, a, -b, -b)
    ys = (ht, -ht, ht, -ht)
    if locked:
        tx = (0.0, 0.0, 0.0, 0.0)
        cx = (mu * n1, mu * n2, mu * n3, mu * n4)
    else:
        t1, t3 = _split_side(tl / p.r, n1, n3, mu)
        t2, t4 = _split_side(tr / p.r, n2, n4, mu)
        tx = (t1, t2, t3, t4)
        cx = (p.fr * n1, p.fr * n2, p.fr * n3, p.fr * n4)
    cy = (mu * n1, mu * n2, mu * n3, mu * n4)
    rx = qx - (tx[0] + tx[1] + tx[2] + tx[3])
    rm = mz + ht * (tx[0] - tx[1] + tx[2] - tx[3])
    sx = cx[0] + cx[1] + cx[2] + cx[3]
    sy = cy[0] + cy[1] + cy[2] + cy[3]
    cxy = ht * (cx[0] - cx[1] + cx[2] - cx[3])
    cyx = a * (cy[0] + cy[1]) - b * (cy[2] + cy[3])
    szz = ht * ht * sx + a * a * (cy[0] + cy[1]) + b * b * (cy[2] + cy[3])
    zeros = (0.0, 0.0, 0.0, 0.0)
    ok, l0, l1, l2 = _solve_stick(sx, sy, cxy, cyx, szz, rx, qy, rm)
    if not ok:
        return False, zeros, zeros  # the requirement is outside what the contacts can supply
    fx, fy = [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]
    for i in range(4):
        ux = l0 - ys[i] * l2
        uy = l1 + xs[i] * l2
        if locked:
            util = math.hypot(ux, uy) if n[i] > 0 else 0.0
        else:
            util = max(abs(ux) if cx[i] > 0 else 0.0, abs(uy) if cy[i] > 0 else 0.0)
        if util > 1.0:
            return False, zeros, zeros
        fx[i] = tx[i] + cx[i] * ux
        fy[i] = cy[i] * uy
    return True, (fx[0], fx[1], fx[2], fx[3]), (fy[0], fy[1], fy[2], fy[3])


def evaluate(x, command: tuple[float, float], locked: bool, p: CoulombParams):
    """State derivative and outputs at state ``x`` for commanded side torques ``command``.

    Returns ``(xdot, outputs)`` with ``xdot`` ordered as :data:`STATE_NAMES` and ``outputs`` as
    :data:`OUTPUT_NAMES`. Pure: no hidden state. The arithmetic is :func:`rhs`.
    """
    return rhs(float(x[2]), float(x[3]), float(x[4]), float(x[5]), float(command[0]),
               float(command[1]), bool(locked), p)


def rhs(psi: float, vx: float, vy: float, wz: float, cmd_left: float, cmd_right: float,
        locked: bool, p: CoulombParams):
    """:func:`evaluate` on scalars: heading, body velocities and commanded side torques (SI).

    Plain scalar arithmetic on floats and tuples, so that the same function is the pure-Python
    model and, compiled with ``numba.njit``, the kernel of :mod:`skidsteer.fast` and
    :mod:`skidsteer.batch`. Returns ``(xdot, outputs)`` as tuples of floats.
    """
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
        tl = envelope_clip(cmd_left, vxl, p.tau_max, p.v0)
        tr = envelope_clip(cmd_right, vxr, p.tau_max, p.v0)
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
        held, fx, fy = _stick_forces(clip_liftoff(n), tl, tr, locked, m * ax, m * ay,
                                     p.izz * dwz, p)
        if held:
            xdot = kin + (dvx, dvy, dwz)
            return xdot, _outputs(n, fx, fy, tl, tr, 1.0, m, gz)

    k = _slip_factors(vxl, vxr, vyf, vyr, locked, p)
    ax, ay = -gx, -gy  # start the load loop from the static split
    for _ in range(p.n_iter):
        n = wheel_loads(m, p.a, p.b, 2 * ht, h, gz, ax, ay)
        fx, fy = _sliding_forces(clip_liftoff(n), k, tl, tr, locked, p)
        ax_new = (fx[0] + fx[1] + fx[2] + fx[3]) / m
        ay_new = (fy[0] + fy[1] + fy[2] + fy[3]) / m
        converged = abs(ax_new - ax) + abs(ay_new - ay) <= 1e-12 * p.g
        ax, ay = ax_new, ay_new
        if converged:
            break
    n = wheel_loads(m, p.a, p.b, 2 * ht, h, gz, ax, ay)
    fx, fy = _sliding_forces(clip_liftoff(n), k, tl, tr, locked, p)
    mz = p.a * (fy[0] + fy[1]) - p.b * (fy[2] + fy[3]) - ht * (fx[0] + fx[2]) + ht * (fx[1] + fx[3])
    xdot = kin + ((fx[0] + fx[1] + fx[2] + fx[3]) / m + gx + wz * vy,
                  (fy[0] + fy[1] + fy[2] + fy[3]) / m + gy - wz * vx, mz / p.izz)
    return xdot, _outputs(n, fx, fy, tl, tr, 0.0, m, gz)


def _outputs(n, fx, fy, tl, tr, stuck, m, gz):
    w = -m * gz
    return clip_liftoff(n) + fx + fy + (tl, tr, stuck, min(n[0], n[1], n[2], n[3]) / w)
