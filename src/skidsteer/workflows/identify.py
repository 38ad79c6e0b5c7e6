"""Parameter identification: from the lab experiments of thesis chapter 2 to a vehicle file.

The thesis measures the Pioneer 3-AT's mass (2.1), the position of its centre of gravity (CG,
2.1.1 and the tilt test of 2.1), its moments of inertia (2.2, pendulums) and its tyre–ground
coefficients (2.3, pull tests). This module holds

* first-order and Monte Carlo uncertainty propagation (:func:`propagate`,
  :func:`monte_carlo`);
* an experiments-file reader (:func:`read_experiments`, TOML, readings in the units they were
  taken in, each optionally with a standard uncertainty ``sigma``);
* :func:`identify`, which turns the readings into a :class:`skidsteer.vehicle.Vehicle` plus a
  table of the identified parameters and a list of warnings;
* the ``identify`` sub-command's body (:func:`run_cli`; its arguments:
  :mod:`skidsteer.workflows.cli`).

The formulas, one function each, are in :mod:`skidsteer.physics.lab`.

Frames: the results use the vehicle file's body axes (REP-103: x forward, y left, z up, origin
at the CG). Lateral CG offsets are positive to the left. Moments of inertia are about axes
through the CG parallel to body x (``ixx``, roll), y (``iyy``, pitch) and z (``izz``, yaw);
they do not depend on the axis sign convention, so the thesis's SAE values carry over.

The experiments file is documented in ``docs/identify.md`` and by
``examples/thesis_experiments.toml``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skidsteer import units
from skidsteer.physics.lab import (
    FOUR_PI2,
    G,
    agreement_warning,
    cg_height_axle_raise,
    cg_height_tilt,
    cg_lateral,
    cg_longitudinal,
    compound_pendulum_inertia,
    friction_coefficient,
    mass_from_hanging_scale,
    mass_from_wheel_scales,
    rolling_resistance_coefficient,
    small_angle_period,
    swing_platform_inertia,
    trifilar_body_inertia,
    trifilar_small_angle_period,
)
from skidsteer.vehicle import (
    Drive,
    Geometry,
    MassProperties,
    ParameterError,
    TyreGround,
    Vehicle,
    check_output,
    check_seed,
    in_file,
    read_toml,
    save,
)

# --------------------------------------------------------------------------------------------
# uncertainty


Model = Callable[[Mapping[str, Any]], Mapping[str, Any]]


def propagate(model: Model, values: Mapping[str, float], sigmas: Mapping[str, float],
              rel_step: float = 1e-3) -> tuple[dict[str, float], dict[str, float]]:
    """First-order (linear) uncertainty propagation with numerical partial derivatives.

    ``σ_f² = Σ_i (∂f/∂x_i σ_i)²`` for independent inputs (GUM, JCGM 100:2008, eq. 10); the
    derivatives are central differences with step ``rel_step · σ_i``. Correlations between
    outputs through shared inputs are kept because every output is computed from the raw
    readings.

    Parameters
    ----------
    model : callable
        Maps a dict of inputs (floats or equal-length arrays) to a dict of outputs.
    values, sigmas : mapping
        Nominal value and standard uncertainty of each input, SI.
    rel_step : float
        Difference step as a fraction of each input's ``σ``.

    Returns
    -------
    nominal, sigma : dict
        Each output's nominal value and standard uncertainty.
    """
    varied = [k for k in values if sigmas.get(k, 0.0) > 0.0]
    n = 2 * len(varied) + 1
    inputs = {k: np.full(n, float(v)) for k, v in values.items()}
    for i, k in enumerate(varied):
        h = rel_step * sigmas[k]
        inputs[k][2 * i] += h
        inputs[k][2 * i + 1] -= h
    outputs = {k: np.broadcast_to(v, (n,)) for k, v in model(inputs).items()}
    nominal, sigma = {}, {}
    for name, out in outputs.items():
        nominal[name] = float(out[-1])
        terms = [(out[2 * i] - out[2 * i + 1]) / (2.0 * rel_step) for i in range(len(varied))]
        sigma[name] = float(math.sqrt(sum(t * t for t in terms)))
    return nominal, sigma


MAX_MONTE_CARLO_DRAWS = 1_000_000
"""Draws :func:`monte_carlo` takes at most: each is a value of every reading and of every
intermediate estimate, so 10^6 draws are some 0.5 GB; more are refused before drawing."""


def monte_carlo(model: Model, values: Mapping[str, float], sigmas: Mapping[str, float],
                n: int, seed: int | None = None) -> dict[str, float]:
    """Monte Carlo uncertainty propagation (GUM Supplement 1, JCGM 101:2008).

    Every input with ``σ > 0`` is drawn ``n`` times from ``N(value, σ²)`` with
    ``numpy.random.default_rng(seed)``; the model runs once on the arrays and each output's
    standard uncertainty is the sample standard deviation (``ddof = 1``) of its finite draws.

    Parameters
    ----------
    model : callable
        As for :func:`propagate`.
    values, sigmas : mapping
        Nominal value and standard uncertainty of each input, SI.
    n : int
        Number of draws (``≥ 2``).
    seed : int, optional
        Seed of the generator, for reproducible results.

    Returns
    -------
    dict
        Each output's standard uncertainty.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ParameterError(f"monte carlo draws = {n!r}: must be a whole number >= 2")
    if n > MAX_MONTE_CARLO_DRAWS:
        raise ParameterError(
            f"monte carlo draws = {n:,}: more than the limit of {MAX_MONTE_CARLO_DRAWS:,} "
            f"(the model holds some {len(values) + 60} arrays of n float64 values: "
            f"{(len(values) + 60) * n * 8 / 1e9:.3g} GB); the standard uncertainty converges "
            "as 1/sqrt(n), so 10^5 draws give it to about 0.3 %")
    seed = check_seed(seed, "seed")
    rng = np.random.default_rng(seed)
    inputs = {}
    for k in sorted(values):
        s = sigmas.get(k, 0.0)
        inputs[k] = values[k] + s * rng.standard_normal(n) if s > 0 else np.full(n, values[k])
    result = {}
    for name, out in model(inputs).items():
        draws = np.broadcast_to(out, (n,))
        draws = draws[np.isfinite(draws)]
        result[name] = float(np.std(draws, ddof=1)) if draws.size > 1 else math.nan
    return result


