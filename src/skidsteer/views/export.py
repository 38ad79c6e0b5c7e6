"""Multibody descriptions generated from a :class:`~skidsteer.vehicle.Vehicle`: MJCF and URDF.

Nothing here is hand-kept: every number comes from the vehicle (and, for MJCF, the terrain).
Frames are REP-103 (x forward, y left, z up), SI units. The chassis frame's origin is the
vehicle's CG; the wheel centres sit at body ``(xᵢ, yᵢ, r − h)`` (``(xᵢ, yᵢ)`` from
:meth:`Vehicle.wheel_positions`), so the CG is ``h`` above the ground when the wheels touch it.

Mass split (:func:`mass_layout`). The vehicle's mass and inertia are the whole robot's. Each
wheel gets ``WHEEL_MASS_FRACTION`` of the mass — the vendor description's 1.2 kg wheel
(``amr-ros-config`` ``pioneer3at.urdf.xacro``, shared/NOTES.md) on the thesis's 35.833 kg robot,
scaled with mass for other vehicles — as a uniform solid cylinder of the vehicle's wheel radius
and width (``I_spin = m r²/2``, ``I_⊥ = m (3r² + w²)/12``). The chassis takes the rest, with
its CG moved so that the assembly's CG is the vehicle's, and the inertia left after removing the
wheels' own inertia and their parallel-axis terms (Steiner):
``I_c = I − Σ(I_w + m_w (|p|²𝟙 − p pᵀ)) − m_c (|c|²𝟙 − c cᵀ)``.

Inertia adjustment. Table 2.3 is not a rigid body's inertia: Izz = 0.4101 kg·m² exceeds
Ixx + Iyy = 0.3885, and Ixx, Iyy are even smaller than what four 1.2 kg wheels 0.134 m below
the CG contribute on their own, so the chassis remainder has negative roll and pitch moments,
which MuJoCo (and any physics engine) rejects. We keep mass, CG and Izz exactly (Izz is the one
moment the planar model uses, and it governs turning) and raise the chassis's roll and pitch
moments to at least ``0.505 I_c,zz`` — just past half its yaw moment, the smallest equal pair the
triangle inequality allows. :attr:`MassLayout.vehicle_inertia` reports the assembly's resulting
moments (for the preset about 0.36 / 0.29 / 0.4101 kg·m²) and :attr:`MassLayout.adjusted` says
whether the rule acted. Roll and pitch moments only set how fast the chassis rocks on its soft
contacts, not the planar motion.

Collision geometry. MJCF wheels collide as **spheres** of the wheel radius centred on the wheel:
a sphere on a plane makes one contact point directly below the centre, where the planar model
puts it, whereas a cylinder makes two at the tread edges (a lateral lever that the planar model
does not have and that makes cars crab; mujoco issue 57, NOTES.md). The cylinder is kept as a
visual geom. The chassis box is visual only; only the wheels touch the ground. URDF wheels
collide as cylinders (the Gazebo convention; URDF has no per-geom choice of contact model).

Tyres (:func:`suspension_slides`). Each MJCF wheel body rides on a slide joint along chassis z
with the tyre's radial stiffness and damping (:func:`skidsteer.physics.loads.tyre_spring`, the
tyre of :mod:`skidsteer.models.body3d`), or on the ``[suspension]``'s spring where the vehicle
has one. Without it the rigid chassis stands on four stiff MuJoCo contacts, which MuJoCo's
sliding contacts lift by more than they sink, and the skidding robot hops (docs/mujoco.md, "The
drive in the loop").

Ground beyond a plane (:func:`hfield_of`). A heightmap, step, ramp or bumps is written as a
MuJoCo height field: ``<hfield nrow ncol size="rx ry z_top z_base" elevation="...">`` and a
``type="hfield"`` geom at the grid's centre, at the lowest height. MuJoCo's conventions, checked
by tests/test_terrain_mujoco.py with ``mj_ray``: the field spans ``[−rx, rx] × [−ry, ry]`` about
the geom with its corner nodes on the edges; the elevation values are rescaled by MuJoCo to
[0, 1] (minimum 0, maximum 1) and multiplied by ``z_top``, so we write ``(z − z_min)/(z_max −
z_min)`` and ``z_top = z_max − z_min``; the attribute lists its rows from +y down (an image's top
row first), so our rows (row 0 at the lowest y) are written in reverse; ``z_base`` is the depth
of the solid below ``z_min``. MuJoCo collides with the field as two flat triangles per cell
(piecewise linear), so the field is sampled from our bicubic ground on a finer grid
(:data:`HFIELD_REFINE` nodes per heightmap cell, a quarter of a step's edge radius, a
twentieth of a ramp's transition radius, 1/24 of the shortest bump wavelength), so that MuJoCo's
ground is ours within the sampling cell: the gap is at most ``c²/8 · max|z''|`` for a cell c
(linear interpolation's bound), which the test checks. A friction map cannot be written into a
file (MuJoCo's friction is one per geom); with ``wheel_grounds`` the ground is written once per
wheel, so that the MuJoCo backend can give each wheel's contact the map's µ under it.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from ..physics.terrain import FLAT, Bumps, Heightmap, Plane, Ramp, Step, Terrain
from ..vehicle import STANDARD_GRAVITY, ParameterError, Vehicle, atomic_write_text

WHEEL_MASS_FRACTION = 1.2 / 35.833
"""Mass of one wheel / vehicle mass: the vendor's 1.2 kg wheel on the thesis's 35.833 kg robot."""

WHEEL_NAMES = ("wheel1_fl", "wheel2_fr", "wheel3_rl", "wheel4_rr")
"""Wheel body / joint names, thesis numbering 1 FL, 2 FR, 3 RL, 4 RR."""

FORMATS = ("mjcf", "urdf")

_TRIANGLE_FLOOR = 0.505
"""Chassis roll and pitch moments are raised to at least this fraction of its yaw moment."""


@dataclass(frozen=True)
class ContactSettings:
    """MuJoCo solver and contact settings; docs/mujoco.md, "Contact setting", says why each.

    Attributes
    ----------
    timestep : float
        Integration step, s.
    integrator : str
        MJCF ``option/integrator``.
    cone : str
        Friction cone, ``"elliptic"`` or ``"pyramidal"``.
    impratio : float
        Ratio of frictional to normal constraint impedance (elliptic cones only).
    noslip_iterations : int
        Iterations of the noslip post-processor, which removes soft-contact creep.
    solref : tuple[float, float]
        Contact time constant (s) and damping ratio.
    solimp : tuple[float, float, float]
        Contact impedance ``d0, dwidth, width`` (dimensionless, dimensionless, m).
    """

    timestep: float = 1e-3
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 20
    solref: tuple[float, float] = (0.02, 1.0)
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)

    def __post_init__(self) -> None:
        if not (isinstance(self.timestep, (int, float)) and math.isfinite(self.timestep)
                and 0 < self.timestep <= 0.01):
            raise ParameterError(f"timestep = {self.timestep!r} s: must be in (0, 0.01] s")
        if not (math.isfinite(self.impratio) and self.impratio > 0):
            raise ParameterError(f"impratio = {self.impratio!r}: must be a positive number")
        if self.solref[0] < 2 * self.timestep:
            raise ParameterError(
                f"solref[0] = {self.solref[0]} s: must be at least 2 timesteps "
                f"({2 * self.timestep:g} s); MuJoCo would silently raise it")


@dataclass(frozen=True)
class MassLayout:
    """How the vehicle's mass is shared between chassis and wheels (body axes, SI).

    Attributes
    ----------
    wheel_mass : float
        Mass of one wheel, kg.
    wheel_inertia : tuple[float, float]
        ``(I_spin, I_⊥)`` of one wheel about its centre, kg·m².
    wheel_centres : np.ndarray
        (4, 3) wheel centres in chassis axes (origin at the vehicle CG), m.
    chassis_mass : float
        kg.
    chassis_com : np.ndarray
        (3,) chassis CG in chassis axes, m.
    chassis_inertia : np.ndarray
        (3, 3) chassis inertia about its own CG, chassis axes, kg·m², after the adjustment.
    vehicle_inertia : np.ndarray
        (3, 3) the assembly's inertia about the vehicle CG, kg·m² (equals the vehicle's unless
        ``adjusted``).
    adjusted : bool
        True if the chassis's roll/pitch moments had to be raised (module docstring).
    """

    wheel_mass: float
    wheel_inertia: tuple[float, float]
    wheel_centres: np.ndarray
    chassis_mass: float
    chassis_com: np.ndarray
    chassis_inertia: np.ndarray
    vehicle_inertia: np.ndarray
    adjusted: bool


def _steiner(m: float, p: np.ndarray) -> np.ndarray:
    """Parallel-axis term ``m (|p|² 𝟙 − p pᵀ)``, kg·m²."""
    return m * (float(p @ p) * np.eye(3) - np.outer(p, p))


def mass_layout(vehicle: Vehicle) -> MassLayout:
    """Split the vehicle's mass and inertia into chassis and wheels (module docstring)."""
    g, mp = vehicle.geometry, vehicle.mass
    r, w = g.wheel_radius, g.wheel_width
    if not r < g.cg_height:
        raise ParameterError(f"geometry.cg_height = {g.cg_height} m: must exceed the wheel "
                             f"radius {r} m for the multibody model (CG above the axles)")
    mw = WHEEL_MASS_FRACTION * mp.mass
    spin, perp = mw * r * r / 2, mw * (3 * r * r + w * w) / 12
    centres = np.array([(x, y, r - g.cg_height) for x, y in vehicle.wheel_positions()])
    mc = mp.mass - 4 * mw
    com = -mw * centres.sum(axis=0) / mc
    wheels = sum(np.diag([perp, spin, perp]) + _steiner(mw, p) for p in centres)
    ic = np.diag([mp.ixx, mp.iyy, mp.izz]) - wheels - _steiner(mc, com)
    if not ic[2, 2] > 0:
        raise ParameterError(
            f"mass.izz = {mp.izz} kg*m^2: smaller than the wheels' own share "
            f"({mp.izz - ic[2, 2]:.4g} kg*m^2 with {mw:.3g} kg wheels); no rigid chassis fits")
    floor = _TRIANGLE_FLOOR * ic[2, 2]
    adjusted = bool(ic[0, 0] < floor or ic[1, 1] < floor)
    ic[0, 0], ic[1, 1] = max(ic[0, 0], floor), max(ic[1, 1], floor)
    ev = np.linalg.eigvalsh(ic)
    if ev[0] <= 0 or ev[2] > ev[0] + ev[1]:
        raise ParameterError(f"mass: the chassis inertia left after the wheels, principal "
                             f"moments {ev.round(5).tolist()} kg*m^2, is not a rigid body's")
    total = ic + _steiner(mc, com) + wheels
    return MassLayout(mw, (spin, perp), centres, mc, com, ic, total, adjusted)


