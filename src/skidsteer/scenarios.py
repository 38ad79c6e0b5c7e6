"""Scenarios: small registered objects (initial state, inputs, terrain, duration, references).

:data:`REGISTRY` is an explicit dict of the built-in scenarios; :func:`get` looks one up by
name and :func:`load` reads a user scenario from TOML (layout in :func:`from_dict`).

References are the thesis's figures (SPEC.md, "Runs to compare against"): measured on the
robot, inferred from a measurement (with the assumption stated), its MATLAB model and its ADAMS
model, each for a named quantity (:data:`QUANTITIES`); :attr:`Reference.basis` says which a
target is (docs/validation.md).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .metrics import MARKER
from .physics.drive import (
    ConstantTorque,
    Hold,
    PiecewiseTorque,
    PrescribedSpeed,
    Schedule,
    SpeedCommand,
    read_torque_csv,
)
from .physics.terrain import FLAT, Bumps, FrictionMap, Plane, Ramp, Step, Terrain, deg_to_rad
from .physics.terrain.io import from_table as terrain_from_table
from .trajectory import Trajectory
from .vehicle import ParameterError, check_keys, in_file, read_toml


def positive_seconds(value, name: str) -> float:
    """``value`` if it is a positive finite number of seconds, else a :class:`ParameterError`."""
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                       and value > 0):
        raise ParameterError(f"{name} = {value!r} s: must be positive and finite")
    return float(value)


MAX_SAMPLES = 2_000_000
"""Output samples one run may store (``duration / output_dt + 1``): each sample holds the
states, outputs, inputs and pose, some 50 float64 values (400 B), so the limit is about
0.8 GB; longer runs need a larger ``output_dt``."""

MAX_FIXED_STEPS = 10_000_000
"""Fixed RK4 steps one run may take (``duration / dt``): 40 million right-hand-side
evaluations, hours in Python and minutes compiled; a finer step is refused, not run."""


def check_run_size(duration: float, output_dt: float, dt: float | None = None,
                   method: str | None = None, runs: int = 1) -> None:
    """Refuse, before anything is allocated, a run whose output grid or fixed-step count
    exceeds :data:`MAX_SAMPLES` or :data:`MAX_FIXED_STEPS`, naming the size it would need
    (``runs``: runs whose samples are all kept, as a batch with trajectories)."""
    samples = (duration / output_dt + 1) * runs
    if samples > MAX_SAMPLES:
        raise ParameterError(
            f"duration = {duration:g} s with output_dt = {output_dt:g} s"
            f"{f' for {runs} runs' if runs > 1 else ''}: {samples:.3g} output "
            f"samples ({samples * 400 / 1e9:.3g} GB) exceed the limit of {MAX_SAMPLES:,} "
            f"samples; use output_dt >= {duration * runs / (MAX_SAMPLES - runs):.3g} s or a "
            "shorter run")
    if dt is not None and method is not None and method.upper() == "RK4":
        steps = duration / dt
        if steps > MAX_FIXED_STEPS:
            raise ParameterError(
                f"dt = {dt:g} s over duration = {duration:g} s: {steps:.3g} RK4 steps per run "
                f"exceed the limit of {MAX_FIXED_STEPS:,}; use dt >= "
                f"{duration / MAX_FIXED_STEPS:.3g} s or an adaptive method")


MAX_INITIAL_SPEED = 100.0
"""Largest initial body or rim speed accepted, m/s, and yaw rate, rad/s (the same number):
skid-steered robots run at a few m/s (the Pioneer 3-AT 0.7, the Husky 1), so 100 m/s or
100 rad/s (16 turns a second) is past any of them, a unit slip (e.g. deg/s as rad/s) refused
rather than integrated (a yaw rate of 1e6 rad/s ran past 120 s before it was refused)."""


@dataclass(frozen=True)
class InitialState:
    """Initial conditions: plane position (m), heading (rad), body velocities (m/s, rad/s);
    ``rim_left``, ``rim_right`` (m/s): the slip model's side rim speeds ``ω r`` at the start
    (None: rolling without slip at the initial velocity); ``dig_left``, ``dig_right``
    (dimensionless, in [0, 1)): the slip model's dig-in at the start
    (:func:`skidsteer.physics.contact.dig_rate`; 0, fresh ground, unless ``[contact] dig_length``
    is set and the history is known)."""

    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    yaw_rate: float = 0.0
    rim_left: float | None = None
    rim_right: float | None = None
    dig_left: float = 0.0
    dig_right: float = 0.0

    def __post_init__(self) -> None:
        for k, v in self.__dict__.items():
            if v is None and k in ("rim_left", "rim_right"):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"initial.{k} = {v!r}: must be a finite number")
            if k in ("vx", "vy", "yaw_rate", "rim_left", "rim_right") and abs(v) > MAX_INITIAL_SPEED:
                unit = "rad/s" if k == "yaw_rate" else "m/s"
                raise ParameterError(f"initial.{k} = {v:g} {unit}: must be within "
                                     f"±{MAX_INITIAL_SPEED:g} {unit} (a skid-steered robot's "
                                     "speeds; a larger one is a unit slip)")
        for k in ("dig_left", "dig_right"):
            if not 0.0 <= getattr(self, k) < 1.0:
                raise ParameterError(f"initial.{k} = {getattr(self, k)!r}: must be in [0, 1) "
                                     "(0: fresh ground)")


QUANTITIES: dict[str, tuple[str, Callable[[Trajectory], float]]] = {
    "distance": ("CG displacement, start to end (m)", lambda tr: tr.distance()),
    "path_length": ("CG path length (m)", lambda tr: tr.path_length()),
    "marker_circle_diameter": ("circle through the marker 0.23 m behind the CG, steady part (m)",
                               lambda tr: tr.circle_diameter(MARKER)),
    "cg_circle_diameter": ("circle through the CG path, steady part of the run (m)",
                           lambda tr: tr.circle_diameter()),
}
"""Named scalar results a reference can be compared on: ``name -> (description, function)``.
The circle quantities are NaN where the steady part of the path is no circle
(:meth:`Trajectory.circle` gives the reason and the fit residual)."""

CIRCLE_POINTS: dict[str, tuple[float, float]] = {
    "marker_circle_diameter": MARKER,
    "cg_circle_diameter": (0.0, 0.0),
}
"""The circle quantities and the body point (body axes, m) each is fitted through."""

BASES = ("measured", "inferred", "published-model")
"""What a reference's target figure is: measured on the robot; inferred from a measurement
under an assumption (never a basis for an error in percent); or a published model's own
output (the listing's run: a reproduction check)."""


@dataclass(frozen=True)
class Reference:
    """The thesis's figures for one quantity; ``None`` where the thesis gives none.

    ``measured`` is a measurement on the robot; ``inferred`` a figure the thesis derived from a
    measurement under an assumption, stated in ``inference``; ``matlab`` and ``adams`` are the
    thesis's two models' results (other models, not targets, except where nothing was
    measured: the listing's own run, whose target is its published MATLAB figure).
    """

    quantity: str
    measured: float | None = None
    matlab: float | None = None
    adams: float | None = None
    note: str = ""
    inferred: float | None = None
    inference: str = ""
    sigma: float | None = None
    """Standard uncertainty of ``measured`` (its unit); weighs the run in a calibration."""

    def __post_init__(self) -> None:
        if not isinstance(self.quantity, str) or self.quantity not in QUANTITIES:
            raise ParameterError(
                f"reference.quantity = {self.quantity!r}: must be one of {sorted(QUANTITIES)}")
        if self.sigma is not None and (isinstance(self.sigma, bool) or not isinstance(
                self.sigma, (int, float)) or not math.isfinite(self.sigma) or self.sigma <= 0):
            raise ParameterError(f"reference.sigma = {self.sigma!r}: must be a positive "
                                 "finite number")
        for k in ("measured", "matlab", "adams", "inferred"):
            v = getattr(self, k)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))
                                  or not math.isfinite(v)):
                raise ParameterError(f"reference.{k} = {v!r}: must be a finite number")
        if self.measured is not None and self.inferred is not None:
            raise ParameterError(f"reference {self.quantity!r}: give measured or inferred, "
                                 "not both (an inference from a measurement is not a target "
                                 "beside it)")
        if self.inferred is not None and not self.inference:
            raise ParameterError(f"reference {self.quantity!r}: an inferred figure needs its "
                                 "inference (how it was derived, under what assumption)")

    @property
    def basis(self) -> str | None:
        """What :attr:`target` is (one of :data:`BASES`); None where there is no figure."""
        if self.measured is not None:
            return "measured"
        if self.inferred is not None:
            return "inferred"
        if self.matlab is not None or self.adams is not None:
            return "published-model"
        return None

    @property
    def target(self) -> float | None:
        """The figure a model is compared on: measured, else inferred, else the published
        model figure (MATLAB, else ADAMS)."""
        for v in (self.measured, self.inferred, self.matlab, self.adams):
            if v is not None:
                return v
        return None


