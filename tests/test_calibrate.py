"""Calibration: round trip on synthetic data, and the issue-4 predictive claims."""

import pytest

import skidsteer as ss
from skidsteer import calibrate, validate


def test_round_trip_recovers_known_motor_constants(p3at):
    truth = p3at.with_changes(**{"motor.winding_resistance": 2.0,
                                 "motor.torque_constant": 0.028})
    targets = {r: calibrate.simulate_quantity(truth, r, "slip") for r in ("straight", "incline")}
    start = p3at.with_changes(**{"motor.winding_resistance": 1.0,
                                 "motor.torque_constant": 0.023})
    fit = calibrate.calibrate(start, ["winding_resistance", "torque_constant"],
                              ["straight", "incline"], targets=targets)
    # two equations, two unknowns, sensitivities well apart (README): 1 % is loose for a
    # solver told xtol 1e-6 but leaves room for the LSODA noise in finite differences
    assert fit.values["winding_resistance"] == pytest.approx(2.0, rel=0.01)
    assert fit.values["torque_constant"] == pytest.approx(0.028, rel=0.01)
    assert max(abs(e) for e in fit.residuals_percent.values()) < 0.05
    assert "sensitivity" in fit.report()


def test_bad_calibration_requests(p3at):
    with pytest.raises(ss.ParameterError, match="friction_coefficient"):
        calibrate.calibrate(p3at, ["friction_coefficient"], ["straight"])
    with pytest.raises(ss.ParameterError, match="'figure8' is not a measured run"):
        calibrate.calibrate(p3at, ["winding_resistance"], ["figure8"])


def test_straight_and_incline_predict_the_curve_within_ten_percent(p3at):
    """Issue 4's claim: motor constants from the straight and incline runs only (lateral
    coefficient left at the measured µ); the friction-circle law then predicts the curve's
    marker circle (0.78 m measured) within 10 %."""
    (pred,) = validate.predictive(p3at, laws=("friction-circle",),
                                  sets=(("straight", "incline"),))
    assert set(pred.fitted) == {"winding_resistance", "torque_constant"}
    assert abs(pred.predicted_errors["curve"]) < 10.0


def test_one_sensible_parameter_set_meets_all_three_runs(p3at):
    (pred,) = validate.predictive(p3at, laws=("anisotropic",),
                                  sets=(("straight", "curve", "incline"),))
    assert all(abs(e) < 5.0 for e in pred.fit_errors.values())
    # physically sensible: a rubber-on-floor lateral coefficient, an ohm-range winding, and a
    # torque constant within 50 % of the thesis's 0.023 N·m/A
    assert 0.3 < pred.fitted["lateral_friction"] < 1.0
    assert 0.5 < pred.fitted["winding_resistance"] < 10.0
    assert 0.0115 < pred.fitted["torque_constant"] < 0.0345
    assert not pred.at_bound