def wheel_armature(vehicle: Vehicle) -> float:
    """Armature of each wheel hinge, kg·m², so that a side rotates with ``motor.side_inertia``.

    ``motor.side_inertia`` ``J`` is one side's whole rotating inertia about the wheel axle:
    both wheels, chain and gears, and the two motor rotors reflected through the gear ratio,
    ``J = 2 I_spin + J_rest`` with ``J_rest = n J_rotor G² + J_gears`` (a rotor turning ``G``
    times faster stores ``G²`` times the energy of the same inertia at wheel speed). The
    MuJoCo model already carries each wheel body's own spin inertia ``I_spin = m_w r²/2``
    (:func:`mass_layout`); the two hinges of a side are chained (``q_rear = q_front``), so
    their generalised inertias add, and giving each hinge an armature (MuJoCo: a rotor
    inertia added to the joint's diagonal of the mass matrix, MJCF ``joint/armature``)

        ``A = J/2 − I_spin``

    makes the side's rotating inertia ``2 (I_spin + A) = J``. For the preset
    ``A = 0.034/2 − 0.00693 = 0.01007 kg·m²``. A vehicle without a ``[motor]`` table gets
    ``A = 0``: the wheels' own inertia only.

    Raises
    ------
    ParameterError
        ``side_inertia`` smaller than the two wheel bodies' own spin inertia.
    """
    if vehicle.motor is None:
        return 0.0
    lay = mass_layout(vehicle)
    spin = lay.wheel_inertia[0]
    j = vehicle.motor.side_inertia
    if j < 2 * spin:
        raise ParameterError(
            f"motor.side_inertia = {j} kg*m^2: smaller than the side's two wheels' own spin "
            f"inertia {2 * spin:.4g} kg*m^2 (wheels of {lay.wheel_mass:.3g} kg, "
            "radius r, as uniform cylinders); it must include them")
    return j / 2 - spin


