"""Calibration: identifiable coordinates, intervals, multi-start, bad requests, predictive mode."""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.cli import main
from skidsteer.workflows import calibrate, predict

# Small, fast fits: 2 grid points per parameter, 2 local fits, a step tolerance of 0.1 % in
# ln p (two orders below the intervals the assumed σ allows, which are several percent)
FAST = {"starts_per_parameter": 2, "local_fits": 2, "xtol": 1e-3}
MOTOR = ("no_load_speed_motor", "stall_torque")


def test_equal_no_load_speed_and_stall_torque_give_the_same_runs(p3at):
    """The identifiability claim of skidsteer.workflows.calibrate: two motors with different V, Kt, R
    (and a current limit with the same torque n Kt G i_max) but the same v₀ = V r/(Kt G) and
    τ_s = n Kt G V/R drive identical runs, so the runs cannot tell V from Kt."""
    a = p3at
    mo = a.motor
    k = 1.3  # Kt scaled by 30 %
    b = a.with_changes(**{"motor.torque_constant": mo.torque_constant * k,
                          "motor.battery_voltage": mo.battery_voltage * k,
                          "motor.winding_resistance": mo.winding_resistance * k * k,
                          "motor.current_limit": mo.current_limit / k})
    for n in MOTOR:
        assert calibrate.PARAMETERS[n].value(b) == pytest.approx(
            calibrate.PARAMETERS[n].value(a), rel=1e-12)
    for run in ("straight", "incline"):
        qa = calibrate.simulate_quantity(a, run, "slip")
        qb = calibrate.simulate_quantity(b, run, "slip")
        # the equations are the same up to round-off; 1e-6 leaves room for the adaptive
        # integrator choosing its steps on slightly different floating-point values
        assert qb == pytest.approx(qa, rel=1e-6)


def test_motor_coordinates_set_voltage_then_resistance(p3at):
    v = calibrate.with_values(p3at, {"stall_torque": 12.0, "no_load_speed_motor": 1.25})
    mo, r = v.motor, v.geometry.wheel_radius
    assert mo.torque_constant == p3at.motor.torque_constant  # the datasheet Kt is held
    assert mo.battery_voltage * r / (mo.torque_constant * mo.gear_ratio) == pytest.approx(1.25)
    assert (mo.motors_per_side * mo.torque_constant * mo.gear_ratio * mo.battery_voltage
            / mo.winding_resistance) == pytest.approx(12.0)


def test_covariance_of_a_known_jacobian():
    cov = calibrate.covariance_from(np.array([[2.0, 0.0], [0.0, 4.0], [0.0, 0.0]]))
    assert np.allclose(cov, np.diag([0.25, 0.0625]))
    # a parameter no run depends on is undetermined: infinite variance, not a number
    cov = calibrate.covariance_from(np.array([[2.0, 0.0], [1.0, 0.0]]))
    assert cov[0, 0] == pytest.approx(1 / 5) and math.isinf(cov[1, 1])


def test_synthetic_round_trip_recovers_the_truth_within_the_interval(p3at, fast_backend):
    """Simulate with known v₀ and τ_s, perturb the straight target by one σ, and fit back from
    the uncalibrated vehicle: the truth must lie inside the fitted 95 % intervals (a one-σ
    error in one run moves each parameter by at most one standard deviation), and the fit
    must meet the perturbed targets. Truth and fit on one backend (``fast_backend``)."""
    truth = {"no_load_speed_motor": 1.15, "stall_torque": 12.0}
    runs = ("straight", "incline")
    true_vehicle = calibrate.with_values(p3at, truth)
    targets = {r: calibrate.simulate_quantity(true_vehicle, r, "slip", fast_backend)
               for r in runs}
    targets["straight"] += calibrate.SIGMA["straight"]
    start = predict.uncalibrated(p3at)
    fit = calibrate.calibrate(start, MOTOR, runs, targets=targets, backend=fast_backend,
                              **FAST)
    assert fit.backend == fast_backend
    assert not fit.at_bound
    # two equations, two unknowns: the residual vanishes to the solver's tolerance (0.05 %:
    # the 0.1 % step tolerance times sensitivities below one)
    assert max(abs(e) for e in fit.residuals_percent.values()) < 0.05
    for n, v in truth.items():
        lo, hi = fit.interval[n]
        assert lo < v < hi, (n, lo, v, hi)
        # and not by a vacuous interval: narrower than a factor 1.5 either way
        assert hi / lo < 1.5 ** 2
    assert fit.starts == 1 + 2 ** 2 and 1 <= fit.starts_at_best <= fit.local_fits
    assert -1 < fit.correlation[0, 1] < 1 and fit.correlation[0, 0] == pytest.approx(1)