@dataclass(frozen=True)
class Scenario:
    """A named run. ``drive`` overrides the vehicle's drive limits (dotted keys under
    ``drive.``) where the thesis ran a drive other than the robot's torque controller."""

    name: str
    description: str
    inputs: Schedule
    duration: float
    terrain: Terrain = FLAT
    initial: InitialState = InitialState()
    references: tuple[Reference, ...] = ()
    drive: dict[str, float] = field(default_factory=dict)
    model: str | None = None
    """The model the run is meant for (``skidsteer run``'s default, :func:`default_model`)."""

    def __post_init__(self) -> None:
        positive_seconds(self.duration, "duration")
        for k in self.drive:
            if k not in ("max_side_torque", "no_load_speed"):
                raise ParameterError(f"drive.{k}: unknown key; allowed: max_side_torque, "
                                     "no_load_speed")


# ADAMS drove the right wheels at twice the left's speed, "about 20 and 10 N·m" (thesis 4.2.1);
# the torque-pair circles lift the side torque limit to 20 N·m so that pair is delivered.
_CIRCLE_DRIVE = {"max_side_torque": 20.0}

REGISTRY: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "straight", "Straight run on the lab floor, 3.4362 N·m a side for 5 s (thesis 3.2.1)",
            ConstantTorque(3.4362, 3.4362), 5.0,
            references=(Reference("distance", measured=4.62, matlab=4.79, adams=4.65,
                                  note="measured: average of repeats; ADAMS at 0.9 m/s"),)),
        Scenario(
            "curve", "Curve on the lab floor, right 9 N·m, left −5 N·m for 5 s (thesis 3.2.2)",
            ConstantTorque(-5.0, 9.0), 5.0,
            references=(
                Reference("marker_circle_diameter", measured=0.78, adams=0.72,
                          note="marker 0.23 m behind the CG; ADAMS 'about 0.72 m'"),
                Reference("cg_circle_diameter", inferred=0.32, matlab=0.25,
                          inference="the thesis's: 0.78/2 − 0.23 = 0.16 m radius, which "
                                    "assumes the turning centre on the centreline ahead of "
                                    "the CG (docs/validation.md)",
                          note="not measured: only the marker circle was"),
            )),
        Scenario(
            "incline", "Up a 10° outdoor ramp, 10.308 N·m a side for 4 s (thesis 3.2.3)",
            ConstantTorque(10.308, 10.308), 4.0, terrain=Plane.from_degrees(10.0),
            references=(Reference("distance", measured=2.54, matlab=2.5, adams=2.8,
                                  note="ADAMS 'approximately 2.8 m'"),)),
        Scenario(
            "listing-incline", "The appendix listing's own run: 8.2 N·m a side, 10° plane, 5 s "
            "(thesis appendix A; its published MATLAB figure is about 2.5 m)",
            ConstantTorque(8.2, 8.2), 5.0, terrain=Plane.from_degrees(10.0),
            references=(Reference("distance", matlab=2.5,
                                  note="the listing as printed: a reproduction check of the "
                                       "thesis-listing model, not a measurement"),)),
        Scenario(
            "circle-flat", "Right side driven at twice the left (20 / 10 N·m), flat, 10 s "
            "(thesis 4.2.1, ADAMS only; a closed circle)",
            ConstantTorque(10.0, 20.0), 10.0, drive=_CIRCLE_DRIVE),
        Scenario(
            "circle-uphill", "20 / 10 N·m starting up a +10° plane, 10 s (thesis 4.2.1, ADAMS "
            "only; cannot complete the circle, drifts down the slope)",
            ConstantTorque(10.0, 20.0), 10.0, terrain=Plane.from_degrees(10.0),
            drive=_CIRCLE_DRIVE),
        Scenario(
            "circle-downhill", "20 / 10 N·m starting down a −10° plane, 10 s (thesis 4.2.1, "
            "ADAMS only; slides down, then recovers a curve)",
            ConstantTorque(10.0, 20.0), 10.0, terrain=Plane.from_degrees(-10.0),
            drive=_CIRCLE_DRIVE),
        *(Scenario(
            f"circle-{name}-speed", f"Right wheels at twice the left's rim speed (0.5 / 0.25 m/s, "
            f"prescribed, as ADAMS was driven), {label}, 10 s (thesis 4.2.1; the speeds are "
            "ours: the thesis gives none). Needs a model with wheel spin: --model slip or "
            "--backend mujoco",
            PrescribedSpeed.constant(0.25, 0.5), 10.0, terrain=Plane.from_degrees(slope))
          for name, label, slope in (("flat", "flat", 0.0), ("uphill", "starting up +10°", 10.0),
                                     ("downhill", "starting down −10°", -10.0))),
    )
}