# --------------------------------------------------------------------------------------------
# MJCF

def _f(*values: float) -> str:
    return " ".join(f"{v:.10g}" for v in values)


def _quat(r: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method, w ≥ 0 branch)."""
    t = np.trace(r)
    if t > 0:
        s = 2 * math.sqrt(1 + t)
        q = (s / 4, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * math.sqrt(1 + r[i, i] - r[j, j] - r[k, k])
        v = [0.0, 0.0, 0.0]
        v[i], v[j], v[k] = s / 4, (r[j, i] + r[i, j]) / s, (r[k, i] + r[i, k]) / s
        q = ((r[k, j] - r[j, k]) / s, *v)
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


HFIELD_REFINE = 4
"""Height-field nodes per heightmap cell (:func:`hfield_of`)."""

HFIELD_MAX_NODES = 4_000_000
"""A larger height field is refused (the MJCF text would be ~40 MB): give a smaller extent."""


@dataclass(frozen=True)
class HField:
    """A terrain sampled for MuJoCo: heights ``z`` (nrow, ncol; m, world) at
    ``(x0 + i·dx, y0 + j·dy)``, row j along y (row 0 at the lowest y)."""

    z: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float

    def mjcf(self, base: float = 0.1) -> tuple[str, str]:
        """The ``<hfield>`` asset and the ground geom's shape attributes (module docstring:
        MuJoCo's conventions); ``base`` (m) the depth of the solid below the lowest point."""
        nrow, ncol = self.z.shape
        lo, hi = float(self.z.min()), float(self.z.max())
        top = hi - lo
        norm = np.flipud((self.z - lo) / top) if top > 0 else np.zeros_like(self.z)
        rx, ry = (ncol - 1) * self.dx / 2, (nrow - 1) * self.dy / 2
        elevation = " ".join(f"{v:.7g}" for v in norm.ravel())
        asset = (f'    <hfield name="ground" nrow="{nrow}" ncol="{ncol}" '
                 f'size="{_f(rx, ry, max(top, 1e-9), base)}" elevation="{elevation}"/>')
        return asset, (f'type="hfield" hfield="ground" '
                       f'pos="{_f(self.x0 + rx, self.y0 + ry, lo)}"')


