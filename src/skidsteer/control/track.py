"""One tracking run as the CLI and the benchmark run it (:func:`track`): a plant, the
steady turns it can hold, a speed profile under them, a controller, the closed loop.

Choices (stated once, here): under the PI loop (``wheel_mode="pid"``) the speed profile is
capped by :func:`skidsteer.control.limits.turn_limits` of the controller's vehicle, the
terrain and the model (MuJoCo runs the slip model's drive laws, so it gets the slip model's
table; with ``mismatch`` or ``plant_vehicle`` the plant differs from it): straights
run at the requested speed wherever the motor makes it, turns slow down to the largest steady
speed that leaves :data:`~skidsteer.control.limits.TORQUE_HEADROOM` of the motor's torque to
the feedback. χ and the ICR offset of the cmd_vel mapping, Kozłowski's and Caracciolo's x₀
and the MPC's ``icr`` model are the table's, medians over the path's turning samples.
With imposed rims (``speed``) or the unicycle there is no motor: the profile keeps the outer
rim under the vehicle's rim-speed limit (:func:`~skidsteer.control.paths.speed_limit`).
Caracciolo's law gets the rim-speed limit as its speed limit and the yaw rate of both rims
at it as its ω limit; the MPC with imposed rim speeds gets ``imposed=True``.
"""

from __future__ import annotations

import math

from ..physics.terrain import Plane
from ..vehicle import Vehicle, pioneer3at
from .controllers import make
from .limits import steady_feedforward, turn_limits
from .loop import TrackingResult, run_closed_loop
from .paths import named, speed_limit, time_parametrise
from .plant import make_plant

MAX_CONTROL_CALLS = 1_000_000
"""Controller calls one tracking run may make (``duration × rate``): each integrates one hold
of the plant (a millisecond or more), so a million is a quarter of an hour or more; a larger
run is refused before any work, naming what would be allowed."""


def check_size(duration, rate, output_dt) -> None:
    """Refuse a tracking run whose controller calls (``duration × rate``) exceed
    :data:`MAX_CONTROL_CALLS` or whose samples exceed
    :data:`skidsteer.scenarios.MAX_SAMPLES`, before anything runs (``duration`` None: the
    rate alone is checked)."""
    from ..scenarios import check_run_size
    from ..vehicle import ParameterError

    for nm, v, unit in (("rate", rate, "Hz"), ("duration", duration, "s")):
        if v is None and nm == "duration":
            continue
        if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                       and v > 0):
            raise ParameterError(f"{nm} = {v!r} {unit}: must be positive and finite")
    if duration is None:
        return
    calls = duration * rate
    if calls > MAX_CONTROL_CALLS:
        raise ParameterError(
            f"duration = {duration:g} s at rate = {rate:g} Hz: {calls:.3g} controller calls "
            f"exceed the limit of {MAX_CONTROL_CALLS:,}; allowed: duration x rate <= "
            f"{MAX_CONTROL_CALLS:,} (e.g. rate <= {MAX_CONTROL_CALLS / duration:.3g} Hz)")
    check_run_size(duration, output_dt)

