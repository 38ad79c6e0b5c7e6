"""Tracking controllers. Each is called at its own rate with an
:class:`~skidsteer.control.observe.Observation` and the
:class:`~skidsteer.control.paths.Reference`, and returns two numbers whose meaning its
``command`` attribute names: ``"cmd_vel"`` (body speed v m/s, yaw rate ω rad/s, as a ROS
``geometry_msgs/Twist``), ``"wheel_speed"`` (rim speeds left, right, m/s, for the vehicle's PI
loop) or ``"torque"`` (side torques, N·m).

Tracking error in the robot frame (Kanayama et al. 1990, eq. 6), plane frame of
:mod:`skidsteer.physics.terrain`::

    e_x =  cos θ (x_r − x) + sin θ (y_r − y)
    e_y = −sin θ (x_r − x) + cos θ (y_r − y)
    e_θ =  θ_r − θ   (wrapped to (−π, π])
"""

from __future__ import annotations

import math

from ..vehicle import ParameterError
from . import CONTROLLERS
from .observe import Observation
from .paths import Reference


def wrap(angle: float) -> float:
    """Angle wrapped to (−π, π] rad."""
    return math.atan2(math.sin(angle), math.cos(angle))


def frame_error(obs_x, obs_y, obs_yaw, ref_x, ref_y, ref_yaw):
    """``(e_x, e_y, e_θ)`` of the module docstring (m, m, rad)."""
    dx, dy = ref_x - obs_x, ref_y - obs_y
    c, s = math.cos(obs_yaw), math.sin(obs_yaw)
    return c * dx + s * dy, -s * dx + c * dy, wrap(ref_yaw - obs_yaw)


def _gain(value, name, unit):
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                       and value >= 0):
        raise ParameterError(f"{name} = {value!r} {unit}: must be a finite number >= 0")
    return float(value)


SCHEDULE_FLOOR = 0.2
"""Kanayama's gain schedule holds its gains below this fraction of the design speed."""


class Kanayama:
    """Kanayama, Kimura, Miyazaki & Noguchi, "A stable tracking control method for an
    autonomous mobile robot", IEEE ICRA 1990, 384–389, eq. (11)::

        v = v_r cos e_θ + K_x e_x
        ω = ω_r + v_r (K_y e_y + K_θ sin e_θ)

    Lyapunov-stable for the unicycle with ``K_x, K_y, K_θ > 0`` and ``v_r > 0``. Linearised
    about zero error, ``ë_y + v_r K_θ ė_y + v_r² K_y e_y = 0``: natural frequency
    ``v_r √K_y`` and damping ``K_θ / (2 √K_y)``. Defaults: ``K_x = 1.5`` 1/s, ``K_y = 8``
    1/m², ``K_θ = 5`` 1/m at ``design_speed`` ``v₀ = 0.5`` m/s (damping 0.88; 1.41 rad/s,
    well under the 10 Hz loop's Nyquist rate and the PI wheel loop's 10 rad/s bandwidth).

    Gain schedule (ours; the rule: hold the linearised error dynamics at every speed): with
    fixed gains the natural frequency falls with the speed (0.7 rad/s at the P3-AT's
    0.25 m/s turns), so ``K_y(v_r) = K_y (v₀/v_r)²`` and ``K_θ(v_r) = K_θ v₀/v_r`` keep
    ``v_r √K_y`` and the damping at their design values; below :data:`SCHEDULE_FLOOR` ``v₀``
    the gains are held (a robot at rest gets finite gains). ``design_speed=None``: fixed
    gains, Kanayama's original law. Measured (issue 24, docs/notes/2026-12-23-control.md):
    the P3-AT on 10° 5.42 → 4.86 cm RMS from the schedule alone.
    """

    command = "cmd_vel"
    name = "kanayama"

    def __init__(self, kx: float = 1.5, ky: float = 8.0, ktheta: float = 5.0,
                 design_speed: float | None = 0.5):
        self.kx = _gain(kx, "kanayama.kx", "1/s")
        self.ky = _gain(ky, "kanayama.ky", "1/m²")
        self.ktheta = _gain(ktheta, "kanayama.ktheta", "1/m")
        self.design_speed = None
        if design_speed is not None:
            self.design_speed = _gain(design_speed, "kanayama.design_speed", "m/s")
            if self.design_speed == 0:
                raise ParameterError("kanayama.design_speed = 0 m/s: must be positive (or None "
                                     "for fixed gains)")

    def reset(self, reference: Reference, vehicle) -> None:
        pass

    def law(self, ex, ey, eth, vr, wr):
        ky, kth = self.ky, self.ktheta
        if self.design_speed is not None:
            q = self.design_speed / max(vr, SCHEDULE_FLOOR * self.design_speed)
            ky, kth = ky * q * q, kth * q
        v = vr * math.cos(eth) + self.kx * ex
        w = wr + vr * (ky * ey + kth * math.sin(eth))
        return v, w

    def __call__(self, obs: Observation, ref: Reference):
        r = ref.at(obs.t)
        ex, ey, eth = frame_error(obs.x, obs.y, obs.yaw, r.x, r.y, r.yaw)
        return self.law(ex, ey, eth, r.v, r.w)