def hfield_of(terrain: Terrain, extent=None, cell=None) -> HField:
    """``terrain`` sampled for MuJoCo (module docstring) over ``extent`` = (x_min, x_max, y_min,
    y_max) m (default: a heightmap's map; required for an analytic shape), ``cell`` (m) the
    sampling step (default: fine enough for MuJoCo's triangles to follow our ground, as the
    module docstring says). A step or ramp along world x or y is sampled finely along its
    profile only (it is constant across it, so coarse rows there are exact)."""
    if isinstance(terrain, Plane) or not isinstance(terrain, Terrain):
        raise ParameterError(f"terrain = {terrain!r}: hfield_of takes a heightmap or an "
                             "analytic shape (a plane is written as a plane geom)")
    if extent is None:
        if not isinstance(terrain, Heightmap):
            raise ParameterError(f"extent: required for {terrain.describe()} (an analytic "
                                 "ground has no edges): (x_min, x_max, y_min, y_max) in m")
        extent = terrain.extent
    x0, x1, y0, y1 = (float(v) for v in extent)
    if not (x1 > x0 and y1 > y0):
        raise ParameterError(f"extent = {extent!r}: must be (x_min, x_max, y_min, y_max) with "
                             "x_max > x_min and y_max > y_min, m")
    along = None
    if isinstance(terrain, Heightmap):
        c = terrain.cell_size / HFIELD_REFINE
    elif isinstance(terrain, Step):
        c = terrain.edge_radius / 4
        along = terrain.direction
    elif isinstance(terrain, Ramp):
        c = terrain.radius / 20
        along = terrain.direction
    elif isinstance(terrain, Bumps):
        c = 2 * math.pi / float(np.max(np.hypot(terrain.waves[:, 0], terrain.waves[:, 1]))) / 24
    else:
        raise ParameterError(f"terrain = {terrain.describe()}: no MuJoCo height field for "
                             "this type")
    c = float(cell) if cell is not None else c
    cx = cy = c
    if along is not None and cell is None:
        if abs(math.sin(along)) < 1e-12:
            cy = min(0.25, y1 - y0)
        elif abs(math.cos(along)) < 1e-12:
            cx = min(0.25, x1 - x0)
    nx = max(2, math.ceil((x1 - x0) / cx) + 1)
    ny = max(2, math.ceil((y1 - y0) / cy) + 1)
    if nx * ny > HFIELD_MAX_NODES:
        raise ParameterError(f"extent = {extent!r}: {ny} x {nx} height-field nodes at "
                             f"{cx:g} x {cy:g} m; at most {HFIELD_MAX_NODES} (give a smaller "
                             "extent or a coarser cell)")
    xs = np.linspace(x0, x1, nx)
    ys = np.linspace(y0, y1, ny)
    xx, yy = np.meshgrid(xs, ys)
    return HField(terrain.height(xx, yy), x0, y0, xs[1] - xs[0], ys[1] - ys[0])


