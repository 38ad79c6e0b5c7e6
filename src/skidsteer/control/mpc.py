"""Nonlinear model-predictive tracking with CasADi (:class:`MPC`; extra ``skidsteer[control]``).

At every controller call (default 10 Hz) it solves, over a horizon of ``N = horizon · rate``
intervals of ``Δ = 1/rate`` s (default 2 s, N = 20), with a solver of :data:`NLP_SOLVERS`::

    min  Σ_k  q_p |p_k − p_r(t_k)|² + q_θ 2 (1 − cos(θ_k − θ_r(t_k))) + r_Δ |u_k − u_{k−1}|²
    s.t. x_{k+1} = Φ(x_k, u_k),  x_0 = the observation,  |u_k| ≤ u_max (rim speeds, m/s)
         (dynamic model) the side torque it needs within the motor's envelope

with ``|u_k − u_{k−1}| ≤ a_rim Δ`` (:data:`RIM_ACCELERATION`), and sends ``u_0``, the rim
speeds for the vehicle's PI loop (``command = "wheel_speed"``); the ``unicycle`` model's
``u`` are a unicycle's rims, not the skid-steer's, so it sends the unicycle's
``(v, ω) = ((u_l + u_r)/2, (u_r − u_l)/t)`` as ``cmd_vel``, which the loop maps to the
skid-steer's rims as ROS's ``diff_drive_controller`` does (``χ``, or the steady-turn
feed-forward, :class:`skidsteer.control.limits.SteadyFeedforward`), as a nav2 MPPI
controller with its DiffDrive model is used on a skid-steer; the solution, shifted by one
interval, warm-starts the next call (primal and, for IPOPT, dual). A solve that fails or does
not converge within ``max_iter`` is recorded in :attr:`MPC.failures` (time, solver status,
input applied) and not applied: the last good plan's next step is (it met the constraints
under that prediction), else the previous input brought towards rest within the acceleration
limit; the unconverged iterate still warm-starts the next call, so the solver goes on
converging over the following calls.

Solvers (:data:`NLP_SOLVERS`): CasADi's SQP with its active-set QP ``qrqp`` by default (in
``benchmarks/bench_control.py --speed`` it is 2–3× faster than IPOPT on the kinematic models
and 1.9× on the dynamic one), with IPOPT (on CasADi's virtual machine) re-solving any call
SQP fails (it fails on cold starts far from the solution, e.g. the dynamic model at rest
0.2 m off the path: counted in :attr:`MPC.rescued`); IPOPT alone on request. The NLP's functions (cost, constraints, the internal model,
their derivatives) are generated as C by CasADi, compiled and loaded back
(:func:`compile_solver`) wherever a C compiler is found; the pure CasADi virtual machine
otherwise (``codegen=False`` forces it; ``tests/test_control_mpc.py`` checks both give the
same inputs). Internal models
(:data:`INTERNAL_MODELS`, all with inputs ``u = (u_l, u_r)``, rim speeds, m/s):

* ``unicycle``: ``v = (u_l + u_r)/2``, ``ω = (u_r − u_l)/t``, no slip (commands
  ``cmd_vel``, above; its ``|u| ≤ u_max`` bounds the unicycle's rims, the loop's
  turn-priority limit the skid-steer's);
* ``icr``: the constant-ICR kinematics of a skid-steer (Mandow et al., "Experimental
  kinematics for wheeled skid-steer mobile robots", IROS 2007): ``ω = (u_r − u_l)/(χ t)``
  and lateral velocity ``v_y = −x_ICR ω`` (Kozłowski & Pazderski 2004's constraint), ``χ`` and
  ``x_ICR`` from the steady turns (:class:`skidsteer.control.limits.TurnTable`);
* ``dynamic``: a smooth version of the slip model's equations (:mod:`skidsteer.models.slip`,
  :func:`skidsteer.physics.contact.dynamics`), written in CasADi: planar rigid body in body axes,
  ``m (v̇_x − ω v_y) = ΣF_x + m g_x``, ``m (v̇_y + ω v_x) = ΣF_y + m g_y``,
  ``I_z ω̇ = Σ (x_i F_{y,i} − y_i F_{x,i})``; gravity in body axes as
  :mod:`skidsteer.physics.terrain`; loads from the static product split of :mod:`skidsteer.physics.loads`
  (no load transfer from acceleration); the anisotropic Coulomb law of
  :func:`skidsteer.physics.friction.anisotropic` with the sign smoothed as ``s/√(|Ms|² + (µ ε)²)``
  over ``ε`` = :data:`EPS` (wider than the plant's 1 mm/s so the optimiser sees a smooth
  problem), rolling resistance ``f_r N tanh(u/ε)``; the rims follow their commands with the PI
  loop's 0.1 s time constant (``[motor]`` gains, pioneer3at.toml), and the side torque they
  need, ``τ = r (ΣF_x,side + rolling) + J u̇ / r``, is kept inside the DC motor's envelope
  ``−τ_s (1 + u/u₀) ≤ τ ≤ τ_s (1 − u/u₀)``, ``|τ| ≤ n K_t G i_max`` (:mod:`skidsteer.physics.drive`).
  Not modelled: stick (exact static friction), load transfer, wheel spin beyond the lag.
  Integrated by backward Euler in :data:`SUBSTEPS` step(s) per interval (the friction's
  lateral mode, rate ``µ g/ε`` ≈ 100 /s, is stiff for an explicit step of 0.1 s).

The kinematic models are integrated by RK4, one step per interval.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics.terrain import FLAT
from ..vehicle import STANDARD_GRAVITY, ParameterError
from . import INTERNAL_MODELS
from .paths import speed_limit

NLP_SOLVERS = ("ipopt", "sqpmethod")
"""IPOPT (interior point) or CasADi's SQP with its active-set QP solver ``qrqp``."""
EPS = 0.02
"""Slip-speed smoothing of the dynamic internal model, m/s."""
QP_MAX_ITER = 100
"""Iterations of the SQP's QP solver per SQP step (a cold start far from the solution can
otherwise spend seconds in it before the step fails and IPOPT takes over)."""
RIM_ACCELERATION = 2.0
"""Bound on the commanded rim speeds' change, m/s², a constraint of the MPC (``|u_k −
u_{k−1}| ≤ a Δ``): under the PI loop's 0.1 s lag the P3-AT's rims follow a 0.2 m/s step per
0.1 s interval without saturating the current limit (ours)."""
SUBSTEPS = 1
"""Backward-Euler substeps per control interval of the dynamic internal model."""
WHEEL_LAG = 0.1
"""Time constant of the rims following their commands (the PI loop's, pioneer3at.toml), s."""
IMPOSED_WHEEL_LAG = 1e-3
"""The rims' time constant with imposed rim speeds (``imposed=True``), s: they follow their
command within a step (backward Euler is stable for any lag), an ideal speed source."""


