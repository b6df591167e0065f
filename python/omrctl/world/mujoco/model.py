"""MJCF model of the three-wheeled omnidirectional robot, built from its constants.

This module writes the model as text and does not import :mod:`mujoco`: the golden
file can be regenerated and checked anywhere.

**Geometry.**  The chassis body sits on a free joint; its frame origin is the robot's
geometric centre at axle height ``r`` above the floor, so the pose ``xi = [x_p, y_p,
theta]`` of (5)-(6) is the body frame's x, y and yaw.  Wheel i is at ``l n_i`` with
``n_i = (cos phi_i, sin phi_i)`` and ``phi = (0, +2 pi/3, -2 pi/3)`` (:data:`omrctl.world.plant.PHI`).
It rolls along ``t_i = (-sin phi_i, cos phi_i)``, the i-th row of H(0) in (6).  Its hinge
axis points radially inwards, ``-n_i``: a wheel spinning at ``+omega`` about ``-n_i`` moves
its centre by ``r omega ((-n_i) x z) = r omega t_i``, so positive ``omega_i`` drives along
``t_i`` as (5) says.

**Rollers.**  Each wheel carries :attr:`ModelOptions.rollers` passive rollers on hinge
joints, their axes tangent to the wheel circle.  A roller is an ellipsoid with semi-axes
``(A, B, B)``, ``A`` along its axis, so spinning it never changes its shape.  Its centre
is at ``d = r - B`` from the axle, so its outermost point touches the wheel circle.  ``A``
is chosen so that the axle height over a flat floor (the support function of the
rollers) deviates from ``r`` as little as possible over the roller's share of a turn
(``|psi| <= pi / N``): a minimax fit, see :func:`roller_geometry`.

**Mass.**  The hub and the rollers carry their own mass (:attr:`ModelOptions.wheel_mass`,
:attr:`ModelOptions.roller_mass`); the chassis gets what is left, ``m - 3 m_wheel``, and
the inertia about the vertical axis that makes the *whole* robot's ``J`` exact
(:func:`mass_properties`).  A payload (:attr:`ModelOptions.payload_mass`) comes on top.

**Motors.**  Each wheel is driven by a MuJoCo ``dcmotor`` actuator commanded in volts.
Without inductance its torque is ``tau = (K/R) u - (K^2/R) omega``, which is (9) with
``K = b_i / a_i`` and ``R = b_i / a_i^2``.  :attr:`ModelOptions.motor_lag` adds the
winding's electrical time constant ``L/R``: the current then lags, back-EMF included.
Gear dry friction is the wheel joint's ``frictionloss``, a constraint as stiff as the
contacts (``solreffriction`` = :attr:`ModelOptions.contact_timeconst`).

**Floor.**  A plane with sliding friction ``mu`` (it has priority, so ``mu`` is the
contact's coefficient).  A slope tilts gravity rather than the plane, so the x-y plane
of ``xi`` stays the floor's own plane.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt

from ..._omrctl import GRAVITY
from ..checks import nonnegative, positive
from ..plant import PHI, PlantOptions, PlantParams
from ..plant.params import RobotConstants

__all__ = [
    "DEFAULT_FLOOR_MU",
    "GOLDEN_XML",
    "MassProperties",
    "ModelOptions",
    "RobotConstants",
    "RollerGeometry",
    "engine_variants",
    "equivalent_params",
    "floor_mu",
    "golden_xml",
    "mass_properties",
    "mjcf",
    "roller_geometry",
]

RollerShape = Literal["ellipsoid", "sphere"]

GOLDEN_XML = "omr_paper.xml"
"""File name of the shipped model: :func:`mjcf` of the paper's robot with default options."""