def suspension_slides(vehicle: Vehicle, wheel_mass: float) -> list[str]:
    """Per wheel (1..4) the slide joint (MJCF text) between chassis and wheel: the
    ``[suspension]``'s spring where the vehicle has one, else the tyre's radial compliance.

    Each wheel body slides along chassis z on a ``type="slide"`` joint with a spring of
    ``stiffness`` (N/m) and ``damping`` (N·s/m) about ``springref = 0``; ``q`` is the
    compression, positive pushing the wheel up towards the chassis.

    * ``[suspension]``: ``<joint name="suspN">`` with the spring's stiffness and damping, at
      full droop unstretched (no preload, as :class:`~skidsteer.vehicle.Suspension` says), and
      ``range = [0, travel]``, the bump stop its upper limit. The tyre is rigid (MuJoCo's
      contact), as in :mod:`skidsteer.models.body3d`, where the tyre acts only past the travel.
    * Otherwise ``<joint name="tyreN">``, the tyre: ``(k_t, c_t)`` of
      :func:`~skidsteer.physics.loads.tyre_spring` (2 mm deflection under ``m g/4``, damping
      ratio 0.3 for a corner), the same tyre as :mod:`skidsteer.models.body3d`'s, unlimited
      (an airborne wheel hangs ``m_w g / k_t`` = 0.27 mm below its unloaded place on the
      preset). A tyre is a compliant element, not MuJoCo's stiff contact: without it the
      skidding robot stands on four contacts that sink 0.2-0.3 mm and that MuJoCo's sliding
      contact lifts by 0.6 mm (docs/mujoco.md, "The drive in the loop"), so a skid turn
      unloads whole wheels for a quarter of the milliseconds; on the tyre the same lift moves
      a wheel's load by ``k_t`` × 0.6 mm ≈ 26 N. The whole wheel rides on the spring (an
      unsprung mass; on the real robot the hub is rigid and only the tread deflects), since
      the contact sphere has to turn with the wheel's hinge.

    The wheel body stays at the rigid layout's centre, and that is the joint's ``ref``: the
    static compression ``(Nᵢ − m_w g)/k`` (the sprung load: the static split
    :func:`~skidsteer.physics.loads.static_loads` less the wheel's own weight, which the
    contact carries directly; a suspension's at most its travel), so the model starts
    (``qpos0 = ref``) at its static equilibrium with the CG at the vehicle's ``cg_height``, as
    in :mod:`skidsteer.models.body3d`, and full droop is ``ref`` below it."""
    from ..physics.loads import static_loads, tyre_spring

    s = vehicle.suspension
    sprung = [n - wheel_mass * STANDARD_GRAVITY for n in static_loads(vehicle, FLAT, 0.0)]
    if s is None:
        k, c = tyre_spring(vehicle.mass.mass)
        return [f'        <joint name="tyre{i + 1}" type="slide" axis="0 0 1" '
                f'stiffness="{k:.10g}" damping="{c:.10g}" springref="0" '
                f'ref="{max(n, 0.0) / k:.10g}"/>\n' for i, n in enumerate(sprung)]
    rest = [min(max(n, 0.0) / s.stiffness, s.travel) for n in sprung]
    return [f'        <joint name="susp{i + 1}" type="slide" axis="0 0 1" '
            f'range="0 {s.travel:.10g}" stiffness="{s.stiffness:.10g}" '
            f'damping="{s.damping:.10g}" springref="0" ref="{rest[i]:.10g}"/>\n'
            for i in range(4)]