def _casadi():
    try:
        import casadi
    except ImportError as e:  # pragma: no cover - optional dependency
        raise ImportError("the MPC needs CasADi: pip install 'skidsteer[control]'") from e
    return casadi


def build_internal_model(name: str, vehicle, terrain=None, chi: float = 1.0, x_icr: float = 0.0,
                         wheel_lag: float = WHEEL_LAG):
    """``(f, nx, state_names, torque)``: the continuous-time CasADi ``Function``
    ``f(x, u) -> ẋ`` of internal model ``name`` and, for ``dynamic``, the Function
    ``torque(x, u) -> (τ_l, τ_r)`` of the side torques it needs (N·m)."""
    ca = _casadi()
    if name not in INTERNAL_MODELS:
        raise ParameterError(f"internal_model = {name!r}: must be one of {list(INTERNAL_MODELS)}")
    terrain = terrain or FLAT
    g = vehicle.geometry
    t = g.track
    u = ca.SX.sym("u", 2)
    if name in ("unicycle", "icr"):
        x = ca.SX.sym("x", 3)
        c = 1.0 if name == "unicycle" else chi
        x0 = 0.0 if name == "unicycle" else x_icr
        v = 0.5 * (u[0] + u[1])
        w = (u[1] - u[0]) / (c * t)
        vy = -x0 * w
        th = x[2]
        xdot = ca.vertcat(v * ca.cos(th) - vy * ca.sin(th), v * ca.sin(th) + vy * ca.cos(th), w)
        return ca.Function("f", [x, u], [xdot]), 3, ("x", "y", "yaw"), None
    x = ca.SX.sym("x", 8)
    th, vx, vy, w, ul, ur = x[2], x[3], x[4], x[5], x[6], x[7]
    m, izz = vehicle.mass.mass, vehicle.mass.izz
    mux = vehicle.tyre.friction_coefficient
    muy = vehicle.contact.lateral_friction_coefficient if vehicle.contact else mux
    fr = vehicle.tyre.rolling_resistance
    r = g.wheel_radius
    sa, ca_ = math.sin(terrain.slope), math.cos(terrain.slope)
    d = th - terrain.uphill
    gx = -STANDARD_GRAVITY * sa * ca.cos(d)
    gy = STANDARD_GRAVITY * sa * ca.sin(d)
    gz = -STANDARD_GRAVITY * ca_
    from ..physics.loads import wheel_loads

    loads = wheel_loads(m, g.cg_to_front_axle, g.cg_to_rear_axle, t, g.cg_height, gz, -gx, -gy)
    fx_sum, fy_sum, mz = 0, 0, 0
    side = [0, 0]  # traction + rolling resistance on each side's rims, N (left, right)
    for i, ((xi, yi), n) in enumerate(zip(vehicle.wheel_positions(), loads)):
        ui = ul if yi > 0 else ur
        sx = vx - w * yi - ui
        sy = vy + w * xi
        den = ca.sqrt((mux * sx) ** 2 + (muy * sy) ** 2 + (mux * EPS) ** 2)
        fx = -n * mux * mux * sx / den
        fy = -n * muy * muy * sy / den
        frr = -fr * n * ca.tanh(ui / EPS)
        fx_sum += fx + frr
        fy_sum += fy
        mz += xi * fy - yi * (fx + frr)
        side[0 if yi > 0 else 1] += fx + frr
    u_dot_l = (u[0] - ul) / wheel_lag
    u_dot_r = (u[1] - ur) / wheel_lag
    xdot = ca.vertcat(vx * ca.cos(th) - vy * ca.sin(th), vx * ca.sin(th) + vy * ca.cos(th), w,
                      fx_sum / m + gx + w * vy, fy_sum / m + gy - w * vx, mz / izz,
                      u_dot_l, u_dot_r)
    j = vehicle.motor.side_inertia / r ** 2 if vehicle.motor else 0.0  # kg, J / r²
    tau = ca.vertcat(r * (side[0] + j * u_dot_l), r * (side[1] + j * u_dot_r))
    names = ("x", "y", "yaw", "vx", "vy", "wz", "rim_left", "rim_right")
    return (ca.Function("f", [x, u], [xdot]), 8, names, ca.Function("torque", [x, u], [tau]))