SILL_HEIGHT = 0.02
"""m: the ``sill`` scenario's sill (the P3-AT's rigid-wheel limit on the lab floor is 2.24 cm
for the sill's 1 cm edge radius, docs/terrain.md "Contact geometry, suspension and the
climbable sill")."""


def _ice_patch() -> FrictionMap:
    """µ = 0.1 (ice) over x ∈ [−0.5, 0.5] m, y ∈ [0.3, 0.9] m: the far half of the thesis
    curve's 0.63 m circle (centre near (0, 0.32) m)."""
    return FrictionMap(np.full((7, 11), 0.1), 0.1, (-0.5, 0.3), (("ice", 0.1),))


TERRAIN_SCENARIOS = (
    Scenario("sill", f"P3-AT at a 0.1 m/s crawl (PI) against a {100 * SILL_HEIGHT:g} cm sill "
             "15 cm wide, its face 0.45 m ahead, 10 s (vendor: 'sills of 9 cm')",
             SpeedCommand.constant(0.1, 0.1), 10.0,
             terrain=Step(SILL_HEIGHT, distance=0.45, width=0.15), model="body3d"),
    Scenario("bumps", "0.5 m/s (PI) over random bumps, 1 cm RMS, 1 m wavelength (seed 0), 8 s",
             SpeedCommand.constant(0.5, 0.5), 8.0, terrain=Bumps.random(0.01, 1.0, seed=0),
             model="body3d"),
    Scenario("ramp-entry", "0.5 m/s (PI) from flat onto a 10° ramp, 1 m ahead, rounded over "
             "0.5 m radius, 5 s", SpeedCommand.constant(0.5, 0.5), 5.0,
             terrain=Ramp(math.radians(10.0), distance=1.0, radius=0.5), model="body3d"),
    Scenario("side-slope", "0.3 m/s (PI) across a 20° slope (left side up), 6 s; the tip "
             "margin is in the outputs (tip_margin, m)", SpeedCommand.constant(0.3, 0.3), 6.0,
             terrain=Plane.from_degrees(20.0, 90.0), model="body3d"),
    Scenario("ice-curve", "the thesis curve (right 9 N·m, left −5 N·m, 5 s) with an ice "
             "patch (µ 0.1) over the far half of its circle",
             ConstantTorque(-5.0, 9.0), 5.0, terrain=Plane(friction_map=_ice_patch()),
             model="body3d"),
)
"""Built-in runs on ground other than one plane (model ``body3d``)."""
REGISTRY.update({s.name: s for s in TERRAIN_SCENARIOS})