# --------------------------------------------------------------------------------------------
# experiments file

# (kind, rule, required) per key; rules are checked on the value in SI
_MASS = ("mass", "positive", False)
_SECTIONS: dict[str, dict[str, tuple[str, str, bool]]] = {
    "mass": {"hanging_scale": _MASS},
    "wheel_scales": {k: _MASS for k in ("front_axle", "rear_axle", "left_side", "right_side",
                                        "front_left", "front_right", "rear_left", "rear_right")},
    "geometry": {k: ("length", "positive", True) for k in (
        "wheelbase", "track", "wheel_radius", "wheel_width", "body_length", "body_width",
        "body_height")},
    "tyre": {"breakaway_pull": ("force", "positive", True),
             "rolling_pull": ("force", "positive", True)},
    "drive": {"max_side_torque": ("torque", "positive", True),
              "no_load_speed": ("speed", "positive", True)},
}
_CG_HEIGHT: dict[str, dict[str, tuple[str, str, bool]]] = {
    "tilt": {"angle_left": ("angle", "tilt", False), "angle_right": ("angle", "tilt", False),
             "pivot_outboard": ("length", "non_negative", True)},
    "axle_raise": {"raise_height": ("length", "positive", True),
                   "front_axle_raised": ("mass", "positive", True)},
}
_PERIOD = ("time", "positive", True)
_AMPLITUDE = ("angle", "amplitude", False)
_LENGTH = ("length", "positive", True)
_INERTIA_METHODS: dict[str, dict[str, tuple[str, str, bool]]] = {
    "compound_pendulum": {"period": _PERIOD, "amplitude": _AMPLITUDE, "pivot_distance": _LENGTH},
    "swing_platform": {"period": _PERIOD, "amplitude": _AMPLITUDE, "pivot_distance": _LENGTH,
                       "empty_period": _PERIOD, "empty_amplitude": _AMPLITUDE,
                       "empty_mass": ("mass", "positive", True),
                       "empty_pivot_distance": _LENGTH},
    "trifilar": {"period": _PERIOD, "amplitude": _AMPLITUDE, "empty_period": _PERIOD,
                 "empty_amplitude": _AMPLITUDE, "frame_mass": ("mass", "positive", True),
                 "radius": _LENGTH, "length": _LENGTH},
}
_AXES = ("ixx", "iyy", "izz")
_TOP = ("name", "mass", "wheel_scales", "geometry", "cg_height", "inertia", "tyre", "drive")
_RULES = {
    "positive": (lambda v: v > 0, "must be positive"),
    "non_negative": (lambda v: v >= 0, "must be non-negative"),
    "tilt": (lambda v: 0 < v < math.pi / 2, "must be between 0 and 90 deg (exclusive)"),
    "amplitude": (lambda v: 0 <= v < math.pi / 2, "must be at least 0 and below 90 deg"),
}