def test_bad_calibration_requests(p3at):
    with pytest.raises(ss.ParameterError, match="backend = 'mujoco'"):
        calibrate.simulate_quantity(p3at, "straight", "slip", "mujoco")
    with pytest.raises(ss.ParameterError, match="friction_coefficient"):
        calibrate.calibrate(p3at, ["friction_coefficient"], ["straight"])
    with pytest.raises(ss.ParameterError, match="'figure8' is not a measured run"):
        calibrate.calibrate(p3at, ["stall_torque"], ["figure8"])
    with pytest.raises(ss.ParameterError, match=r"3 parameters .* only 2 run"):
        calibrate.calibrate(p3at, [*MOTOR, "lateral_friction"], ["straight", "curve"])
    with pytest.raises(ss.ParameterError, match="each name at most once"):
        calibrate.calibrate(p3at, ["stall_torque", "stall_torque"], ["straight", "incline"])


def test_cli_rejects_more_unknowns_than_runs_before_writing(tmp_path, capsys):
    out = tmp_path / "fitted.toml"
    code = main(["calibrate", "--fit", "no_load_speed_motor,stall_torque", "--on", "straight",
                 "-o", str(out)])
    assert code == 2 and not out.exists()
    assert "2 parameters" in capsys.readouterr().err


def test_cli_calibrate_prints_interval_and_correlation(tmp_path, capsys, fast_backend):
    out = tmp_path / "fitted.toml"
    assert main(["calibrate", "--fit", "no_load_speed_motor", "--on", "straight",
                 "-o", str(out), "--backend", fast_backend]) == 0
    text = capsys.readouterr().out
    assert "95% interval" in text and "correlation of the fitted parameters" in text
    fitted = ss.load(out)
    # the straight run alone sets v₀ through V; Kt stays at the datasheet value
    assert fitted.motor.torque_constant == ss.pioneer3at().motor.torque_constant


def test_set_toml_values_keeps_comments(tmp_path):
    text = "[motor]\nbattery_voltage = 9.0       # V: calibrated\nspeed_kp = 20.0\n"
    new = calibrate.set_toml_values(text, {"motor.battery_voltage": 10.123456})
    # five significant digits; the comment stays in its column, the other lines untouched
    assert new == "[motor]\nbattery_voltage = 10.123    # V: calibrated\nspeed_kp = 20.0\n"
    assert new.index("#") == text.index("#")
    with pytest.raises(ss.ParameterError, match="contact.shear_modulus: not found"):
        calibrate.set_toml_values(text, {"contact.shear_modulus": 1e-3})


def test_straight_and_incline_predict_the_curve_within_ten_percent(p3at, fast_backend):
    """Issue 4's claim: the motor from the straight and incline runs only (lateral coefficient
    left at the measured µ); the friction-circle law then predicts the curve's marker circle
    (0.78 m measured) within 10 %, and says how uncertain that prediction is. On
    ``fast_backend``: README's table comes from scipy, and the compiled backend is its model
    within 1 mm on these runs (``test_fast.py``), which moves a fit's figures by far less than
    the margins here (the anisotropic all-runs fit below, 2026-12-17: v₀, τ_s, µ_y and the
    fit errors equal to five digits on both backends)."""
    (pred,) = predict.predictive(p3at, laws=("friction-circle",),
                                 sets=(("straight", "incline"),), backend=fast_backend, **FAST)
    assert set(pred.fitted) == set(MOTOR)
    assert abs(pred.predicted_errors["curve"]) < 10.0
    assert pred.predicted_halfwidth["curve"] > 0
    assert "±" in predict.prediction_cells(pred)[4]