def motor_envelope(vehicle):
    """``(τ_s, u₀, τ_i)``: stall side torque ``n K_t G V / R`` (N·m), no-load rim speed
    ``V r / (K_t G)`` (m/s) and current-limited side torque ``n K_t G i_max`` (N·m) of the
    ``[motor]`` table (:func:`skidsteer.physics.drive.motor_side_torque`, lossless form); the
    ``[drive]`` envelope where there is no motor table."""
    mo = vehicle.motor
    if mo is None:
        return vehicle.drive.max_side_torque, vehicle.drive.no_load_speed, \
            vehicle.drive.max_side_torque
    ktg = mo.torque_constant * mo.gear_ratio
    n = mo.motors_per_side
    return (n * ktg * mo.battery_voltage / mo.winding_resistance,
            mo.battery_voltage * vehicle.geometry.wheel_radius / ktg, n * ktg * mo.current_limit)


class MPC:
    """The controller of the module docstring.

    Parameters
    ----------
    vehicle, terrain : what the internal model knows (the plant's, by default the preset
        on flat ground). internal_model : :data:`INTERNAL_MODELS`. rate : Hz (must equal the
        loop's). horizon : s. chi, x_icr : the ``icr`` model's constants.
    rim_speed_limit : m/s bound on the commanded rim speeds (default the vehicle's).
    weights : ``q_p`` (1/m²), ``q_θ`` (1/rad²), ``r_Δ`` (s²/m²), defaults 10, 1, 2.
    rim_acceleration : m/s², the constraint on the commanded rims' change.
    codegen : compile the NLP to C (None: where a compiler is found; True: required).
    nlp_solver : ``ipopt`` or ``sqpmethod`` (None: per model, module docstring).
    imposed : the plant's rim speeds are imposed (``wheel_mode="speed"``): the ``dynamic``
        model's rims then follow their commands within :data:`IMPOSED_WHEEL_LAG` and the
        motor envelope is dropped (no motor), so it predicts the sliding that imposed rims
        cause (on a slope, the downhill slide) rather than a PI loop's lag and limits.
    """

    command = "wheel_speed"
    name = "mpc"

    def __init__(self, vehicle=None, terrain=None, internal_model: str = "dynamic",
                 rate: float = 10.0, horizon: float = 2.0, chi: float = 1.0,
                 x_icr: float = 0.0, rim_speed_limit: float | None = None,
                 q_position: float = 10.0, q_heading: float = 1.0, r_rate: float = 2.0,
                 max_iter: int = 30, imposed: bool = False,
                 rim_acceleration: float = RIM_ACCELERATION, codegen: bool | None = None,
                 nlp_solver: str | None = None):
        from ..vehicle import pioneer3at

        ca = _casadi()
        self.vehicle = vehicle or pioneer3at()
        self.terrain = terrain or FLAT
        self.internal = internal_model
        self.command = "cmd_vel" if internal_model == "unicycle" else "wheel_speed"
        self.dt = 1.0 / rate
        self.n = round(horizon * rate)
        if self.n < 1:
            raise ParameterError(f"horizon = {horizon!r} s: must hold at least one interval")
        self.u_max = rim_speed_limit or speed_limit(self.vehicle)
        f, nx, self.state_names, torque = build_internal_model(
            internal_model, self.vehicle, self.terrain, chi, x_icr,
            IMPOSED_WHEEL_LAG if imposed else WHEEL_LAG)
        self.nx = nx
        n, dt = self.n, self.dt
        X = ca.SX.sym("X", nx, n + 1)
        U = ca.SX.sym("U", 2, n)
        P = ca.SX.sym("P", nx + 2 + 3 * n)  # x0, u_prev, then (x_r, y_r, θ_r) per step
        x0, u_prev = P[:nx], P[nx:nx + 2]
        cost, g, lbg, ubg = 0, [X[:, 0] - x0], [0.0] * nx, [0.0] * nx
        Z = []  # backward-Euler substep states (dynamic model)
        tau_s, u0, tau_i = motor_envelope(self.vehicle)
        for k in range(n):
            xk, uk = X[:, k], U[:, k]
            if torque is None:
                k1 = f(xk, uk)
                k2 = f(xk + dt / 2 * k1, uk)
                k3 = f(xk + dt / 2 * k2, uk)
                k4 = f(xk + dt * k3, uk)
                g.append(X[:, k + 1] - (xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
                lbg += [0.0] * nx
                ubg += [0.0] * nx
            else:
                h = dt / SUBSTEPS
                prev = xk
                for j in range(SUBSTEPS):
                    nxt = X[:, k + 1] if j == SUBSTEPS - 1 else ca.SX.sym(f"z{k}_{j}", nx)
                    if j < SUBSTEPS - 1:
                        Z.append(nxt)
                    g.append(nxt - prev - h * f(nxt, uk))
                    lbg += [0.0] * nx
                    ubg += [0.0] * nx
                    prev = nxt
                tq = torque(X[:, k + 1], uk)
                for s_ in range(0 if imposed else 2):  # an ideal speed source: no envelope
                    rim = X[6 + s_, k + 1]
                    g += [tq[s_] - tau_s * (1 - rim / u0), tq[s_] + tau_s * (1 + rim / u0)]
                    lbg += [-ca.inf, 0.0]
                    ubg += [0.0, ca.inf]
                    g.append(tq[s_])
                    lbg.append(-tau_i)
                    ubg.append(tau_i)
            ref = P[nx + 2 + 3 * k: nx + 5 + 3 * k]
            xn = X[:, k + 1]
            cost += q_position * ((xn[0] - ref[0]) ** 2 + (xn[1] - ref[1]) ** 2)
            cost += q_heading * 2 * (1 - ca.cos(xn[2] - ref[2]))
            du = uk - (u_prev if k == 0 else U[:, k - 1])
            cost += r_rate * ca.sumsqr(du)
            g.append(du)  # the rims' acceleration limit, m/s per interval
            lbg += [-rim_acceleration * dt] * 2
            ubg += [rim_acceleration * dt] * 2
        w = ca.vertcat(ca.vec(X), ca.vec(U), *[ca.vec(z) for z in Z])
        self._nz = sum(z.numel() for z in Z)
        nlp = {"x": w, "f": cost, "g": ca.vertcat(*g), "p": P}
        if nlp_solver is None:  # the faster (benchmarks/bench_control.py --speed)
            nlp_solver = "sqpmethod"
        if nlp_solver not in NLP_SOLVERS:
            raise ParameterError(f"nlp_solver = {nlp_solver!r}: must be one of "
                                 f"{list(NLP_SOLVERS)}")
        ipopt_opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                      "ipopt.max_iter": max_iter, "ipopt.tol": 1e-6,
                      "ipopt.acceptable_tol": 1e-4, "ipopt.warm_start_init_point": "yes",
                      "ipopt.mu_init": 1e-3}
        if nlp_solver == "ipopt":
            opts = ipopt_opts
            self._rescue = None
        else:
            opts = {"qpsol": "qrqp", "qpsol_options": {"print_iter": False,
                                                      "print_header": False,
                                                      "error_on_fail": False,
                                                      "max_iter": QP_MAX_ITER},
                    "print_header": False, "print_iteration": False, "print_status": False,
                    "print_time": False, "max_iter": max_iter, "error_on_fail": False}
            # where SQP fails (cold starts far from a solution), IPOPT solves the same NLP
            self._rescue = ca.nlpsol("mpc_rescue", "ipopt", nlp, ipopt_opts)
        self.nlp_solver = nlp_solver
        self.rescued = 0
        self.solver = ca.nlpsol("mpc", nlp_solver, nlp, opts)
        self.codegen = False
        if codegen or codegen is None:
            compiled = compile_solver(self.solver, nlp, opts, nlp_solver)
            if compiled is None and codegen:
                raise ParameterError("codegen = True: no C compiler (gcc, cc or $CC) found")
            if compiled is not None:
                self.solver, self.codegen = compiled, True
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        nw = w.numel()
        self.lbw, self.ubw = -np.inf * np.ones(nw), np.inf * np.ones(nw)
        iu = nx * (n + 1)
        self.lbw[iu:iu + 2 * n] = -self.u_max
        self.ubw[iu:iu + 2 * n] = self.u_max
        self._iu = iu
        self.rim_acceleration = float(rim_acceleration)
        self.statuses: list[str] = []
        self.failures: list[dict] = []
        self.reset(None, self.vehicle)

    def reset(self, reference, vehicle) -> None:
        self._w0 = None
        self._lam_x = self._lam_g = None
        self._u_prev = np.zeros(2)
        self._plan = None  # the last successful plan's inputs, (N, 2) m/s
        self.statuses = []
        self.failures = []

    def _fallback(self):
        """The safe input after a failed solve: the last good plan's next step (it kept the
        constraints under the prediction then), else the previous input brought towards
        rest within the rim acceleration limit."""
        if self._plan is not None and len(self._plan) > 1:
            self._plan = self._plan[1:]
            return self._plan[0].copy()
        step = self.rim_acceleration * self.dt
        return np.sign(self._u_prev) * np.maximum(np.abs(self._u_prev) - step, 0.0)

    def _x0(self, obs):
        r = self.vehicle.geometry.wheel_radius
        base = [obs.x, obs.y, obs.yaw]
        if self.nx == 3:
            return np.array(base)
        return np.array(base + [obs.vx, obs.vy, obs.wz, obs.omega_left * r,
                                obs.omega_right * r])

    def __call__(self, obs, ref):
        n, nx = self.n, self.nx
        x0 = self._x0(obs)
        rp = np.array([ref.at(obs.t + (k + 1) * self.dt)[:3] for k in range(n)])
        # unwrap the reference heading next to the observed one
        rp[:, 2] = obs.yaw + np.unwrap(rp[:, 2] - obs.yaw
                                       - 2 * math.pi * np.round((rp[0, 2] - obs.yaw)
                                                                / (2 * math.pi)))
        p = np.concatenate([x0, self._u_prev, rp.ravel()])
        if self._w0 is None:
            xs = np.tile(x0, (n + 1, 1))
            xs[1:, :3] = rp
            w0 = np.concatenate([xs.ravel(), np.tile(self._u_prev, n),
                                 np.tile(x0, self._nz // nx if nx else 0)])
            kw = {}
        else:
            w0, kw = self._w0, {"lam_x0": self._lam_x, "lam_g0": self._lam_g}
        sol = self.solver(x0=w0, p=p, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg,
                          **kw)
        stats = self.solver.stats()
        w = np.array(sol["x"]).ravel()
        if self._rescue is not None and not (stats["success"] and np.all(np.isfinite(w))):
            sol = self._rescue(x0=w0, p=p, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg,
                               ubg=self.ubg)
            stats = self._rescue.stats()
            w = np.array(sol["x"]).ravel()
            self.rescued += 1
        self.statuses.append(stats["return_status"])
        finite = bool(np.all(np.isfinite(w)))
        if finite:  # the iterate warm-starts the next call, converged or not
            iu = self._iu
            X = w[:iu].reshape(n + 1, nx)
            U = w[iu:iu + 2 * n].reshape(n, 2)
            Z = w[iu + 2 * n:]
            # shift by one interval for the next call's warm start
            Xs = np.vstack([X[1:], X[-1:]])
            Us = np.vstack([U[1:], U[-1:]])
            self._w0 = np.concatenate([Xs.ravel(), Us.ravel(), Z])
            self._lam_x = np.array(sol["lam_x"]).ravel()
            self._lam_g = np.array(sol["lam_g"]).ravel()
        else:
            self._w0 = self._lam_x = self._lam_g = None  # cold start from the observation
        if not stats["success"] or not finite:
            u = self._fallback()
            self.failures.append({"t_s": float(obs.t), "status": stats["return_status"],
                                  "applied": [float(u[0]), float(u[1])]})
            self._u_prev = u
            return self._out(u)
        self._u_prev = U[0].copy()
        self._plan = U.copy()
        return self._out(U[0])

    def _out(self, u):
        """The command of rims ``u`` (m/s): themselves, or the unicycle's ``(v, ω)``."""
        if self.command == "cmd_vel":
            return (0.5 * float(u[0] + u[1]),
                    float(u[1] - u[0]) / self.vehicle.geometry.track)
        return float(u[0]), float(u[1])


def _cache_dir() -> str:
    import os

    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "skidsteer", "mpc")


CFLAGS = ("-O1", "-shared", "-fPIC")


def compile_solver(solver, nlp, opts, plugin: str = "ipopt"):
    """``solver``'s NLP functions (cost, constraints and their derivatives, the model
    inside them) generated as C by CasADi's code generator, compiled with the machine's C
    compiler (``$CC``, gcc or cc; :data:`CFLAGS`) and loaded back as an IPOPT ``nlpsol``
    on the shared library (CasADi loads it through ``casadi.external``). The library is
    cached in ``$XDG_CACHE_HOME/skidsteer/mpc`` (default ``~/.cache``) under the SHA-256 of
    its source and flags, written atomically. None where there is no compiler."""
    import hashlib
    import os
    import shutil
    import subprocess
    import tempfile

    ca = _casadi()
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc or not shutil.which(cc):
        return None
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator("mpc_nlp.c", {"with_header": False})
        cg.add(ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]], ["x", "p"],
                           ["f", "g"]))  # the oracle nlpsol looks for
        for name in solver.get_function():  # the derivatives the plugin asks for
            cg.add(solver.get_function(name))
        cg.generate(tmp + os.sep)
        src = os.path.join(tmp, "mpc_nlp.c")
        with open(src, "rb") as f:
            key = hashlib.sha256(f.read() + " ".join(CFLAGS).encode()).hexdigest()[:20]
        cache = _cache_dir()
        so = os.path.join(cache, f"mpc_{key}.so")
        if not os.path.exists(so):
            os.makedirs(cache, exist_ok=True)
            part = os.path.join(tmp, "mpc_nlp.so")
            run = subprocess.run([cc, *CFLAGS, src, "-o", part, "-lm"], capture_output=True,
                                 text=True, check=False)
            if run.returncode != 0:
                raise RuntimeError(f"compiling the MPC's generated C failed ({cc}): "
                                   f"{run.stderr[-2000:]}")
            tmp_so = so + f".{os.getpid()}.tmp"
            shutil.copyfile(part, tmp_so)
            os.replace(tmp_so, so)
    return ca.nlpsol("mpc", plugin, so, opts)