class PurePursuit:
    """Pure pursuit (Coulter, "Implementation of the pure pursuit path tracking algorithm",
    CMU-RI-TR-92-01, 1992): steer on the circular arc through the goal point ``L`` ahead::

        κ = 2 y_g / L_g²,    ω = v κ

    with ``(x_g, y_g)`` the goal point in the robot frame and ``L_g`` its distance. The goal
    is the reference point ``L = L₀ + T_L v_r`` of arc length ahead of the reference's point
    at the current time, so it runs to the trajectory's timing; the speed is the reference's
    with a proportional along-track correction, ``v = v_r + K_x e_x`` (the navigation stack's
    regulated pure pursuit scales speed instead; here timing matters for the error measure).
    Defaults ``L₀ = 0.3`` m, ``T_L = 0.5`` s, ``K_x = 1.5`` 1/s.
    """

    command = "cmd_vel"
    name = "pure-pursuit"

    def __init__(self, lookahead: float = 0.3, lookahead_time: float = 0.5, kx: float = 1.5):
        self.lookahead = _gain(lookahead, "pure_pursuit.lookahead", "m")
        self.lookahead_time = _gain(lookahead_time, "pure_pursuit.lookahead_time", "s")
        self.kx = _gain(kx, "pure_pursuit.kx", "1/s")

    def reset(self, reference: Reference, vehicle) -> None:
        pass

    def __call__(self, obs: Observation, ref: Reference):
        r = ref.at(obs.t)
        g = ref.at_arclength(r.s + self.lookahead + self.lookahead_time * r.v)
        ex, _, _ = frame_error(obs.x, obs.y, obs.yaw, r.x, r.y, r.yaw)
        xg, yg, _ = frame_error(obs.x, obs.y, obs.yaw, g.x, g.y, g.yaw)
        lg2 = xg * xg + yg * yg
        v = r.v + self.kx * ex
        kappa = 2.0 * yg / lg2 if lg2 > 1e-9 else 0.0
        return v, v * kappa