@pytest.mark.parametrize("law", ["friction-circle", "anisotropic"])
def test_all_three_runs_fit_inside_the_bounds(p3at, fast_backend, law):
    """The all-runs fit of the predictive table (friction circle: the motor's two parameters
    on three runs; anisotropic: and µ_y) from the uncalibrated start ends strictly inside
    every bound, with a finite interval around each value (on ``fast_backend``, as the test
    above)."""
    # a 3-point grid (28 starts screened): with 2 points per parameter the best-screened
    # starts of the anisotropic law lie in the basin where µ_y runs to its lower bound and the
    # robot spins in place; one local fit from the best of the 28 keeps the test short
    (pred,) = predict.predictive(p3at, laws=(law,), sets=(("straight", "curve", "incline"),),
                                 starts_per_parameter=3, local_fits=1, xtol=1e-6,
                                 backend=fast_backend)
    assert not pred.at_bound
    for name, value in pred.fitted.items():
        p = calibrate.PARAMETERS[name]
        assert p.lower < value < p.upper
        lo, hi = pred.interval[name]
        assert lo is not None and hi is not None and lo < value < hi
    # an effective voltage below the 12 V battery and an ohm-range winding with the datasheet
    # Kt: what a 12 V lead-acid pack behind a motor driver gives
    veh = calibrate.with_values(predict.uncalibrated(p3at), pred.fitted)
    assert 0 < veh.motor.battery_voltage < 12.0 and 0.3 < veh.motor.winding_resistance < 5
    if law == "anisotropic":
        # three parameters, three runs: met within 1 % (the curve's steady-part circle fit
        # starts at a sampled time, so its diameter moves in steps of ~0.3 % with the
        # parameters, where a least-squares fit stalls), with a rubber-on-floor lateral
        # coefficient
        assert all(abs(e) < 1.0 for e in pred.fit_errors.values()), pred.fit_errors
        assert 0.3 < pred.fitted["lateral_friction"] < 1.0
    else:
        # two parameters, three runs: within the 2.6 σ the assumed σ and a χ² on one degree of
        # freedom allow at 99 % (the curve's σ is 2.6 % of 0.78 m: 2.6 σ ≈ 6.7 %)
        assert all(abs(e) < 6.7 for e in pred.fit_errors.values()), pred.fit_errors


def test_shear_law_fit_leaves_the_spin_in_place_branch(p3at, fast_backend):
    """Issue 9, item 5: started at K = 1 cm, where the robot spins in place and the curve
    barely depends on K, a single local fit stalls. The multi-start must find the other
    branch (K of a millimetre or less) and meet the curve within its σ; if K ends on its
    lower bound (the law's Coulomb limit), the bound must be reported and be genuinely
    active: moving K inward must not improve the fit."""
    veh = p3at.with_changes(**{"contact.law": "shear-displacement",
                               "contact.shear_modulus": 0.01})
    start = calibrate.simulate_quantity(veh, "curve", "slip", fast_backend)
    assert start < 0.8 * calibrate.measured_value("curve")  # the start is on the wrong branch
    fit = calibrate.calibrate(veh, ["shear_modulus"], ["curve"], backend=fast_backend, **FAST)
    k = fit.values["shear_modulus"]
    assert k < 4e-3, fit.report()  # below the branch point K ≈ 4–8 mm
    sigma_percent = 100 * calibrate.SIGMA["curve"] / calibrate.measured_value("curve")
    assert abs(fit.residuals_percent["curve"]) < sigma_percent, fit.report()
    if "shear_modulus" in fit.at_bound:
        inward = calibrate.simulate_quantity(
            calibrate.with_values(fit.vehicle, {"shear_modulus": 1.5 * k}), "curve", "slip",
            fast_backend)
        best = fit.targets["curve"] * (1 + fit.residuals_percent["curve"] / 100)
        assert abs(inward - fit.targets["curve"]) >= abs(best - fit.targets["curve"])
    else:
        lo, hi = fit.interval["shear_modulus"]
        assert calibrate.PARAMETERS["shear_modulus"].lower < lo < k < hi