@dataclass(frozen=True)
class Reading:
    """One raw reading, converted to SI.

    Attributes
    ----------
    value, sigma : float
        Value and standard uncertainty in the SI unit of its kind.
    given : float
        The value as written in the file, in ``unit``.
    unit : str
        The unit it was taken in.
    """

    value: float
    sigma: float
    given: float
    unit: str


@dataclass(frozen=True)
class Experiments:
    """A parsed experiments file: raw readings (SI) keyed by dotted field name, plus choices.

    Attributes
    ----------
    name : str
        Name of the vehicle to build.
    readings : dict of str to Reading
        E.g. ``readings["wheel_scales.front_axle"]``.
    methods : dict of str to str
        Pendulum method per inertia axis (``"ixx"`` ... ``"izz"``).
    source : str
        Where it was read from, for messages.
    """

    name: str
    readings: dict[str, Reading]
    methods: dict[str, str]
    source: str = "experiments"

    def has(self, key: str) -> bool:
        """Whether the reading ``key`` was given."""
        return key in self.readings


def _number(v: Any, where: str) -> float:
    """A reading's number: finite (a measurement is never infinite; an infinite one would
    propagate into the vehicle file or be blamed on another field)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(f"{where} = {v!r}: must be a number")
    if not math.isfinite(v):
        raise ParameterError(f"{where} = {v!r}: must be a finite number")
    return float(v)


def _reading(raw: Any, where: str, kind: str, rule: str) -> Reading:
    if not isinstance(raw, dict):
        raise ParameterError(f"{where} = {raw!r}: must be a table "
                             "{{ value = ..., unit = \"...\"[, sigma = ...] }}")
    unknown = sorted(set(raw) - {"value", "unit", "sigma"})
    if unknown:
        raise ParameterError(f"{where}.{unknown[0]}: unknown key; allowed: value, unit, sigma")
    for k in ("value", "unit"):
        if k not in raw:
            raise ParameterError(f"{where}.{k}: missing")
    given = _number(raw["value"], f"{where}.value")
    unit = raw["unit"]
    value = units.to_si(given, unit, where, kind)
    sigma_given = _number(raw.get("sigma", 0.0), f"{where}.sigma")
    if not 0 <= sigma_given < math.inf:
        raise ParameterError(f"{where}.sigma = {sigma_given}: must be finite and non-negative")
    check, text = _RULES[rule]
    if not check(value):
        raise ParameterError(f"{where} = {given:g} {unit}: {text}")
    return Reading(value, units.to_si(sigma_given, unit, where, kind), given, unit)


def _table(data: Mapping[str, Any], key: str, where: str, required: bool = True) -> dict | None:
    if key not in data:
        if required:
            raise ParameterError(f"{where}{key}: missing section")
        return None
    t = data[key]
    if not isinstance(t, dict):
        raise ParameterError(f"{where}{key} = {t!r}: must be a table")
    return t


def _section(table: Mapping[str, Any], where: str, spec: Mapping[str, tuple[str, str, bool]],
             readings: dict[str, Reading], extra: tuple[str, ...] = ()) -> None:
    unknown = sorted(set(table) - set(spec) - set(extra))
    if unknown:
        raise ParameterError(f"{where}.{unknown[0]}: unknown key; allowed: {sorted(spec)}")
    for key, (kind, rule, required) in spec.items():
        if key in table:
            readings[f"{where}.{key}"] = _reading(table[key], f"{where}.{key}", kind, rule)
        elif required:
            raise ParameterError(f"{where}.{key}: missing")


def parse_experiments(data: Mapping[str, Any], source: str = "experiments") -> Experiments:
    """Validate an experiments table (the TOML layout) and convert its readings to SI.

    Each reading is a table ``{ value = 37, unit = "lb", sigma = 0.5 }`` (``sigma``, the
    standard uncertainty in the same unit, is optional: omitted means exact). Unknown keys,
    unknown units, units of the wrong kind and values outside their range (periods, masses
    and lengths positive; angles below 90°) raise :class:`ParameterError` naming the field.
    Rules linking several readings (e.g. the empty frame's period) are checked by
    :func:`identify`, which knows the identified mass.

    Parameters
    ----------
    data : mapping
        The parsed TOML.
    source : str
        Name for messages.

    Returns
    -------
    Experiments
    """
    if not isinstance(data, Mapping):
        raise ParameterError(f"{source}: expected a table, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_TOP))
    if unknown:
        raise ParameterError(f"{unknown[0]}: unknown key; allowed: {list(_TOP)}")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise ParameterError(f"name = {name!r}: must be a non-empty string")
    readings: dict[str, Reading] = {}
    for sec, spec in _SECTIONS.items():
        table = _table(data, sec, "", required=sec != "mass")
        if table is not None:
            _section(table, sec, spec, readings)
    _check_wheel_scales(readings)

    cg = _table(data, "cg_height", "")
    unknown = sorted(set(cg) - set(_CG_HEIGHT))
    if unknown or not cg:
        raise ParameterError(f"cg_height: needs a [cg_height.tilt] or [cg_height.axle_raise] "
                             f"section; got {sorted(cg)}")
    for method, spec in _CG_HEIGHT.items():
        table = _table(cg, method, "cg_height.", required=False)
        if table is not None:
            _section(table, f"cg_height.{method}", spec, readings)
    if "tilt" in cg and not any(f"cg_height.tilt.angle_{s}" in readings
                                for s in ("left", "right")):
        raise ParameterError("cg_height.tilt: needs angle_left or angle_right (or both)")

    inertia = _table(data, "inertia", "")
    unknown = sorted(set(inertia) - set(_AXES))
    if unknown:
        raise ParameterError(f"inertia.{unknown[0]}: unknown key; allowed: {list(_AXES)}")
    methods = {}
    for axis in _AXES:
        table = _table(inertia, axis, "inertia.")
        method = table.get("method")
        if method not in _INERTIA_METHODS:
            raise ParameterError(f"inertia.{axis}.method = {method!r}: must be one of "
                                 f"{sorted(_INERTIA_METHODS)}")
        methods[axis] = method
        _section(table, f"inertia.{axis}", _INERTIA_METHODS[method], readings, extra=("method",))
    return Experiments(name=name, readings=readings, methods=methods, source=source)


def _check_wheel_scales(readings: Mapping[str, Reading]) -> None:
    given = {k.split(".", 1)[1] for k in readings if k.startswith("wheel_scales.")}
    wheels = {"front_left", "front_right", "rear_left", "rear_right"}
    axles, sides = {"front_axle", "rear_axle"}, {"left_side", "right_side"}
    if given in (wheels, axles, axles | sides):
        return
    raise ParameterError(
        f"wheel_scales: got {sorted(given)}; give either all of {sorted(wheels)}, or "
        f"{sorted(axles)} with optionally {sorted(sides)}")


def read_experiments(path: str | os.PathLike) -> Experiments:
    """Read and validate an experiments TOML file (see :func:`parse_experiments`)."""
    data = read_toml(path, "experiments")
    with in_file(path, "experiments"):
        return parse_experiments(data, source=str(path))


# --------------------------------------------------------------------------------------------
# identification


@dataclass(frozen=True)
class Row:
    """One line of the identification table.

    Attributes
    ----------
    name : str
        Vehicle-file path (``mass.ixx``) for identified parameters, or a description of an
        intermediate estimate.
    value, sigma : float
        Value and first-order standard uncertainty, SI.
    unit : str
        SI unit (``"1"`` for coefficients).
    formula : str
        How it was computed (thesis section in brackets).
    sigma_mc : float or None
        Monte Carlo standard uncertainty, when requested.
    """

    name: str
    value: float
    sigma: float
    unit: str
    formula: str
    sigma_mc: float | None = None


@dataclass
class _Out:
    values: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, tuple[str, str]] = field(default_factory=dict)
    groups: dict[str, list[str]] = field(default_factory=dict)

    def put(self, name: str, value: Any, unit: str, formula: str) -> Any:
        self.values[name] = value
        self.meta[name] = (unit, formula)
        return value


_INERTIA_FORMULA = {
    "compound_pendulum": "T² m g d/(4π²) − m d² [2.2]",
    "swing_platform": "g/(4π²)[T²(m_e d_e + m d) − T_e² m_e d_e] − m d² [2.2, 4-wire]",
    "trifilar": "g R²/(4π² L)[(m + m_f)T² − m_f T_e²] [2.2, 3-wire]",
}


def _combine(out: _Out, name: str, estimates: list[str], weights: Mapping[str, list[float]],
             unit: str) -> Any:
    """Weighted mean of estimates ``out.values[e]``; weights fixed from the nominal run."""
    out.groups[name] = estimates
    w = weights.get(name, [1.0] * len(estimates))
    value = sum(wi * out.values[e] for wi, e in zip(w, estimates)) / sum(w)
    formula = (out.meta[estimates[0]][1] if len(estimates) == 1
               else "inverse-variance weighted mean of the above")
    return out.put(name, value, unit, formula)


def _evaluate(exp: Experiments, x: Mapping[str, Any], weights: Mapping[str, list[float]]) -> _Out:
    """Every identified quantity as a function of the raw readings ``x`` (SI, arrays ok)."""
    out = _Out()
    ws = {k.split(".", 1)[1]: x[k] for k in exp.readings if k.startswith("wheel_scales.")}
    masses = []
    if exp.has("mass.hanging_scale"):
        masses.append("mass (hanging scale)")
        out.put(masses[-1], mass_from_hanging_scale(x["mass.hanging_scale"]), "kg",
                "m = scale reading [2.1]")
    if "front_left" in ws:
        front, rear = ws["front_left"] + ws["front_right"], ws["rear_left"] + ws["rear_right"]
        left, right = ws["front_left"] + ws["rear_left"], ws["front_right"] + ws["rear_right"]
        masses.append("mass (wheel scales)")
        out.put(masses[-1], mass_from_wheel_scales(front, rear), "kg", "m = Σ W_wheel [2.1.1]")
    else:
        front, rear = ws["front_axle"], ws["rear_axle"]
        left, right = ws.get("left_side"), ws.get("right_side")
        masses.append("mass (axle scales)")
        out.put(masses[-1], mass_from_wheel_scales(front, rear), "kg",
                "m = W_front + W_rear [2.1.1]")
        if left is not None:
            masses.append("mass (side scales)")
            out.put(masses[-1], mass_from_wheel_scales(left, right), "kg",
                    "m = W_left + W_right [2.1.1]")
    mass = _combine(out, "mass.mass", masses, weights, "kg")

    wheelbase, track = x["geometry.wheelbase"], x["geometry.track"]
    a, b = cg_longitudinal(wheelbase, front, rear)
    out.put("geometry.cg_to_front_axle", a, "m", "a = L W_rear/(W_front + W_rear) [2.1.1]")
    out.put("geometry.cg_to_rear_axle", b, "m", "b = L − a [2.1.1]")
    if left is not None:
        y_left, y_right, y = cg_lateral(track, left, right)
        out.put("CG distance from left wheels", y_left, "m", "t W_right/(W_left + W_right)")
        out.put("CG distance from right wheels", y_right, "m", "t W_left/(W_left + W_right)")
        out.put("CG lateral offset (+left)", y, "m", "t (W_left − W_right)/(2W) [2.1.1]")
    else:
        y_left = y_right = track / 2

    heights = []
    if exp.has("cg_height.tilt.pivot_outboard"):
        e = x["cg_height.tilt.pivot_outboard"]
        for side, dist in (("left", y_left), ("right", y_right)):
            key = f"cg_height.tilt.angle_{side}"
            if exp.has(key):
                name = f"cg_height (tilt onto {side} wheels)"
                heights.append(name)
                out.put(name, cg_height_tilt(dist + e, x[key]), "m",
                        f"h = (y_{side} + e)/tan θ_{side} [2.1]")
    if exp.has("cg_height.axle_raise.raise_height"):
        name = "cg_height (axle raise)"
        heights.append(name)
        out.put(name, cg_height_axle_raise(
            wheelbase, x["geometry.wheel_radius"], x["cg_height.axle_raise.raise_height"],
            front, x["cg_height.axle_raise.front_axle_raised"], front + rear), "m",
            "h = r + L (W_f' − W_f)/(W tan θ), sin θ = Δz/L")
    _combine(out, "geometry.cg_height", heights, weights, "m")

    inertia = {axis: _inertia(exp, x, axis, mass) for axis in _AXES}
    for axis in _AXES:
        out.put(f"mass.{axis}", inertia[axis], "kg*m^2", _INERTIA_FORMULA[exp.methods[axis]])
    weight = mass * G
    out.put("tyre.friction_coefficient", friction_coefficient(x["tyre.breakaway_pull"], weight),
            "1", "µ = F_breakaway/(m g) [2.3]")
    out.put("tyre.rolling_resistance",
            rolling_resistance_coefficient(x["tyre.rolling_pull"], weight), "1",
            "fr = F_roll/(m g) [2.3]")
    for axis in _AXES:  # triangle inequalities of principal moments, checked by identify()
        others = [inertia[o] for o in _AXES if o != axis]
        out.put(f"_triangle_{axis}", others[0] + others[1] - inertia[axis], "kg*m^2", "")
    return out


def _small_angle(exp: Experiments, x: Mapping[str, Any], axis: str, prefix: str = "") -> Any:
    """Small-angle period of one run (``prefix`` ``"empty_"`` for the empty frame)."""
    p = f"inertia.{axis}."
    period = x[f"{p}{prefix}period"]
    amplitude = x.get(f"{p}{prefix}amplitude", 0.0)
    if exp.methods[axis] == "trifilar":
        return trifilar_small_angle_period(period, amplitude, x[f"{p}radius"], x[f"{p}length"])
    return small_angle_period(period, amplitude)


def _inertia(exp: Experiments, x: Mapping[str, Any], axis: str, mass: Any) -> Any:
    p = f"inertia.{axis}."
    method = exp.methods[axis]
    t0 = _small_angle(exp, x, axis)
    if method == "compound_pendulum":
        return compound_pendulum_inertia(t0, mass, x[p + "pivot_distance"])
    te = _small_angle(exp, x, axis, "empty_")
    if method == "swing_platform":
        return swing_platform_inertia(t0, te, mass, x[p + "empty_mass"], x[p + "pivot_distance"],
                                      x[p + "empty_pivot_distance"])
    return trifilar_body_inertia(t0, te, mass, x[p + "frame_mass"], x[p + "radius"],
                                 x[p + "length"])


def _check_physics(exp: Experiments, x: Mapping[str, float], mass: float) -> None:
    """Rules linking several readings, at their nominal values; ParameterError if broken."""
    raise_key = "cg_height.axle_raise.raise_height"
    if exp.has(raise_key) and not x[raise_key] < x["geometry.wheelbase"]:
        r = exp.readings[raise_key]
        raise ParameterError(f"{raise_key} = {r.given:g} {r.unit}: must be less than the "
                             f"wheelbase ({x['geometry.wheelbase']:.4g} m), sin θ = Δz/L < 1")
    for axis in _AXES:
        p = f"inertia.{axis}."
        method = exp.methods[axis]
        if method == "trifilar":
            _check_trifilar(exp, x, axis, mass)
            continue
        # compound pendulum: the body alone; swing platform: the empty assembly (with the
        # body-adds-inertia rule below, the loaded assembly then passes too)
        prefix = "" if method == "compound_pendulum" else "empty_"
        d = x[p + prefix + "pivot_distance"]
        # I_A = m (d² + k²) ≥ m d²  ⇔  T0 ≥ 2π sqrt(d/g): no rigid body swings faster
        # than a point mass at its CG.
        t0, t_min = _small_angle(exp, x, axis, prefix), 2 * math.pi * math.sqrt(d / G)
        if t0 < t_min:
            r = exp.readings[f"{p}{prefix}period"]
            raise ParameterError(
                f"{p}{prefix}period = {r.given:g} {r.unit}: impossible for a pendulum whose "
                f"CG is {d:.4g} m below the pivot; a rigid body cannot swing faster than a "
                f"point mass there, so the small-angle period must be ≥ 2π sqrt(d/g) = "
                f"{t_min:.4g} s")
        if method == "swing_platform":
            # the body must add a positive inertia about its own CG
            t0, te = _small_angle(exp, x, axis), _small_angle(exp, x, axis, "empty_")
            me, de, d = x[p + "empty_mass"], x[p + "empty_pivot_distance"], x[p + "pivot_distance"]
            limit_sq = (t0**2 * (me * de + mass * d) - FOUR_PI2 * mass * d**2 / G) / (me * de)
            if not te**2 < limit_sq:
                r = exp.readings[p + "empty_period"]
                bound = f"{math.sqrt(limit_sq):.4g} s" if limit_sq > 0 else "nothing possible"
                raise ParameterError(
                    f"{p}empty_period = {r.given:g} {r.unit}: physically impossible with the "
                    f"loaded period {_given(exp, p + 'period')}; the body must add "
                    f"positive inertia about its CG, which needs the small-angle empty period "
                    f"below {bound}")


def _given(exp: Experiments, key: str) -> str:
    r = exp.readings[key]
    return f"{r.given:g} {r.unit}"


def _check_trifilar(exp: Experiments, x: Mapping[str, float], axis: str, mass: float) -> None:
    p = f"inertia.{axis}."
    t0, te = _small_angle(exp, x, axis), _small_angle(exp, x, axis, "empty_")
    mf = x[p + "frame_mass"]
    # the loaded platform's inertia (m + m_f) T² must exceed the empty one's m_f T_e²
    bound = t0 * math.sqrt((mass + mf) / mf)
    if not te < bound:
        r = exp.readings[p + "empty_period"]
        raise ParameterError(
            f"{p}empty_period = {r.given:g} {r.unit}: physically impossible with the loaded "
            f"period {_given(exp, p + 'period')}; adding the body must add inertia, "
            f"(m + m_f) T² > m_f T_e², so the small-angle empty period must be below "
            f"T sqrt((m + m_f)/m_f) = {bound:.4g} s")


def _weights(out: _Out, sigma: Mapping[str, float]) -> dict[str, list[float]]:
    weights = {}
    for name, estimates in out.groups.items():
        s = [sigma[e] for e in estimates]
        weights[name] = [1.0 / v**2 for v in s] if all(v > 0 for v in s) else [1.0] * len(s)
    return weights


def identify(experiments: Experiments | Mapping[str, Any], *, monte_carlo_draws: int = 0,
             seed: int | None = None) -> tuple[Vehicle, list[Row], list[str]]:
    """Identify a vehicle from lab readings.

    Parameters
    ----------
    experiments : Experiments or mapping
        A parsed experiments file, or its TOML table (parsed with :func:`parse_experiments`).
    monte_carlo_draws : int
        If positive, also propagate the uncertainties by Monte Carlo with this many draws.
    seed : int, optional
        Seed for the Monte Carlo generator.

    Returns
    -------
    vehicle : Vehicle
        Identified parameters, plus wheel radius and width, body box, track and drive limits
        from the file's ``[geometry]`` and ``[drive]`` (which are required). The lateral CG
        offset has no place in the vehicle model (the CG is on the centreline) and is dropped.
    rows : list of Row
        Identified parameters and intermediate estimates with their uncertainties.
    warnings : list of str
        Disagreeing estimates, impossible inertia triangles, poorly determined parameters,
        the dropped lateral offset.

    Raises
    ------
    ParameterError
        Invalid readings, or readings that no physical body could produce.
    """
    exp = experiments if isinstance(experiments, Experiments) else parse_experiments(experiments)
    values = {k: r.value for k, r in exp.readings.items()}
    sigmas = {k: r.sigma for k, r in exp.readings.items()}

    def model(weights):
        return lambda x: _evaluate(exp, x, weights).values

    _, sigma0 = propagate(model({}), values, sigmas)
    weights = _weights(_evaluate(exp, values, {}), sigma0)
    out = _evaluate(exp, values, weights)
    _check_physics(exp, values, float(out.values["mass.mass"]))
    nominal, sigma = propagate(model(weights), values, sigmas)
    sigma_mc = (monte_carlo(model(weights), values, sigmas, monte_carlo_draws, seed)
                if monte_carlo_draws else {})

    rows = [Row(name, nominal[name], sigma[name], *out.meta[name], sigma_mc.get(name))
            for name in out.values if not name.startswith("_")]
    warnings = _warnings(out, nominal, sigma)
    v = values
    vehicle = Vehicle(
        name=exp.name,
        geometry=Geometry(
            cg_to_front_axle=nominal["geometry.cg_to_front_axle"],
            cg_to_rear_axle=nominal["geometry.cg_to_rear_axle"],
            track=v["geometry.track"], cg_height=nominal["geometry.cg_height"],
            wheel_radius=v["geometry.wheel_radius"], wheel_width=v["geometry.wheel_width"],
            body_length=v["geometry.body_length"], body_width=v["geometry.body_width"],
            body_height=v["geometry.body_height"]),
        mass=MassProperties(mass=nominal["mass.mass"], ixx=nominal["mass.ixx"],
                            iyy=nominal["mass.iyy"], izz=nominal["mass.izz"]),
        tyre=TyreGround(friction_coefficient=nominal["tyre.friction_coefficient"],
                        rolling_resistance=nominal["tyre.rolling_resistance"]),
        drive=Drive(max_side_torque=v["drive.max_side_torque"],
                    no_load_speed=v["drive.no_load_speed"]),
    )
    return vehicle, rows, warnings


def _warnings(out: _Out, nominal: Mapping[str, float], sigma: Mapping[str, float]) -> list[str]:
    warnings = []
    for group, estimates in out.groups.items():
        unit = out.meta[group][0]
        for i, e1 in enumerate(estimates):
            for e2 in estimates[i + 1:]:
                w = agreement_warning(group, (e1, nominal[e1], sigma[e1]),
                                      (e2, nominal[e2], sigma[e2]), unit)
                if w:
                    warnings.append(w)
    lateral = "CG lateral offset (+left)"
    if lateral in nominal and abs(nominal[lateral]) > 2 * sigma[lateral]:
        warnings.append(f"the CG is {nominal[lateral]:+.4g} m off the centreline (+left), more "
                        f"than twice its uncertainty ({sigma[lateral]:.2g} m); the vehicle "
                        "model puts the CG on the centreline and drops it")
    for axis in _AXES:
        gap, s = nominal[f"_triangle_{axis}"], sigma[f"_triangle_{axis}"]
        if gap < 0:
            others = " + ".join(o for o in _AXES if o != axis)
            verdict = ("more than twice its uncertainty, so at least one inertia is wrong"
                       if -gap > 2 * s else "but within twice its uncertainty")
            warnings.append(f"mass.{axis} exceeds {others} by {-gap:.4g} ± {s:.2g} kg*m^2, "
                            "which the principal moments of a rigid body cannot (triangle "
                            f"inequality), {verdict}")
    for name in nominal:
        if "." in name and name in out.meta and not name.startswith("_") and (
                sigma[name] > 0.25 * abs(nominal[name])):
            warnings.append(f"{name} = {nominal[name]:.4g} ± {sigma[name]:.2g} "
                            f"{out.meta[name][0]}: poorly determined (uncertainty over 25 %)")
    return warnings


# --------------------------------------------------------------------------------------------
# command line


def format_table(rows: list[Row]) -> str:
    """Format the table as aligned text: parameter, value, ± sigma, unit, formula."""
    mc = any(r.sigma_mc is not None for r in rows)
    head = ["parameter", "value", "± sigma", *(["± sigma (MC)"] if mc else []), "unit",
            "formula"]
    body = [[r.name, f"{r.value:.5g}", f"{r.sigma:.2g}",
             *([f"{r.sigma_mc:.2g}" if r.sigma_mc is not None else ""] if mc else []),
             r.unit, r.formula] for r in rows]
    widths = [max(len(line[i]) for line in [head, *body]) for i in range(len(head))]
    numeric = {1, 2, 3} if mc else {1, 2}

    def fmt(line):
        cells = [c.rjust(w) if i in numeric else c.ljust(w)
                 for i, (c, w) in enumerate(zip(line, widths))]
        return "  ".join(cells).rstrip()

    return "\n".join([fmt(head), fmt(["-" * w for w in widths]), *(fmt(b) for b in body)])


def run_cli(args: argparse.Namespace) -> int:
    """Run the ``identify`` sub-command: print the table and warnings, write the vehicle.

    Returns 0; errors (checked before anything is written) go to the command line's one
    error path (:mod:`skidsteer.errors`).
    """
    check_output(args.output, "--output")
    exp = read_experiments(args.experiments)
    if args.monte_carlo < 0:
        raise ParameterError(f"--monte-carlo = {args.monte_carlo}: must be 0 (none) or >= 2")
    vehicle, rows, warnings = identify(exp, monte_carlo_draws=args.monte_carlo,
                                       seed=check_seed(args.seed, "--seed"))
    print(format_table(rows))
    for w in warnings:  # on stderr, as every command's warnings
        print(f"warning: {w}", file=sys.stderr)
    save(vehicle, args.output)
    print(f"wrote {args.output}")
    return 0


__all__ = ["Experiments", "Reading", "Row", "format_table", "identify", "monte_carlo",
           "parse_experiments", "propagate", "read_experiments", "run_cli"]