def to_mjcf(vehicle: Vehicle, terrain: Terrain = FLAT, *, mode: str = "torque",
            settings: ContactSettings | None = None, mujoco_defaults: bool = False,
            extent=None, wheel_grounds: bool = False) -> str:
    """MJCF text for ``vehicle`` standing at rest at the plane origin, heading 0.

    Parameters
    ----------
    vehicle : Vehicle
    terrain : Terrain
        A plane: the ground plane is tilted by ``terrain.rotation()`` (``R_WP``); gravity
        stays along world −z, so MuJoCo's world frame is the package's world frame W. Any other
        ground: a height field (:func:`hfield_of`, over ``extent``), the robot above the
        ground's height at the origin, level.
    mode : {"torque", "speed", "hold"}
        Drive: ``"torque"`` a motor per wheel (control = wheel torque, N·m), the two wheels of a
        side chained by a joint equality ``q_rear = q_front``; ``"hold"`` every wheel locked
        at angle 0 by a joint equality ``lock1..4``; ``"speed"`` the same locks, whose target
        angles (``eq_data[0]``) :mod:`skidsteer.backends.mujoco` advances every step at the
        prescribed wheel speed: an ideal speed source (:class:`~skidsteer.physics.drive.
        PrescribedSpeed`) without a servo's steady tracking error or torque limit (loaded as
        it is, the model holds its wheels). The equalities use the stiffest time constant
        MuJoCo accepts, two time steps (a 20 ms lock would let a held wheel on a 10° slope
        turn by 6 mrad).
    settings : ContactSettings
    mujoco_defaults : bool
        Leave every solver, integrator, time-step and contact-softness setting at MuJoCo's
        defaults (no ``option`` attributes but gravity, no ``solref``/``solimp``/``condim``, no
        equality time constants): the model's geometry, masses, armature and friction only,
        for the baseline of :func:`skidsteer.backends.mujoco.rollout_baseline`.
    wheel_grounds : bool
        One copy of the ground per wheel, ``ground1..4`` (wheel i collides with copy i only,
        by contype/conaffinity bits; the copies have priority, so their friction is the
        contact's): :mod:`skidsteer.backends.mujoco` sets each copy's µ every step to the
        friction map's at its wheel. A terrain with a friction map needs it (the file alone
        cannot say where the wheel is).

    Returns
    -------
    str
        The MJCF document. Each wheel body rides on the slide joint of
        :func:`suspension_slides` (``tyre1..4``, or ``susp1..4`` with a ``[suspension]``), also
        with ``mujoco_defaults`` (the tyre is the vehicle's, not a solver setting). The wheel
        hinges carry :func:`wheel_armature`; MuJoCo's energy
        computation is enabled. Rolling resistance (a torque ``−fr Nᵢ r sign ω`` on each
        wheel) and the drive laws (torque envelope, DC motor, PI loop) are applied by
        :mod:`skidsteer.backends.mujoco` at run time; MJCF cannot express them, so a model
        loaded elsewhere rolls without them.
    """
    if mode not in ("torque", "speed", "hold"):
        raise ParameterError(f"mode = {mode!r}: must be 'torque', 'speed' or 'hold'")
    s = settings or ContactSettings()
    lay = mass_layout(vehicle)
    armature = wheel_armature(vehicle)
    g = vehicle.geometry
    mu = vehicle.tyre.friction_coefficient
    plane = isinstance(terrain, Plane)
    if terrain.friction_map is not None and not wheel_grounds:
        raise ParameterError(f"terrain ({terrain.describe()}): has a friction map; MuJoCo's "
                             "friction is one per geom, so an MJCF file cannot carry it "
                             "(simulate_mujoco runs it, setting each wheel's ground µ as it "
                             "goes)")
    r_wp = terrain.rotation() if plane else np.eye(3)
    ground_quat = _f(*_quat(r_wp))
    start = r_wp @ np.array([0.0, 0.0, g.cg_height])
    if not plane:
        hf = hfield_of(terrain, extent)
        start = start + [0.0, 0.0, float(terrain.height(0.0, 0.0))]
    ic = lay.chassis_inertia
    full = _f(ic[0, 0], ic[1, 1], ic[2, 2], ic[0, 1], ic[0, 2], ic[1, 2])
    spin, perp = lay.wheel_inertia
    if mujoco_defaults:
        contact = f'friction="{mu:.10g} 0.005 0.0001"'  # MuJoCo's default spin/roll values
        option = f'  <option gravity="0 0 {-STANDARD_GRAVITY:.10g}"/>'
        stiff = ""
    else:
        contact = (f'condim="3" friction="{mu:.10g} 0 0" solref="{_f(*s.solref)}" '
                   f'solimp="{_f(*s.solimp)}"')
        option = (f'  <option timestep="{s.timestep:.10g}" integrator="{s.integrator}" '
                  f'cone="{s.cone}" impratio="{s.impratio:.10g}" '
                  f'noslip_iterations="{s.noslip_iterations}" '
                  f'gravity="0 0 {-STANDARD_GRAVITY:.10g}">\n'
                  '    <flag energy="enable"/>\n  </option>')
        stiff = f' solref="{_f(2 * s.timestep, 1)}"'  # stiffest MuJoCo allows: two time steps
    box_z = g.wheel_radius - g.cg_height + g.body_height / 2
    box_x = (g.cg_to_front_axle - g.cg_to_rear_axle) / 2
    wheels = []
    def wheel_bits(i):
        return (f'contype="{2 << i}" conaffinity="0"' if wheel_grounds else
                'contype="2" conaffinity="1"')

    slides = suspension_slides(vehicle, lay.wheel_mass)
    for i, (name, c) in enumerate(zip(WHEEL_NAMES, lay.wheel_centres)):
        wheels.append(
            f'      <body name="{name}" pos="{_f(*c)}">\n'
            f'{slides[i]}'
            f'        <joint name="{name}" type="hinge" axis="0 1 0" '
            f'armature="{armature:.10g}"/>\n'
            f'        <inertial pos="0 0 0" mass="{lay.wheel_mass:.10g}" '
            f'diaginertia="{_f(perp, spin, perp)}"/>\n'
            f'        <geom name="{name}_contact" type="sphere" size="{g.wheel_radius:.10g}" '
            f'{wheel_bits(i)} group="3" {contact}/>\n'
            f'        <geom name="{name}_visual" type="cylinder" '
            f'size="{_f(g.wheel_radius, g.wheel_width / 2)}" quat="0.7071067811865476 '
            f'0.7071067811865476 0 0" contype="0" conaffinity="0" group="1" rgba="0.1 0.1 0.1 1"/>\n'
            f'      </body>')
    act, eq = [], []
    if mode in ("hold", "speed"):
        eq = [f'    <joint name="lock{i + 1}" joint1="{n}" polycoef="0 0 0 0 0"{stiff}/>'
              for i, n in enumerate(WHEEL_NAMES)]
    else:
        eq = [f'    <joint name="chain_{side}" joint1="{WHEEL_NAMES[rear]}" '
              f'joint2="{WHEEL_NAMES[front]}" polycoef="0 1 0 0 0"{stiff}/>'
              for side, front, rear in (("left", 0, 2), ("right", 1, 3))]
        act = [f'    <motor name="drive{i + 1}" joint="{n}" gear="1"/>'
               for i, n in enumerate(WHEEL_NAMES)]
    if plane:
        asset, shape = [], f'type="plane" size="0 0 1" quat="{ground_quat}"'
    else:
        hasset, shape = hf.mjcf()
        asset = ["  <asset>", hasset, "  </asset>"]
    if wheel_grounds:
        ground = "\n".join(
            f'    <geom name="ground{i + 1}" {shape} contype="0" conaffinity="{2 << i}" '
            f'priority="1" {contact} rgba="0.6 0.6 0.55 1"/>' for i in range(4))
    else:
        ground = (f'    <geom name="ground" {shape} contype="1" conaffinity="2" {contact} '
                  'rgba="0.6 0.6 0.55 1"/>')
    return "\n".join([
        f"<mujoco model={quoteattr(vehicle.name)}>",
        ("  <!-- generated by skidsteer.views.export.to_mjcf: REP-103 axes, SI units; chassis origin at"
        " the vehicle CG -->"),
        '  <compiler angle="radian" autolimits="true"/>',
        option,
        *asset,
        "  <worldbody>",
        ground,
        f'    <body name="chassis" pos="{_f(*start)}" quat="{ground_quat}">',
        '      <freejoint name="chassis"/>',
        (f'      <inertial pos="{_f(*lay.chassis_com)}" mass="{lay.chassis_mass:.10g}" '
        f'fullinertia="{full}"/>'),
        (f'      <geom name="chassis_visual" type="box" '
        f'size="{_f(g.body_length / 2, g.body_width / 2, g.body_height / 2)}" '
        f'pos="{_f(box_x, 0, box_z)}" contype="0" conaffinity="0" group="1" '
        f'rgba="0.8 0.15 0.1 0.6"/>'),
        *wheels,
        "    </body>",
        "  </worldbody>",
        *(["  <equality>", *eq, "  </equality>"] if eq else []),
        *(["  <actuator>", *act, "  </actuator>"] if act else []),
        "</mujoco>",
        "",
    ])