@dataclass(frozen=True)
class ModelOptions:
    """What the physics engine adds to the robot's constants.  Every field has a unit
    and a default; the defaults are the golden model.

    Attributes:
        mu: floor sliding friction coefficient [-]; None (default) for the robot's own
            ``mu`` (:attr:`omrctl.RobotModel.mu`), so the floor is the one the
            controller's model describes, or :data:`DEFAULT_FLOOR_MU` for a robot that
            claims never to slip (``mu = inf``, Section 4's robot) or states no ``mu``.  Set it for a floor
            that differs from the model (e.g. a grip the model overestimates).
        motor_lag: electrical time constant L/R of each motor [s]; 0 for none.
        gear_friction: dry friction torque at each wheel joint [N m]; 0 for none.
        armature: motor rotor inertia reflected to each wheel, J_rotor N^2 for a
            gear ratio N [kg m^2]; 0 for none (a direct drive with a massless rotor).
        slope: floor slope [rad] (gravity tilted by this angle); 0 for level.
        slope_direction: world direction of steepest descent in the x-y plane [rad].
        payload_mass: extra mass on the chassis [kg] (on top of m); 0 for none.
        payload_offset: its position from the centre in the chassis frame [m]
            (z measured from the floor).
        rollers: passive rollers per wheel.
        roller_shape: ``"ellipsoid"`` (sized to the wheel circle, see
            :func:`roller_geometry`) or ``"sphere"`` (radius B, a cruder wheel whose
            axle bobs by ``d (1 - cos(pi / N))``, 2.3 mm here; for comparison).
        roller_radius: roller semi-minor axis B [m]; None for 0.4 r.
        wheel_mass: mass of one wheel, hub and rollers [kg].
        roller_mass: mass of one roller [kg] (part of ``wheel_mass``).
        com_height: height of the chassis' centre of mass above the floor [m];
            None for the axle height r.
        timestep: largest physics step [s] (a control period is split into equal
            steps no longer than this).
        impratio: frictional-to-normal impedance ratio of the elliptic cones [-];
            larger values reduce MuJoCo's slow creep of contacts that should stick.
        contact_timeconst: time constant of the roller-floor contact (MuJoCo's solref,
            critically damped) [s]; at least twice ``timestep``.  MuJoCo's default
            0.02 s lets the rollers sink about 1 mm and costs 14 % of the wheels'
            steady speed in rolling resistance (docs/mujoco.md).
        payload_inertia: the payload's moment of inertia about its centre [kg m^2] (each
            principal axis); None for a solid sphere of 5 cm radius.
    """

    mu: float | None = None
    motor_lag: float = 0.0
    gear_friction: float = 0.0
    armature: float = 0.0
    slope: float = 0.0
    slope_direction: float = 0.0
    payload_mass: float = 0.0
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.1)
    rollers: int = 8
    roller_shape: RollerShape = "ellipsoid"
    roller_radius: float | None = None
    wheel_mass: float = 0.3
    roller_mass: float = 0.015
    com_height: float | None = None
    timestep: float = 5e-4
    impratio: float = 10.0
    contact_timeconst: float = 0.002
    payload_inertia: float | None = None

    def __post_init__(self) -> None:
        if self.mu is not None:
            positive("mu", self.mu)
        nonnegative("motor_lag", self.motor_lag)
        nonnegative("gear_friction", self.gear_friction)
        nonnegative("armature", self.armature)
        if not (math.isfinite(self.slope) and abs(self.slope) < math.pi / 2):
            raise ValueError(f"slope must be finite and within (-pi/2, pi/2), got {self.slope!r}")
        if not math.isfinite(self.slope_direction):
            raise ValueError(f"slope_direction must be finite, got {self.slope_direction!r}")
        nonnegative("payload_mass", self.payload_mass)
        off = tuple(float(v) for v in self.payload_offset)
        if len(off) != 3 or not all(math.isfinite(v) for v in off):
            raise ValueError(f"payload_offset must be 3 finite numbers, got {self.payload_offset!r}")
        object.__setattr__(self, "payload_offset", off)
        if isinstance(self.rollers, bool) or int(self.rollers) != self.rollers or self.rollers < 3:
            raise ValueError(f"rollers must be an integer >= 3, got {self.rollers!r}")
        if self.roller_shape not in ("ellipsoid", "sphere"):
            raise ValueError(f"roller_shape must be 'ellipsoid' or 'sphere', got {self.roller_shape!r}")
        if self.roller_radius is not None:
            positive("roller_radius", self.roller_radius)
        positive("wheel_mass", self.wheel_mass)
        positive("roller_mass", self.roller_mass)
        if self.rollers * self.roller_mass >= self.wheel_mass:
            raise ValueError(
                f"roller_mass: {self.rollers} rollers of {self.roller_mass} kg leave no mass "
                f"for the hub of a {self.wheel_mass} kg wheel (wheel_mass)"
            )
        if self.com_height is not None:
            positive("com_height", self.com_height)
        positive("timestep", self.timestep)
        positive("impratio", self.impratio)
        positive("contact_timeconst", self.contact_timeconst)
        if self.payload_inertia is not None:
            nonnegative("payload_inertia", self.payload_inertia)
        if self.contact_timeconst < 2.0 * self.timestep:
            raise ValueError(
                f"contact_timeconst = {self.contact_timeconst} s must be at least twice "
                f"timestep = {self.timestep} s (MuJoCo cannot resolve a faster contact)"
            )

    @classmethod
    def from_plant(
        cls, plant: PlantOptions, base: ModelOptions | None = None, payload_height: float = 0.1
    ) -> ModelOptions:
        """``base`` (default: the defaults) with the slope and the payload of plant (11)'s
        ``plant`` options, so that one description drives both engines: the slope's angle
        and direction, the payload's mass, its (x, y) offset at ``payload_height`` [m] above
        the floor and its moment of inertia.  The plant's rim friction and h scale have no
        counterpart on the engine (its gear friction and its own dynamics are other
        options): a ``plant`` that sets them raises ValueError."""
        if plant.friction is not None and plant.friction.active:
            raise ValueError("plant.friction: the engine's gear friction is ModelOptions.gear_friction")
        if plant.h_scale != 1.0:
            raise ValueError(f"plant.h_scale = {plant.h_scale}: the engine has no h to scale")
        kw: dict[str, object] = {}
        if plant.slope is not None and plant.slope.active:
            if plant.slope.g != GRAVITY:
                raise ValueError(f"plant.slope.g = {plant.slope.g}: the engine's gravity is {GRAVITY}")
            kw.update(slope=plant.slope.angle, slope_direction=plant.slope.direction)
        if plant.payload is not None and plant.payload.active:
            pl = plant.payload
            kw.update(
                payload_mass=pl.mass,
                payload_offset=(pl.offset[0], pl.offset[1], payload_height),
                payload_inertia=pl.inertia,
            )
        return replace(base if base is not None else cls(), **kw)  # type: ignore[arg-type]