class Kozlowski(Kanayama):
    """The kinematic level of Kozłowski & Pazderski, "Modeling and control of a 4-wheel
    skid-steering mobile robot", Int. J. Appl. Math. Comput. Sci. 14(4), 2004, 477–496.

    Their skid-steer constraint fixes the instantaneous centre of rotation's longitudinal
    coordinate: ``v_y + x₀ ω = 0`` (body axes, ``x₀`` m ahead of the CG, ``|x₀|`` within the
    wheelbase). The body point ``P = (x₀, 0)`` then has no lateral velocity
    (``v_y + ω x₀ = 0``): it moves as a unicycle with speed ``v_x`` and turn rate ``ω``, which
    is the transformation K&P build their kinematic controller on. The reference for P follows
    from the CG reference under the same constraint: in steady turning at curvature ``κ`` the
    CG's velocity is ``β = atan(v_y/v_x) = −x₀ κ`` off the heading, so the reference heading is
    ``θ_r + x₀ κ`` and P's reference point is ``p_r + x₀ (cos, sin)(θ_r + x₀ κ)``.

    Simplification (said so): P is steered with Kanayama's law (:class:`Kanayama`, same
    gains) rather than K&P's Dixon-style law; the dynamic (torque) level of their paper is not
    used, the vehicle's PI loop stands in for it. ``x₀`` (m, default 0.017: the slip model's
    steady-turn ICR offset ``−v_y/ω`` of the P3-AT preset at 0.25/0.75 m/s prescribed rim
    speeds) is a design constant, as in K&P.
    """

    name = "kozlowski"
    feedforward = "rims"
    """Its ICR constraint is its model of the sideslip: the loop's steady-turn feed-forward
    (:class:`skidsteer.control.limits.SteadyFeedforward`) maps its rims but does not turn
    its observation into the course frame (that would count the slide twice)."""

    def __init__(self, x0: float = 0.017, **gains):
        super().__init__(**gains)
        if isinstance(x0, bool) or not (isinstance(x0, (int, float)) and math.isfinite(x0)):
            raise ParameterError(f"kozlowski.x0 = {x0!r} m: must be a finite number")
        self.x0 = float(x0)

    def reset(self, reference: Reference, vehicle) -> None:
        wb = vehicle.geometry.cg_to_front_axle
        if not -vehicle.geometry.cg_to_rear_axle < self.x0 < wb:
            raise ParameterError(f"kozlowski.x0 = {self.x0:g} m: must lie within the wheelbase "
                                 f"(-{vehicle.geometry.cg_to_rear_axle:g}, {wb:g}) m")

    def __call__(self, obs: Observation, ref: Reference):
        r = ref.at(obs.t)
        x0 = self.x0
        th_r = r.yaw + x0 * r.kappa
        px_r, py_r = r.x + x0 * math.cos(th_r), r.y + x0 * math.sin(th_r)
        px, py = obs.x + x0 * math.cos(obs.yaw), obs.y + x0 * math.sin(obs.yaw)
        ex, ey, eth = frame_error(px, py, obs.yaw, px_r, py_r, th_r)
        return self.law(ex, ey, eth, r.v, r.w)


