"""simulate(): run a model over a scenario on a backend; a thin dispatcher.

Models (:data:`skidsteer.models.MODELS`): ``"coulomb"`` (the thesis's chapter 3 with one
friction circle per contact), ``"slip"`` (wheel spin, friction laws, DC motor, PI speed loop)
and ``"thesis-listing"`` (the appendix listing as printed). Backends
(:mod:`skidsteer.backends`): ``"scipy"`` (the reference), ``"compiled"`` (the same model
compiled with numba) and ``"mujoco"`` (a multibody cross-check generated from the vehicle).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from . import models as _models
from .backends import BACKENDS, SimulationError, compiled_method
from .models.options import ModelOptions
from .physics.terrain import Plane
from .scenarios import InitialState, Scenario, check_run_size, positive_seconds, prepare_run
from .trajectory import Trajectory
from .vehicle import ParameterError, Vehicle

MODELS = _models.MODELS

__all__ = ["BACKENDS", "MODELS", "SimulationError", "simulate"]


def simulate(vehicle: Vehicle | None = None, scenario: Scenario | str | None = None, *,
             inputs=None, terrain: Plane | None = None, duration: float | None = None,
             initial: InitialState | None = None, model: str = "coulomb",
             method: str | None = None, rtol: float | None = None, atol: float | None = None,
             dt: float = 1e-3, output_dt: float = 0.01, stop_on_liftoff: bool = False,
             stop: Callable[[float, dict[str, float]], float] | None = None,
             options: ModelOptions | None = None, max_evaluations: int | None = None,
             backend: str = "scipy") -> Trajectory:
    """Simulate a vehicle over a scenario (or explicit inputs, terrain, duration).

    Parameters
    ----------
    vehicle : Vehicle, default the Pioneer 3-AT preset.
    scenario : Scenario or its registered name; its inputs, terrain, duration, initial state
        and drive overrides are used unless given explicitly below.
    inputs : side commands (:mod:`skidsteer.physics.drive`), one of four input modes:

        * ``"torque"``: side torques, N·m: ConstantTorque, PiecewiseTorque, SampledTorque
          (a CSV time series, :func:`~skidsteer.physics.drive.read_torque_csv`);
        * ``"hold"``: Hold, the wheels locked (no command);
        * ``"speed"``: PrescribedSpeed, rim speeds ``ω r`` in m/s imposed by an ideal source
          (how the thesis drove ADAMS);
        * ``"pid"``: SpeedCommand, rim speeds in m/s tracked by the PI wheel-speed loop
          through the motor limits.

        The trajectory's command columns are named by mode (``tau_left_cmd`` N·m;
        ``rim_left_cmd`` m/s; none under ``"hold"``: :data:`skidsteer.trajectory.
        COMMAND_COLUMNS`), and ``current_left``/``current_right`` are NaN where no motor
        model runs (``coulomb``; ``"hold"``, ``"speed"``).
    terrain : any :class:`~skidsteer.physics.terrain.Terrain` (default flat; other than a plane with one
        µ, model ``"body3d"`` only).
    duration : s. initial : :class:`~skidsteer.scenarios.InitialState`.
    model : one of four (:mod:`skidsteer.models`):

        * ``"coulomb"``: the thesis's chapter 3 made Coulomb-consistent (massless wheels, the
          torque envelope); modes ``"torque"``, ``"hold"``, ``"speed"``, ``"pid"``;
        * ``"slip"``: wheel inertia and spin, the ``[contact]`` friction law, the DC motor
          and PI loop (needs ``[contact]`` and ``[motor]``); modes ``"torque"``,
          ``"hold"``, ``"speed"``, ``"pid"``;
        * ``"thesis-listing"``: the appendix MATLAB listing as printed; ``"torque"`` only;
        * ``"body3d"``: ``slip``'s tyres and drive on a 6-DOF chassis on any terrain (the
          others need one plane with one µ); modes ``"torque"``, ``"hold"``, ``"speed"``,
          ``"pid"``.
    method : scipy backend: a solve_ivp method name or ``"RK4"`` (fixed step ``dt``, s);
        compiled backend: ``"RK45"``, ``"ROS"`` (Rosenbrock, stiff), ``"ode45"`` (GNU Octave's
        rules) or ``"RK4"`` (guarded fixed step). Default per model and input mode
        (``Model.method_for``): RK45, ode45's pair; LSODA (compiled: ROS) for ``slip`` under
        torque or PI drive, whose wheel spin is stiff inside the smoothing band, for a
        vehicle whose treads lag or dig in, whose contacts stay in that band, and for
        prescribed rim speeds that differ between the sides (a slow turn creeps in it).
    rtol, atol : adaptive tolerances (default per model).
    output_dt : spacing of the returned samples, s.
    stop_on_liftoff : end the run when a wheel's load reaches zero (tip-over onset); otherwise
        lift-off intervals are listed in ``Trajectory.events``.
    stop : ``f(t, named_state) -> float``; the run ends when it falls through zero.
    options : :class:`~skidsteer.models.ModelOptions` (smoothing ε, stick time constant).
    max_evaluations : right-hand-side calls after which the solver counts as stalled
        (default 100,000 per 5 s simulated; with the model's default method, the model's
        own cap where it has one: the listing's 20 million under Octave's ode45).
    backend : ``"scipy"`` (reference), ``"compiled"`` (numba; extra ``skidsteer[fast]``) or
        ``"mujoco"`` (extra ``skidsteer[mujoco]``; takes the vehicle, scenario, inputs,
        terrain, duration, initial state, model and ``output_dt``).

    Raises
    ------
    ParameterError
        Bad arguments. SimulationError: the integration failed.
    """
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ParameterError(f"backend = {backend!r}: must be one of {list(BACKENDS)}")
    if vehicle is not None and not isinstance(vehicle, Vehicle):
        raise ParameterError(f"vehicle = {vehicle!r}: must be a skidsteer.Vehicle (read a "
                             "file with skidsteer.vehicle.load)")
    if method is not None and not isinstance(method, str):
        raise ParameterError(f"method = {method!r}: must be a method name (a string)")
    for name, tol in (("rtol", rtol), ("atol", atol)):
        if tol is not None and (isinstance(tol, bool) or not isinstance(tol, (int, float))
                                or not 0 < tol < math.inf):
            raise ParameterError(f"{name} = {tol!r}: must be a positive finite number")
    if max_evaluations is not None and (isinstance(max_evaluations, bool)
                                        or not isinstance(max_evaluations, int)
                                        or max_evaluations < 1):
        raise ParameterError(f"max_evaluations = {max_evaluations!r}: must be a whole number "
                             ">= 1")
    m = _models.get(model)
    run = prepare_run(vehicle, scenario, inputs, terrain, duration, initial)
    positive_seconds(output_dt, "output_dt")
    positive_seconds(dt, "dt")
    mode = run.inputs.mode
    if mode not in m.modes:
        raise ParameterError(
            f"inputs: {run.inputs.describe()!r} (mode {mode!r}) is not available in model "
            f"{model!r}, which takes {list(m.modes)}")
    m.check_mode(run.vehicle, mode)
    if backend == "mujoco":
        given = {"method": method is not None, "rtol": rtol is not None,
                 "atol": atol is not None, "options": options is not None,
                 "stop": stop is not None, "stop_on_liftoff": stop_on_liftoff}
        bad = [k for k, v in given.items() if v]
        if bad:
            raise ParameterError(f"backend = 'mujoco': {bad[0]} applies to the scipy and "
                                 "compiled backends only")
        from .backends.mujoco import DRIVE_FOR_MODEL, simulate_mujoco

        if model not in DRIVE_FOR_MODEL:
            raise ParameterError(f"backend = 'mujoco': model = {model!r} has no MuJoCo drive "
                                 f"law; use one of {sorted(DRIVE_FOR_MODEL)}")
        check_run_size(run.duration, output_dt)
        return simulate_mujoco(run.vehicle, run.scenario, inputs=run.inputs,
                               terrain=run.terrain, duration=run.duration,
                               initial=run.initial, output_dt=output_dt,
                               drive=DRIVE_FOR_MODEL[model])
    params = m.params(run.vehicle, run.terrain, options)
    if method is None:
        method = m.method_for(mode, run.vehicle, run.inputs)
        if backend == "compiled":
            method = compiled_method(method)
        if max_evaluations is None:  # a model's own cap goes with its own method
            max_evaluations = getattr(m, "max_evaluations", None)
    check_run_size(run.duration, output_dt, dt, method)
    rtol = m.tolerances[0] if rtol is None else rtol
    atol = m.tolerances[1] if atol is None else atol
    kw = {"method": method, "rtol": rtol, "atol": atol, "dt": dt, "output_dt": output_dt,
          "stop_on_liftoff": stop_on_liftoff, "stop": stop, "max_evaluations": max_evaluations,
          "options": options}
    if backend == "compiled":
        from .backends import compiled

        return compiled.run_model(m, run, params, **kw)
    from .backends import scipy as _scipy

    return _scipy.run_model(m, run, params, **kw)