# --------------------------------------------------------------------------------------------
# URDF

def _inertial(mass: float, com, i: np.ndarray) -> str:
    return (f'    <inertial>\n      <origin xyz="{_f(*com)}" rpy="0 0 0"/>\n'
            f'      <mass value="{mass:.10g}"/>\n'
            f'      <inertia ixx="{i[0, 0]:.10g}" ixy="{i[0, 1]:.10g}" ixz="{i[0, 2]:.10g}" '
            f'iyy="{i[1, 1]:.10g}" iyz="{i[1, 2]:.10g}" izz="{i[2, 2]:.10g}"/>\n'
            f'    </inertial>')


def to_urdf(vehicle: Vehicle) -> str:
    """URDF text: ``base_link`` (chassis, origin at the vehicle CG) and four wheel links on
    ``continuous`` joints about body y, with inertials (same split as :func:`mass_layout`),
    cylinder collision and visual geometry and Gazebo friction ``mu1 = mu2 = µ``."""
    lay = mass_layout(vehicle)
    g = vehicle.geometry
    mu = vehicle.tyre.friction_coefficient
    spin, perp = lay.wheel_inertia
    cyl = (f'<origin xyz="0 0 0" rpy="{math.pi / 2:.10g} 0 0"/>\n        <geometry><cylinder '
           f'radius="{g.wheel_radius:.10g}" length="{g.wheel_width:.10g}"/></geometry>')
    box_at = _f((g.cg_to_front_axle - g.cg_to_rear_axle) / 2, 0,
                g.wheel_radius - g.cg_height + g.body_height / 2)
    box = (f'<origin xyz="{box_at}" rpy="0 0 0"/>\n'
           f'        <geometry><box size="{_f(g.body_length, g.body_width, g.body_height)}"/>'
           f'</geometry>')
    parts = [
        '<?xml version="1.0"?>',
        f"<robot name={quoteattr(vehicle.name)}>",
        ("  <!-- generated by skidsteer.views.export.to_urdf: REP-103 axes, SI units; base_link origin "
        "at the vehicle CG -->"),
        '  <link name="base_link">',
        _inertial(lay.chassis_mass, lay.chassis_com, lay.chassis_inertia),
        f"    <visual>\n        {box}\n    </visual>",
        "  </link>",
    ]
    wheel_i = np.diag([perp, spin, perp])
    for name, c in zip(WHEEL_NAMES, lay.wheel_centres):
        parts += [
            f'  <link name="{name}">',
            _inertial(lay.wheel_mass, (0, 0, 0), wheel_i),
            f"    <visual>\n        {cyl}\n    </visual>",
            f"    <collision>\n        {cyl}\n    </collision>",
            "  </link>",
            f'  <joint name="{name}_joint" type="continuous">',
            '    <parent link="base_link"/>',
            f'    <child link="{name}"/>',
            f'    <origin xyz="{_f(*c)}" rpy="0 0 0"/>',
            '    <axis xyz="0 1 0"/>',
            "  </joint>",
            f'  <gazebo reference="{name}"><mu1>{mu:.10g}</mu1><mu2>{mu:.10g}</mu2></gazebo>',
        ]
    parts += ["</robot>", ""]
    return "\n".join(parts)


def write(vehicle: Vehicle, fmt: str, path: str | os.PathLike, terrain: Terrain = FLAT,
          extent=None) -> None:
    """Write ``vehicle`` as ``fmt`` (``"mjcf"`` or ``"urdf"``) to ``path``, atomically.

    ``terrain`` tilts the MJCF ground plane or becomes its height field (over ``extent``,
    :func:`hfield_of`); URDF has no ground and rejects anything but flat ground.
    """
    if fmt == "mjcf":
        text = to_mjcf(vehicle, terrain, extent=extent)
    elif fmt == "urdf":
        if not isinstance(terrain, Plane) or terrain.slope != 0:
            raise ParameterError("--slope-deg: URDF describes the robot only, it has no ground "
                                 "plane to tilt (use --format mjcf)")
        text = to_urdf(vehicle)
    else:
        raise ParameterError(f"format = {fmt!r}: must be one of {list(FORMATS)}")
    atomic_write_text(path, text)