def default_model(scenario: Scenario | None) -> str:
    """The model ``skidsteer run`` takes without ``--model``: the scenario's own
    (:attr:`Scenario.model`), else ``body3d`` where its ground is not a plane with one µ
    (the plane models cannot run there), else ``coulomb`` (the thesis's model)."""
    if scenario is not None and scenario.model is not None:
        return scenario.model
    if scenario is not None and not scenario.terrain.is_plane:
        return "body3d"
    return "coulomb"


def get(name: str) -> Scenario:
    """Built-in scenario by name."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ParameterError(
            f"scenario {name!r}: unknown; built-in scenarios are {sorted(REGISTRY)} "
            "(or give a scenario TOML file)") from None


def resolve(name_or_path: str) -> Scenario:
    """A built-in name, or a path to a scenario TOML file."""
    if name_or_path in REGISTRY:
        return REGISTRY[name_or_path]
    if name_or_path.endswith(".toml") or os.path.sep in name_or_path:
        return load(name_or_path)
    return get(name_or_path)


def _numbers(table: dict[str, Any], key: str) -> tuple:
    """``inputs.KEY`` as a tuple: it must be a TOML array (its items are checked by the
    schedule, which names the bad one)."""
    v = table.get(key, [])
    if not isinstance(v, list):
        raise ParameterError(f"inputs.{key} = {v!r}: must be an array of numbers, e.g. "
                             f"{key} = [0.0, 1.0]")
    return tuple(v)


def _table(data: dict[str, Any], key: str, allowed: set[str]) -> dict[str, Any]:
    t = data.get(key, {})
    if not isinstance(t, dict):
        raise ParameterError(f"{key}: expected a table")
    unknown = sorted(set(t) - allowed)
    if unknown:
        raise ParameterError(f"{key}.{unknown[0]}: unknown key; allowed: {sorted(allowed)}")
    return t


def from_dict(data: dict[str, Any], base_dir: str | os.PathLike = ".") -> Scenario:
    """Scenario from the TOML layout::

        name = "my-run"
        description = "..."          # optional
        duration = 5.0               # s
        model = "body3d"             # optional: the model it is meant for (skidsteer run)
        [terrain]                    # optional; degrees (skidsteer.physics.terrain.io for the rest:
        slope_deg = 10.0             # heightmap, step, ramp, bumps, friction map)
        uphill_deg = 0.0
        [initial]                    # optional
        x = 0.0                      # m (plane frame)
        y = 0.0
        heading_deg = 0.0
        vx = 0.0                     # m/s (body)
        vy = 0.0
        yaw_rate = 0.0               # rad/s
        [inputs]
        type = "constant"            # left = .., right = ..   (N·m)
        # type = "piecewise"         # times = [..] (s), left = [..], right = [..]
        # type = "csv"               # path = "torques.csv" (columns t, tau_left, tau_right)
        # type = "hold"              # wheels locked
        # type = "speed" / "pid"     # rim speeds (m/s) left, right [, times]: prescribed, or
        #                            # tracked by the PI controller (slip model only)
        [drive]                      # optional overrides of the vehicle's drive limits
        max_side_torque = 20.0
        [[reference]]                # optional
        quantity = "distance"
        measured = 4.62              # or inferred = .. with inference = "how, assuming what"
        sigma = 0.05                 # optional: its standard uncertainty (calibrate --on FILE)
    """
    allowed = {"name", "description", "duration", "terrain", "initial", "inputs", "drive",
               "reference", "model"}
    check_keys(data, "scenario", allowed, required=("name", "duration", "inputs"))
    terrain = terrain_from_table(data.get("terrain", {}), base_dir)
    ini = _table(data, "initial", {"x", "y", "heading_deg", "vx", "vy", "yaw_rate"})
    initial = InitialState(
        x=ini.get("x", 0.0), y=ini.get("y", 0.0),
        heading=deg_to_rad(ini.get("heading_deg", 0.0), "initial.heading_deg"),
        vx=ini.get("vx", 0.0), vy=ini.get("vy", 0.0), yaw_rate=ini.get("yaw_rate", 0.0))
    inp = _table(data, "inputs", {"type", "left", "right", "times", "path"})
    kind = inp.get("type")
    if kind == "constant":
        inputs: Schedule = ConstantTorque(inp.get("left"), inp.get("right"))
    elif kind == "piecewise":
        inputs = PiecewiseTorque(*(_numbers(inp, k) for k in ("times", "left", "right")))
    elif kind == "csv":
        if "path" not in inp:
            raise ParameterError("inputs.path: missing (CSV with columns t, tau_left, tau_right)")
        if not isinstance(inp["path"], str) or not inp["path"]:
            raise ParameterError(f"inputs.path = {inp['path']!r}: must be a file name (a "
                                 "string, relative to the scenario file)")
        inputs = read_torque_csv(Path(base_dir) / inp["path"])
    elif kind == "hold":
        inputs = Hold()
    elif kind in ("speed", "pid"):
        cls = PrescribedSpeed if kind == "speed" else SpeedCommand
        if "times" in inp:
            inputs = cls(*(_numbers(inp, k) for k in ("times", "left", "right")))
        else:
            inputs = cls.constant(inp.get("left"), inp.get("right"))
    else:
        raise ParameterError(
            f"inputs.type = {kind!r}: must be one of 'constant', 'piecewise', 'csv', 'hold', "
            "'speed', 'pid'")
    drive = _table(data, "drive", {"max_side_torque", "no_load_speed"})
    refs = data.get("reference", [])
    if not isinstance(refs, list):
        raise ParameterError("reference: expected an array of tables ([[reference]])")
    references = []
    for i, r in enumerate(refs):
        if not isinstance(r, dict):
            raise ParameterError(f"reference[{i}] = {r!r}: expected a table ([[reference]])")
        check_keys(r, f"reference[{i}]", {"quantity", "measured", "matlab", "adams", "note",
                                          "inferred", "inference", "sigma"}, required=("quantity",))
        for k in ("note", "inference"):
            if not isinstance(r.get(k, ""), str):
                raise ParameterError(f"reference[{i}].{k} = {r[k]!r}: must be a string")
        references.append(Reference(**r))
    return Scenario(name=str(data["name"]), description=str(data.get("description", "")),
                    inputs=inputs, duration=data["duration"], terrain=terrain, initial=initial,
                    references=tuple(references), drive=dict(drive), model=_model(data))


def _model(data: dict[str, Any]) -> str | None:
    """The scenario file's optional ``model`` key, one of the registered models."""
    if "model" not in data:
        return None
    from .models import MODELS

    if data["model"] not in MODELS:
        raise ParameterError(f"model = {data['model']!r}: must be one of {sorted(MODELS)}")
    return data["model"]