def track(path: str = "lemniscate", controller: str = "kanayama", *,
          internal_model: str | None = None, model: str = "slip", slope_deg: float = 0.0,
          uphill_deg: float = 90.0, speed: float = 0.5, duration: float | None = None,
          vehicle: Vehicle | None = None, backend: str = "scipy", rate: float = 10.0,
          output_dt: float | None = None, wheel_mode: str = "pid", retime: bool = False,
          mismatch: float = 1.0, plant_vehicle: Vehicle | None = None,
          estimator: bool = False, sensor=None, feedforward: bool = True,
          progress=None) -> TrackingResult:
    """Run ``controller`` along ``path`` (a built-in shape or a waypoint CSV) on ``model``.

    ``duration`` defaults to two laps' time of a closed path (the second lap is faster, with
    no start from rest, so the steady state, after the first lap, covers a little more than
    a whole lap) or the profile's end for an open one. ``internal_model`` is the MPC's
    (``unicycle``, ``icr``, ``dynamic``). ``output_dt`` defaults to 0.05 s, or the control
    period where the controller runs faster than 20 Hz. Other arguments as
    :func:`~skidsteer.control.loop.run_closed_loop` and
    :func:`~skidsteer.control.paths.time_parametrise`; ``progress(done, total, what)`` is
    called after each hold interval.

    ``mismatch`` multiplies the plant's friction coefficients (tyre µ and the contact's
    lateral µ) while the controller, the profile and the MPC keep the vehicle's own;
    ``plant_vehicle`` instead gives the plant a whole other vehicle (a second vehicle file).
    ``retime`` follows the path rather than the clock (:mod:`skidsteer.control.loop`).
    ``estimator``: the controller sees :class:`~skidsteer.control.estimate.IcrEkf`'s
    estimate (started at the table's χ and ICR offset) instead of the sensor's observation;
    ``sensor``: :class:`~skidsteer.control.observe.Sensor` (default perfect).
    ``feedforward``: cmd_vel controllers get the steady turn along the path
    (:func:`~skidsteer.control.limits.steady_feedforward` of the controller's vehicle,
    terrain and model: course frame and rim speeds); False: the unicycle's view and the
    ``χ`` mapping (what issue 12's loop did).
    """
    from ..vehicle import ParameterError

    vehicle = vehicle or pioneer3at()
    if output_dt is None and isinstance(rate, (int, float)) and rate > 0:
        output_dt = min(0.05, 1.0 / rate)
    check_size(duration, rate, output_dt)
    if internal_model is not None and controller != "mpc":
        raise ParameterError(f"internal_model = {internal_model!r}: applies to controller "
                             f"'mpc' only, not {controller!r}")
    terrain = Plane.from_degrees(slope_deg, uphill_deg)
    if isinstance(mismatch, bool) or not (isinstance(mismatch, (int, float))
                                          and math.isfinite(mismatch) and mismatch > 0):
        raise ParameterError(f"mismatch = {mismatch!r}: the plant's friction factor must be "
                             "positive and finite")
    pv = plant_vehicle or vehicle
    if mismatch != 1.0:
        ch = {"tyre.friction_coefficient": pv.tyre.friction_coefficient * mismatch}
        if pv.contact is not None:
            ch["contact.lateral_friction_coefficient"] = (
                pv.contact.lateral_friction_coefficient * mismatch)
        pv = pv.with_changes(**ch)
    plant = make_plant(pv, terrain, model=model, backend=backend)
    geom = named(path)
    table = None
    chi, x_icr = 1.0, 0.0
    if model != "unicycle":
        table = turn_limits(vehicle, terrain, "slip" if backend == "mujoco" else model)
        chi, x_icr = table.path_medians(geom)
    limit = speed_limit(vehicle)
    kw = {"limits": table} if wheel_mode == "pid" else {}
    if duration is None:  # one lap (closed) or the whole path (open), from rest
        first = time_parametrise(geom, vehicle, speed, 1.0, chi=chi, **kw).duration
        duration = 2.0 * first if geom.closed else first
        check_size(duration, rate, output_dt)
    ref = time_parametrise(geom, vehicle, speed, duration, chi=chi, **kw)
    ckw = {}
    if controller == "kozlowski":
        ckw["x0"] = x_icr
    if controller == "caracciolo":
        ckw["x0"] = x_icr
        ckw["rate"] = rate
        ckw["w_max"] = 2.0 * limit / (chi * vehicle.geometry.track)  # both rims at the limit
        ckw["v_max"] = limit
    if controller == "mpc":
        ckw.update(vehicle=vehicle, terrain=terrain, internal_model=internal_model or "dynamic",
                   rate=rate, chi=chi, x_icr=x_icr, rim_speed_limit=limit,
                   imposed=wheel_mode == "speed")
    ctl = make(controller, **ckw)
    ff = None
    if (feedforward and table is not None and ctl.command == "cmd_vel"
            and getattr(ctl, "feedforward", "course")):
        ff = steady_feedforward(ref, vehicle, terrain, "slip" if backend == "mujoco" else model,
                                chi)
    ekf = None
    if estimator:
        from .estimate import IcrEkf

        ekf = IcrEkf(vehicle, chi=chi, x_icr=x_icr)
    res = run_closed_loop(ctl, ref, plant, duration=duration, rate=rate, output_dt=output_dt,
                          wheel_mode=wheel_mode, wheel_separation_multiplier=chi,
                          rim_speed_limit=limit, retime=retime, sensor=sensor,
                          estimator=ekf, feedforward=ff, progress=progress)
    if ekf is not None and ekf.history:
        res.settings.update({"estimated_chi": ekf.history[-1][1],
                             "estimated_x_icr_m": ekf.history[-1][2]})
    res.settings.update({"chi": chi, "x_icr_m": x_icr, "friction_mismatch": mismatch,
                         "plant_vehicle": pv.name,
                         "internal_model": internal_model if controller == "mpc" else None})
    return res