class Caracciolo:
    """Dynamic feedback linearisation of the skid-steer under the ICR constraint, after
    Caracciolo, De Luca & Iannitti, "Trajectory tracking control of a four-wheel
    differentially driven mobile robot", IEEE ICRA 1999, 2632–2638.

    Source and what is ours. Their design, as their abstract states it: impose an
    "operational" nonholonomic constraint that fixes the instantaneous centre of rotation,
    here ``v_y + x₀ ω = 0`` (body axes; the ICR's longitudinal coordinate held at ``x₀``,
    the constraint Kozłowski & Pazderski 2004 also use, citing them), which makes the
    skid-steer unicycle-like; track with a controller designed by **dynamic feedback
    linearisation**; robustify it against the soil's uncertainty with conventional linear
    techniques (here: integral action). The paper's full text was not available to us (the
    search corpora hold only its abstract and citations of it), so no equation numbers of
    it are cited and every step below is derived here. The linearising law itself is the
    unicycle's dynamic feedback linearisation of De Luca, Oriolo & Vendittelli, "Control of
    wheeled mobile robots: an experimental overview", RAMSETE, LNCIS 270, Springer 2001
    (trajectory tracking section), applied to the point P below. Kinematic level: the
    vehicle's PI wheel loop stands in for the paper's torque-level inner loop (as for
    :class:`Kozlowski`).

    Derivation. Let ``e₁ = (cos θ, sin θ)``, ``e₂ = (−sin θ, cos θ)`` (plane frame), and the
    body point ``P = p + x₀ e₁`` (``p`` the CG, m). Its velocity is
    ``Ṗ = ṗ + x₀ ω e₂ = v_x e₁ + (v_y + x₀ ω) e₂``, so under the constraint
    ``Ṗ = v e₁``: P is a unicycle with speed ``v = v_x`` and heading θ. Differentiating,
    ``P̈ = v̇ e₁ + v ω e₂``, i.e. ``[v̇, v ω]ᵀ = R(θ)ᵀ P̈``: with ``v`` as a controller state
    ``ξ`` (the dynamic extension, ``ξ̇ = a``) and inputs ``(a, ω)`` the map from inputs to
    ``P̈`` is ``R(θ) diag(1, ξ)``, invertible for ``ξ ≠ 0``. Choosing

        u = P̈_r + K_d (Ṗ_r − Ṗ) + K_p (P_r − P) + K_i ∫(P_r − P) dt
        a = e₁·u,    ω = e₂·u / ξ

    gives the linear error dynamics ``ë + K_d ė + K_p e + K_i ∫e = 0`` on both axes
    (exponentially stable for ``K_d K_p > K_i > 0``); ``K_i = 0`` is the unicycle law of
    De Luca et al. exactly. Defaults: a triple pole at ``λ = 1.5`` rad/s,
    ``K_d = 3λ = 4.5`` 1/s, ``K_p = 3λ² = 6.75`` 1/s², ``K_i = λ³ = 3.375`` 1/s³ (poles
    below the 10 Hz loop's Nyquist rate, 31 rad/s, by 20×).

    Discrete implementation (the controller is called every ``Δ`` s under zero-order hold):
    ``ξ`` and the error integral are advanced by forward Euler over ``Δ`` (the command sent
    is the ``ξ`` after the step, so the speed responds within the call); ``ξ`` starts at the
    reference speed of P. Saturations (ours; a real drive has them and the linearisation
    does not know them): ``ξ`` is kept in ``[v_min, v_max]`` (default 0.05 and 1 m/s:
    forward only, since a free ``ξ`` can cross zero into the law's reverse-driving branch,
    P leading with the heading turned by π (on the 10° slope with ``x₀`` = −10 cm it did);
    and away from the singularity ``ξ = 0``), ω is clipped to ``±w_max`` (default 2 rad/s;
    :func:`skidsteer.control.track.track` passes the yaw rate the drive can turn at), and
    the error integral is frozen while either saturates (conditional integration, against
    wind-up). ``Ṗ`` is measured from the observation, ``R(θ)(v_x, v_y + x₀ ω)`` (the
    plant's true lateral slide enters the feedback). The reference of P is built from the
    CG reference as in :class:`Kozlowski` (``θ_r + x₀ κ``, ``p_r + x₀ e₁(θ_r + x₀ κ)``);
    its velocity and acceleration are central differences over ``h`` = 0.02 s
    (second-order accurate in ``h``). Output: ``cmd_vel`` ``(ξ, ω)``.

    ``x₀`` (m, default 0: the constraint ``v_y = 0`` at the CG). In the paper the constraint
    is *operational*, imposed by the controller, so ``x₀`` is a design choice; the point P is
    a unicycle where it sits at the plant's ICR offset, so :func:`skidsteer.control.track.
    track` passes the median of the steady turns' ICR offsets over the path
    (:meth:`skidsteer.control.limits.TurnTable.path_medians`, as for :class:`Kozlowski`):
    +5.8 cm on the Husky's lemniscate, −1.0 cm on the P3-AT's, +3.9 cm on 10°. Measured
    (benchmarks/bench_control.py, issue 24): the Husky 6.16 cm RMS with x₀ = 0, 1.21 cm with
    the median; the P3-AT on 10° 3.77 and 3.07 cm. (Issue 12's −10 cm, one tight turn's
    offset across the slope, not the path's, gave 20 cm; docs/notes/2026-12-23-control.md.)
    """

    command = "cmd_vel"
    name = "caracciolo"
    feedforward = "rims"
    """As :class:`Kozlowski`: the ICR constraint at ``x₀`` is its model of the sideslip, so
    the loop's steady-turn feed-forward (:class:`skidsteer.control.limits.SteadyFeedforward`)
    maps its rims but leaves its observation in the body frame. Measured (issue 24, with
    x₀ the path's median ICR offset): Husky 1.21 → 0.82 cm, P3-AT 10° 3.07 → 2.64 cm; with
    the course frame too (x₀ = 0) it saturated the outer motor in the fastest downhill turn
    (8.3 cm on 10°)."""

    def __init__(self, x0: float = 0.0, kp: float = 6.75, kd: float = 4.5, ki: float = 3.375,
                 v_min: float = 0.05, v_max: float = 1.0, w_max: float = 2.0,
                 rate: float = 10.0):
        if isinstance(x0, bool) or not (isinstance(x0, (int, float)) and math.isfinite(x0)):
            raise ParameterError(f"caracciolo.x0 = {x0!r} m: must be a finite number")
        self.x0 = float(x0)
        self.kp = _gain(kp, "caracciolo.kp", "1/s²")
        self.kd = _gain(kd, "caracciolo.kd", "1/s")
        self.ki = _gain(ki, "caracciolo.ki", "1/s³")
        self.v_min = _gain(v_min, "caracciolo.v_min", "m/s")
        self.w_max = _gain(w_max, "caracciolo.w_max", "rad/s")
        self.v_max = _gain(v_max, "caracciolo.v_max", "m/s")
        self.dt = 1.0 / _gain(rate, "caracciolo.rate", "Hz")
        if not 0 < self.v_min < self.v_max:
            raise ParameterError(f"caracciolo.v_min = {self.v_min:g} m/s: must be positive (the "
                                 f"law divides by the speed) and below v_max = "
                                 f"{self.v_max:g} m/s")
        self._xi = None
        self._int = (0.0, 0.0)

    def reset(self, reference: Reference, vehicle) -> None:
        Kozlowski.reset(self, reference, vehicle)
        self._xi = None
        self._int = (0.0, 0.0)

    def _p_ref(self, ref: Reference, t: float):
        r = ref.at(t)
        th = r.yaw + self.x0 * r.kappa
        return r.x + self.x0 * math.cos(th), r.y + self.x0 * math.sin(th)

    def __call__(self, obs: Observation, ref: Reference):
        h, x0 = 0.02, self.x0
        t = max(obs.t, h)  # the differences stay inside the reference's time span
        pm, pc, pp = (self._p_ref(ref, t + d) for d in (-h, 0.0, h))
        p0 = self._p_ref(ref, obs.t)
        vr = ((pp[0] - pm[0]) / (2 * h), (pp[1] - pm[1]) / (2 * h))
        ar = ((pp[0] - 2 * pc[0] + pm[0]) / h ** 2, (pp[1] - 2 * pc[1] + pm[1]) / h ** 2)
        c, s = math.cos(obs.yaw), math.sin(obs.yaw)
        px, py = obs.x + x0 * c, obs.y + x0 * s
        lat = obs.vy + x0 * obs.wz
        vx, vy = c * obs.vx - s * lat, s * obs.vx + c * lat
        ex, ey = p0[0] - px, p0[1] - py
        if self._xi is None:
            self._xi = max(math.hypot(*vr), self.v_min)
        ix, iy = self._int
        ux = ar[0] + self.kd * (vr[0] - vx) + self.kp * ex + self.ki * ix
        uy = ar[1] + self.kd * (vr[1] - vy) + self.kp * ey + self.ki * iy
        a = c * ux + s * uy
        xi = self._xi + a * self.dt
        self._xi = min(max(xi, self.v_min), self.v_max)
        w = (-s * ux + c * uy) / self._xi
        if abs(w) <= self.w_max and xi == self._xi:  # conditional integration: no wind-up
            self._int = (ix + ex * self.dt, iy + ey * self.dt)
        return self._xi, min(max(w, -self.w_max), self.w_max)


def make(name: str, **kw):
    """A controller by name (:data:`CONTROLLERS`); ``mpc`` takes ``internal_model`` and the
    vehicle/terrain (:class:`skidsteer.control.mpc.MPC`)."""
    if name == "kanayama":
        return Kanayama(**kw)
    if name == "pure-pursuit":
        return PurePursuit(**kw)
    if name == "kozlowski":
        return Kozlowski(**kw)
    if name == "caracciolo":
        return Caracciolo(**kw)
    if name == "mpc":
        from .mpc import MPC

        return MPC(**kw)
    raise ParameterError(f"controller = {name!r}: must be one of {list(CONTROLLERS)}")