@dataclass(frozen=True)
class RollerGeometry:
    """Ellipsoid rollers sized to the wheel circle (see :func:`roller_geometry`).

    Attributes:
        count: rollers per wheel N.
        semi_major: A, along the roller's axis [m].
        semi_minor: B, the roller's radius at its middle [m].
        centre_distance: d = r - B, from the axle to a roller's centre [m].
        max_deviation: max |axle height - r| over a turn on a flat floor [m].
    """

    count: int
    semi_major: float
    semi_minor: float
    centre_distance: float
    max_deviation: float


def _axle_height(a: float, b: float, d: float, psi: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Support function of one roller: the axle's height over a flat floor when the
    roller's radial direction is ``psi`` away from straight down."""
    out: npt.NDArray[np.float64] = d * np.cos(psi) + np.sqrt((a * np.sin(psi)) ** 2 + (b * np.cos(psi)) ** 2)
    return out


def roller_geometry(
    r: float, rollers: int, roller_radius: float | None = None, shape: RollerShape = "ellipsoid"
) -> RollerGeometry:
    """Semi-axes of ellipsoid rollers whose envelope stays closest to a circle of radius r.

    With the roller's radius B fixed (default 0.4 r) and its outer point on the circle
    (d = r - B), the axle height is the support function
    ``h(psi) = d cos psi + sqrt(A^2 sin^2 psi + B^2 cos^2 psi)`` for ``|psi| <= pi/N``.
    ``A = sqrt(r B)`` matches the circle's curvature at psi = 0 (h <= r); the A that
    makes ``h(pi/N) = r`` gives h >= r.  Between them, bisection finds the A whose
    largest deviations above and below r are equal.  ``shape="sphere"`` keeps A = B.
    """
    positive("r", r)
    b = 0.4 * r if roller_radius is None else positive("roller_radius", roller_radius)
    if b >= r:
        raise ValueError(f"roller_radius must be smaller than the wheel radius r = {r}, got {b}")
    d = r - b
    half = math.pi / rollers
    psi = np.linspace(0.0, half, 513)
    if shape == "sphere":
        dev_s = float(np.abs(_axle_height(b, b, d, psi) - r).max())
        return RollerGeometry(int(rollers), b, b, d, dev_s)
    s, c = math.sin(half), math.cos(half)
    lo = math.sqrt(r * b)
    hi = math.sqrt(max(((r - d * c) ** 2 - (b * c) ** 2) / (s * s), lo * lo))

    def skew(a: float) -> float:
        dev = _axle_height(a, b, d, psi) - r
        return float(np.max(dev) + np.min(dev))

    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if skew(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    a = 0.5 * (lo + hi)
    dev = float(np.abs(_axle_height(a, b, d, psi) - r).max())
    return RollerGeometry(int(rollers), a, b, d, dev)


@dataclass(frozen=True)
class MassProperties:
    """How the robot's m and J are shared between its bodies (see :func:`mass_properties`).

    Attributes:
        chassis_mass: m - 3 m_wheel [kg].
        chassis_inertia: chassis principal moments (Ixx, Iyy, Izz) about its COM [kg m^2].
        chassis_com_z: chassis COM above the axle [m].
        hub_mass, hub_radius, hub_half_width: the hub cylinder [kg, m, m].
        wheel_spin_inertia: one wheel (hub and rollers) about its axle [kg m^2].
        roller_spin_inertia: one roller about its own axis [kg m^2].
        rollers: the roller geometry.
    """

    chassis_mass: float
    chassis_inertia: tuple[float, float, float]
    chassis_com_z: float
    hub_mass: float
    hub_radius: float
    hub_half_width: float
    wheel_spin_inertia: float
    roller_spin_inertia: float
    rollers: RollerGeometry


def _robot_floats(robot: RobotConstants) -> tuple[float, float, float, float, list[float], list[float]]:
    m = positive("m", robot.m)
    j = positive("J", robot.J)
    r = positive("r", robot.r)
    l = positive("l", robot.l)
    a = [float(v) for v in robot.a]
    b = [float(v) for v in robot.b]
    for name, vals in (("a", a), ("b", b)):
        if len(vals) != 3:
            raise ValueError(f"{name} must have 3 entries (one per wheel), got {len(vals)}")
        for i, v in enumerate(vals):
            positive(f"{name}[{i}]", v)
    return m, j, r, l, a, b


def mass_properties(robot: RobotConstants, options: ModelOptions = ModelOptions()) -> MassProperties:
    """Solve the chassis mass and inertia so that the whole robot (chassis, hubs,
    rollers; no payload) has exactly the mass m and, about the vertical axis through
    its centre, the moment of inertia J.

    Hub: a solid cylinder of radius d (the rollers' centre circle) and width 1.2 B,
    axis along the axle.  Roller k of N, at angle beta_k round the axle: a solid
    ellipsoid (A, B, B) (a sphere: A = B).  About the vertical axis its moment is
    ``I_x sin^2 beta + I_y cos^2 beta + m_r (l^2 + d^2 sin^2 beta)``
    (I_x = 2 m_r B^2 / 5 about its own axis, I_y = m_r (A^2 + B^2) / 5 across it).
    The chassis gets the rest, as a flat disc: Ixx = Iyy = 0.6 Izz.
    """
    m, j, r, l, _, _ = _robot_floats(robot)
    geo = roller_geometry(r, options.rollers, options.roller_radius, options.roller_shape)
    n = options.rollers
    mr = options.roller_mass
    mh = options.wheel_mass - n * mr
    a_, b_, d = geo.semi_major, geo.semi_minor, geo.centre_distance
    hub_r, hub_hw = d, 0.6 * b_
    ix = 0.4 * mr * b_ * b_
    iy = 0.2 * mr * (a_ * a_ + b_ * b_)
    betas = [2.0 * math.pi * k / n for k in range(n)]
    roller_zz = sum(
        ix * math.sin(bt) ** 2 + iy * math.cos(bt) ** 2 + mr * (l * l + (d * math.sin(bt)) ** 2) for bt in betas
    )
    hub_zz = mh * (3.0 * hub_r**2 + (2.0 * hub_hw) ** 2) / 12.0 + mh * l * l
    chassis_mass = m - 3.0 * options.wheel_mass
    if chassis_mass <= 0.0:
        raise ValueError(f"wheel_mass: three wheels of {options.wheel_mass} kg weigh at least the robot's m = {m} kg")
    izz = j - 3.0 * (roller_zz + hub_zz)
    if izz <= 0.0:
        raise ValueError(
            f"J = {j} kg m^2 is smaller than the wheels' own share {3.0 * (roller_zz + hub_zz):.6g} "
            "(lower wheel_mass or roller_mass)"
        )
    spin = 0.5 * mh * hub_r**2 + n * (iy + mr * d * d)
    com_z = (options.com_height if options.com_height is not None else r) - r
    return MassProperties(
        chassis_mass=chassis_mass,
        chassis_inertia=(0.6 * izz, 0.6 * izz, izz),
        chassis_com_z=com_z,
        hub_mass=mh,
        hub_radius=hub_r,
        hub_half_width=hub_hw,
        wheel_spin_inertia=spin,
        roller_spin_inertia=ix,
        rollers=geo,
    )


def equivalent_params(robot: RobotConstants, options: ModelOptions = ModelOptions()) -> PlantParams:
    """Plant (11)'s constants with the wheels' and rollers' spin inertia added, the model
    MuJoCo's robot follows while no wheel slips (with the motors' reflected
    :attr:`ModelOptions.armature` counted as wheel inertia).

    The spin kinetic energy is ``(I_w / 2 r^2) sum_i (t_i . v + l theta_dot)^2`` for the
    wheels and, for the rollers in contact, ``(I_x / 2 B^2) sum_i (n_i . v)^2``.  With
    ``sum_i t_i t_i^T = sum_i n_i n_i^T = (3/2) I`` and ``sum_i t_i = 0`` this is
    ``M -> M + diag(1.5 (I_w / r^2 + I_x / B^2), same, 3 l^2 I_w / r^2)``.  What (11)
    still leaves out is the workless force ``1.5 (I_w / r^2) theta_dot (-v_y, v_x)``
    from wheels whose speed changes as the robot turns (nonholonomic, so it cannot be
    folded into M), and slip.
    """
    m, j, r, l, a, b = _robot_floats(robot)
    mp = mass_properties(robot, options)
    b_ = mp.rollers.semi_minor
    kw = (mp.wheel_spin_inertia + options.armature) / (r * r)
    kr = mp.roller_spin_inertia / (b_ * b_)
    return PlantParams(
        m=m + 1.5 * (kw + kr),
        J=j + 3.0 * l * l * kw,
        r=r,
        l=l,
        a=(a[0], a[1], a[2]),
        b=(b[0], b[1], b[2]),
    )


def _f(x: float) -> str:
    """Numbers in the MJCF: 12 significant digits, no trailing noise, no '-0'."""
    s = f"{x:.12g}"
    return "0" if s == "-0" else s


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


@dataclass
class _Writer:
    lines: list[str] = field(default_factory=list)
    depth: int = 0

    def add(self, text: str) -> None:
        self.lines.append("  " * self.depth + text)

    def open(self, text: str) -> None:
        self.add(text)
        self.depth += 1

    def close(self, tag: str) -> None:
        self.depth -= 1
        self.add(f"</{tag}>")


DEFAULT_FLOOR_MU = 1.0
"""The engine's floor for a robot that states no finite grip: rubber on a dry floor."""


def floor_mu(robot: RobotConstants, options: ModelOptions = ModelOptions()) -> float:
    """The floor's sliding friction coefficient: :attr:`ModelOptions.mu` when set, else the
    robot's own finite ``mu``, else :data:`DEFAULT_FLOOR_MU` (a real floor has a finite
    grip, even under a robot whose model assumes none)."""
    if options.mu is not None:
        return options.mu
    mu = float(getattr(robot, "mu", math.inf))
    return DEFAULT_FLOOR_MU if mu == math.inf else positive("robot mu", mu)


def mjcf(robot: RobotConstants | None = None, options: ModelOptions = ModelOptions()) -> str:
    """The MJCF text of the robot (default: the paper's constants, :class:`PlantParams`)."""
    robot = robot if robot is not None else PlantParams()
    m, j, r, l, a, b = _robot_floats(robot)
    mp = mass_properties(robot, options)
    geo = mp.rollers
    g = GRAVITY
    grav = (
        g * math.sin(options.slope) * math.cos(options.slope_direction),
        g * math.sin(options.slope) * math.sin(options.slope_direction),
        -g * math.cos(options.slope),
    )
    w = _Writer()
    w.add("<!-- Generated by omrctl.world.mujoco.model.mjcf; do not edit (see docs/mujoco.md). -->")
    w.open('<mujoco model="omrctl-omr">')
    w.add(
        f"<!-- m = {_f(m)} kg, J = {_f(j)} kg m^2, r = {_f(r)} m, l = {_f(l)} m, "
        f"a = ({_v(*a)}) N m/V, b = ({_v(*b)}) N m s/rad -->"
    )
    w.add('<compiler angle="radian" autolimits="true"/>')
    w.open(
        f'<option timestep="{_f(options.timestep)}" integrator="implicitfast" cone="elliptic" '
        f'impratio="{_f(options.impratio)}" gravity="{_v(*grav)}">'
    )
    w.add('<flag autoreset="disable"/>')
    w.close("option")
    w.add('<visual><global offwidth="1280" offheight="720"/><quality shadowsize="2048"/></visual>')
    _assets(w)
    w.open("<worldbody>")
    w.add('<light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>')
    w.add('<camera name="overview" pos="0 -1.3 2.1" xyaxes="1 0 0 0 0.85 0.527"/>')
    w.add(
        f'<geom name="floor" type="plane" size="0 0 0.05" material="floor" priority="1" '
        f'friction="{_f(floor_mu(robot, options))} 0 0" solref="{_f(options.contact_timeconst)} 1" condim="3" '
        'contype="0" conaffinity="1"/>'
    )
    w.open(f'<body name="chassis" pos="0 0 {_f(r)}">')
    w.add('<freejoint name="root"/>')
    w.add(
        f'<inertial pos="0 0 {_f(mp.chassis_com_z)}" mass="{_f(mp.chassis_mass)}" '
        f'diaginertia="{_v(*mp.chassis_inertia)}"/>'
    )
    deck_r = l - 1.4 * geo.semi_minor
    w.add(
        f'<geom name="deck" type="cylinder" size="{_v(deck_r, 0.1 * r)}" pos="0 0 {_f(0.9 * r)}" '
        'material="deck" contype="0" conaffinity="0" mass="0"/>'
    )
    w.add(
        f'<geom name="heading" type="box" size="{_v(0.25 * l, 0.02 * l, 0.02 * r)}" '
        f'pos="{_v(0.25 * l, 0, 1.02 * r)}" rgba=".95 .95 .95 1" contype="0" conaffinity="0" mass="0"/>'
    )
    w.add('<site name="centre" pos="0 0 0"/>')
    for i, phi in enumerate(PHI, start=1):
        _wheel(w, i, phi, l, mp, options)
    if options.payload_mass > 0.0:
        px, py, pz = options.payload_offset
        rad = 0.05
        ip = 0.4 * options.payload_mass * rad * rad if options.payload_inertia is None else options.payload_inertia
        w.open(f'<body name="payload" pos="{_v(px, py, pz - r)}">')
        w.add(f'<inertial pos="0 0 0" mass="{_f(options.payload_mass)}" diaginertia="{_v(ip, ip, ip)}"/>')
        w.add(f'<geom type="sphere" size="{_f(rad)}" material="payload" contype="0" conaffinity="0" mass="0"/>')
        w.close("body")
    w.close("body")
    w.close("worldbody")
    _actuators(w, a, b, options)
    w.close("mujoco")
    return "\n".join(w.lines) + "\n"


def _assets(w: _Writer) -> None:
    """The floor's texture and the materials."""
    w.open("<asset>")
    w.add(
        '<texture name="grid" type="2d" builtin="checker" rgb1=".82 .84 .86" rgb2=".72 .74 .77" '
        'width="512" height="512" mark="edge" markrgb=".5 .5 .5"/>'
    )
    w.add('<material name="floor" texture="grid" texrepeat="8 8" texuniform="true"/>')
    w.add('<material name="deck" rgba=".25 .45 .75 .55"/>')
    w.add('<material name="hub" rgba=".3 .3 .32 1"/>')
    w.add('<material name="roller" rgba=".12 .12 .12 1"/>')
    w.add('<material name="payload" rgba=".85 .55 .15 1"/>')
    w.close("asset")


def _actuators(w: _Writer, a: list[float], b: list[float], options: ModelOptions) -> None:
    """One DC motor per wheel from a_i, b_i of (12): motor constant b/a, resistance b/a²."""
    w.open("<actuator>")
    for i in range(3):
        k = b[i] / a[i]
        res = b[i] / (a[i] * a[i])
        lag = f' inductance="0 {_f(options.motor_lag)}"' if options.motor_lag > 0.0 else ""
        w.add(
            f'<dcmotor name="motor{i + 1}" joint="wheel{i + 1}" motorconst="{_v(k, k)}" resistance="{_f(res)}"{lag}/>'
        )
    w.close("actuator")


def _wheel(w: _Writer, i: int, phi: float, l: float, mp: MassProperties, options: ModelOptions) -> None:
    """Wheel i: x axis up, y along t_i, z (the hinge) along -n_i; rollers round it."""
    c, s = math.cos(phi), math.sin(phi)
    geo = mp.rollers
    w.open(f'<body name="wheel{i}" pos="{_v(l * c, l * s, 0)}" xyaxes="0 0 1 {_v(-s, c, 0)}">')
    armature = f' armature="{_f(options.armature)}"' if options.armature > 0.0 else ""
    w.add(
        f'<joint name="wheel{i}" type="hinge" axis="0 0 1" frictionloss="{_f(options.gear_friction)}" '
        f'solreffriction="{_f(options.contact_timeconst)} 1"{armature}/>'
    )
    w.add(
        f'<geom name="hub{i}" type="cylinder" size="{_v(mp.hub_radius, mp.hub_half_width)}" '
        f'mass="{_f(mp.hub_mass)}" material="hub" contype="0" conaffinity="0"/>'
    )
    n = geo.count
    for k in range(n):
        bt = 2.0 * math.pi * k / n
        cb, sb = math.cos(bt), math.sin(bt)
        d = geo.centre_distance
        w.open(
            f'<body name="wheel{i}_roller{k + 1}" pos="{_v(d * cb, d * sb, 0)}" xyaxes="{_v(-sb, cb, 0, cb, sb, 0)}">'
        )
        w.add(f'<joint name="wheel{i}_roller{k + 1}" type="hinge" axis="1 0 0"/>')
        size = (
            _v(geo.semi_major, geo.semi_minor, geo.semi_minor)
            if options.roller_shape == "ellipsoid"
            else _f(geo.semi_minor)
        )
        w.add(
            f'<geom name="wheel{i}_roller{k + 1}" type="{options.roller_shape}" size="{size}" '
            f'mass="{_f(options.roller_mass)}" material="roller" contype="1" conaffinity="0" condim="3"/>'
        )
        w.close("body")
    w.close("body")


def golden_xml() -> str:
    """The shipped model file's text (``omr_paper.xml`` beside this module)."""
    return resources.files(__package__).joinpath(GOLDEN_XML).read_text(encoding="utf-8")


def golden_path() -> Path:
    """Path of the shipped model file."""
    return Path(str(resources.files(__package__).joinpath(GOLDEN_XML)))


def engine_variants(
    mu: Sequence[float] = (0.5, 0.8, 1.0),
    motor_lag: Sequence[float] = (0.0, 0.002),
    gear_friction: Sequence[float] = (0.0, 0.02),
    base: ModelOptions = ModelOptions(),
) -> dict[str, ModelOptions]:
    """The grid of engine conditions the evaluation sweeps (every combination), named
    like ``"mu 0.8, lag 2 ms, friction 0.02 N m"``; the other options are ``base``'s."""
    out: dict[str, ModelOptions] = {}
    for m in mu:
        for lag in motor_lag:
            for fr in gear_friction:
                name = f"mu {m:g}, lag {lag * 1e3:g} ms, friction {fr:g} N m"
                out[name] = replace(base, mu=m, motor_lag=lag, gear_friction=fr)
    return out