def load(path: str | os.PathLike) -> Scenario:
    """Read a scenario TOML file (CSV inputs are relative to it)."""
    data = read_toml(path, "scenario")
    with in_file(path, "scenario"):
        return from_dict(data, base_dir=Path(path).parent)


@dataclass(frozen=True)
class Run:
    """What a simulation needs, resolved from a scenario and explicit overrides."""

    vehicle: object
    scenario: Scenario | None
    inputs: Schedule
    terrain: Terrain
    duration: float
    initial: InitialState


def prepare_run(vehicle, scenario, inputs=None, terrain=None, duration=None,
                initial=None) -> Run:
    """Resolve a scenario (object or registered name/TOML path) and explicit overrides into a
    :class:`Run`: explicit arguments win, the scenario's drive overrides are applied to the
    vehicle, and the defaults are the Pioneer 3-AT, flat ground and rest at the origin."""
    from .vehicle import Vehicle, pioneer3at

    if vehicle is not None and not isinstance(vehicle, Vehicle):
        raise ParameterError(f"vehicle = {vehicle!r}: must be a skidsteer.Vehicle")
    if scenario is not None and not isinstance(scenario, (str, os.PathLike, Scenario)):
        raise ParameterError(f"scenario = {scenario!r}: must be a Scenario, a built-in name "
                             "or a scenario TOML path")
    vehicle = vehicle or pioneer3at()
    sc = resolve(os.fspath(scenario)) if isinstance(scenario, (str, os.PathLike)) else scenario
    if sc is not None:
        inputs = inputs if inputs is not None else sc.inputs
        terrain = terrain if terrain is not None else sc.terrain
        duration = duration if duration is not None else sc.duration
        initial = initial if initial is not None else sc.initial
        if sc.drive:
            vehicle = vehicle.with_changes(**{f"drive.{k}": v for k, v in sc.drive.items()})
    if inputs is None:
        raise ParameterError("inputs: give a scenario or an input schedule")
    terrain = terrain or FLAT
    if not isinstance(terrain, Terrain):
        raise ParameterError(f"terrain = {terrain!r}: must be a skidsteer.physics.terrain.Terrain "
                             "(Plane, Heightmap, Step, Ramp, Bumps)")
    initial = initial or InitialState()
    terrain.check_covers(initial.x, initial.y)
    return Run(vehicle=vehicle, scenario=sc, inputs=inputs, terrain=terrain,
               duration=positive_seconds(duration, "duration"), initial=initial)
