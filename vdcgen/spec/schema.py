"""The spec as typed, frozen dataclasses. SI units throughout.

Vectors are tuples, matrices tuples of row tuples, so a Spec is hashable and immutable.
The defaults of optional spec keys are the field defaults here, and only here: the parser reads
them with `default(cls, field)`.
"""
from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields
from typing import ClassVar

Vec3 = tuple[float, float, float]
Mat = tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class Inertia:
    """Inertia tensor about the COM, body axes, URDF convention (products enter with + sign)."""
    ixx: float
    iyy: float
    izz: float
    ixy: float = 0.0
    ixz: float = 0.0
    iyz: float = 0.0

    def matrix(self) -> Mat:
        return ((self.ixx, self.ixy, self.ixz),
                (self.ixy, self.iyy, self.iyz),
                (self.ixz, self.iyz, self.izz))


@dataclass(frozen=True)
class Body:
    name: str
    mass: float
    com: Vec3 = field(default=(0.0, 0.0, 0.0), kw_only=True)
    inertia: Inertia


@dataclass(frozen=True)
class Origin:
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Joint:
    name: str
    type: str                  # revolute | prismatic | fixed
    parent: str                # a body name or "base"
    child: str
    origin: Origin
    axis: Vec3 = (0.0, 0.0, 1.0)  # unit vector in the joint (child) frame
    lower: float | None = None  # rad or m
    upper: float | None = None
    velocity: float | None = None   # rad/s or m/s: the joint's rate limit (limits.velocity), if declared
    damping: float = 0.0            # N m s/rad or N s/m: a passive joint's viscous damping (the plant's)


@dataclass(frozen=True)
class CylinderGeometry:
    """Triangle geometry of (E-10): x + x0 = sqrt(L1² + L11² + 2 L1 L11 cos q),
    with q = offset + sign * joint_angle."""
    L1: float
    L11: float
    x0: float
    offset: float = 0.0   # spec key angle_offset, rad
    sign: float = 1.0     # spec key angle_sign, +1 or -1


@dataclass(frozen=True)
class PinGeometry:
    """A cylinder between a pin on the joint's parent and a pin on its child, both in the joint
    frame (the child's at θ = 0): x = |R(a, θ) child − parent| − x0."""
    parent: Vec3
    child: Vec3
    x0: float


@dataclass(frozen=True)
class FourBarGeometry:
    """A cylinder that drives a revolute joint through a four-bar link mechanism (E-53): its rod
    pinned where a rocker (pivot on the parent) and a coupler (pin on the child) meet. Points in the
    joint frame (the child's at θ = 0)."""
    cylinder_pin: Vec3         # A, the cylinder's pin on the parent
    rocker_pivot: Vec3         # C, on the parent
    link_pin: Vec3             # D, the coupler's pin on the child
    rocker: float              # |C E| [m]
    coupler: float             # |D E| [m]
    x0: float                  # |E − A| at x = 0
    branch: float = 1.0        # E on the side of a × (D − C) (+1) or the other (−1)


@dataclass(frozen=True)
class Valve:
    """Four-edge valve flow coefficients [m³/(s·√Pa)] and spool dynamics."""
    cp1: float
    cn1: float
    cp2: float
    cn2: float
    spool_frequency: float = 40.0   # Hz, second-order lag
    spool_damping: float = 0.7


@dataclass(frozen=True)
class Hydraulics:
    bore: float
    rod: float
    stroke: float
    Va0: float
    Vb0: float
    beta: float
    p_supply: float
    p_return: float
    leakage: float = field(default=0.0, kw_only=True)    # m³/(s Pa)
    valve: Valve
    p_relief: float | None = field(default=None, kw_only=True)   # Pa: the port relief setting; None: RELIEF × p_supply
    RELIEF: ClassVar[float] = 1.1    # the default relief setting, × p_supply

    @property
    def p_max(self) -> float:
        """The highest chamber pressure the machine allows: its relief setting [Pa]."""
        return self.p_relief if self.p_relief is not None else self.RELIEF * self.p_supply

    @property
    def Aa(self) -> float:
        import math
        return math.pi * self.bore ** 2 / 4.0

    @property
    def Ab(self) -> float:
        import math
        return math.pi * (self.bore ** 2 - self.rod ** 2) / 4.0


@dataclass(frozen=True)
class ActuatorControl:
    """Gains of the hydraulic actuator control, (E-19)-(E-21)."""
    k_x: float = 0.0            # velocity feedback in the force loop [m] (uf_r is in m²/s)
    k_f: float = 1e-9           # force feedback [m²/(N s)], scaling force error to uf_r
    rho_friction: float = 0.0   # adaptation gain of θ_f
    rho_pressure: float = 0.0   # adaptation gain of θ_d
    rho_valve: float = 0.0      # adaptation gain of θ_v (valve edge coefficients)
    friction_coulomb: float = 0.0  # nominal friction θ_f = [Fc, Fv]
    friction_viscous: float = 0.0
    # Hz: the first-order low-pass on the backward difference that gives ḟ_pr (the Y_d θ̂_d feedforward
    # of (E-20)). It sits inside the contact-force loop (Gf → χ̇_r → f_pr → ḟ_pr → valve → Gf), whose
    # limit cycle on the reference rig is at ≈ 12 Hz: 30 Hz lags 22° there and tipped stiff contact
    # (k = 1e6 N/m) into that limit cycle; 150 Hz (α = 0.06 at Ts = 3 ms) lags 5° and keeps only a
    # light smoothing of the difference (docs/simulation.md, Tuning)
    force_rate_cutoff: float = 150.0
    # m/s (rad/s for a motor's shaft): tanh(ẋ_r / ε) stands in for sign(ẋ_r) in the Coulomb
    # compensation of (E-19). Its gain at rest, F̂_c/ε, sits in the loop; with the adapted F̂_c at its
    # bound, ε = 1 mm/s gave the rig a 28-30 Hz friction limit cycle (vdcgen check's describing
    # function (E-55), confirmed by a long simulation)
    friction_smoothing: float = 1e-3
    # params blocks <joint>.k_x, <joint>.k_f, <joint>.force_rate_cutoff (vdcgen.controller.params)
    RUNTIME_GAINS: ClassVar[tuple[str, ...]] = ("k_x", "k_f", "force_rate_cutoff")


@dataclass(frozen=True)
class MotorHydraulics:
    """A rotary hydraulic actuator (a vane motor, or a motor through a gear or a rack and pinion)
    and its supply: the motor shaft turns `ratio` radians per radian of the joint, and each
    radian of the shaft displaces `displacement` m³ through either port. The chambers (with
    their lines) keep the volumes Va0, Vb0 whatever the angle, so the joint may turn without end."""
    displacement: float        # m³/rad of the motor shaft
    Va0: float
    Vb0: float
    beta: float
    p_supply: float
    p_return: float
    leakage: float = field(default=0.0, kw_only=True)    # m³/(s Pa), across the motor
    ratio: float = field(default=1.0, kw_only=True)      # motor rad per joint rad (1: direct drive)
    valve: Valve
    p_relief: float | None = field(default=None, kw_only=True)
    RELIEF: ClassVar[float] = Hydraulics.RELIEF
    stroke: ClassVar[None] = None      # no stroke: the chambers do not change with the angle

    p_max = Hydraulics.p_max

    @property
    def Aa(self) -> float:
        return self.displacement

    @property
    def Ab(self) -> float:
        return self.displacement


@dataclass(frozen=True)
class HydraulicCylinder:
    """A valve-controlled cylinder: on a revolute joint through its triangle (E-10), two pins
    (PinGeometry) or a four-bar (FourBarGeometry, E-53); on a prismatic joint directly (x = the
    joint position)."""
    name: str
    joint: str
    geometry: CylinderGeometry | PinGeometry | FourBarGeometry | None
    hydraulics: Hydraulics
    control: ActuatorControl = field(default_factory=ActuatorControl)
    type: ClassVar[str] = "hydraulic_cylinder"
    pressures: ClassVar[bool] = True      # it has two chamber pressure transmitters, and a valve


@dataclass(frozen=True)
class HydraulicMotor:
    """A valve-controlled rotary motor on a revolute joint (MotorHydraulics)."""
    name: str
    joint: str
    hydraulics: MotorHydraulics
    control: ActuatorControl = field(default_factory=ActuatorControl)
    type: ClassVar[str] = "hydraulic_motor"
    pressures: ClassVar[bool] = True


@dataclass(frozen=True)
class IdealActuator:
    """A torque (revolute) or force (prismatic) source, optionally lagged and limited (E-36)."""
    name: str
    joint: str
    effort_limit: float | None = None     # N m or N
    time_constant: float = 0.0            # s, first-order lag of the delivered effort; 0: none
    type: ClassVar[str] = "ideal"
    pressures: ClassVar[bool] = False


# a spec's actuator: one dataclass per kind, told apart by its `type` (vdcgen.spec.parse.actuators
# parses each through its registry; vdcgen.controller.actuators and vdcgen.plant.actuators
# hold each kind's laws)
Actuator = HydraulicCylinder | HydraulicMotor | IdealActuator


@dataclass(frozen=True)
class Frame:
    name: str
    body: str
    origin: Origin


@dataclass(frozen=True)
class Subsystem:
    """A group of bodies rigidly joined (by fixed joints) that VDC treats as one object."""
    name: str
    bodies: tuple[str, ...]


@dataclass(frozen=True)
class ForceFilter:
    """The filter on the contact force fed into (P-31): a first-order low-pass (E-25), or the
    second-order filter with zero steady-state error to a ramp (E-30)."""
    cutoff: float                  # Hz
    type: str = "lowpass"          # lowpass | ramp
    damping: float = 0.5           # ζ of the ramp filter


@dataclass(frozen=True)
class Dither:
    """The valve dither of `force: estimated_friction` (E-63): u += a sin(2π k / N) on every
    hydraulic valve, k the sample count mod N, so its frequency is 1 / (N Ts); the estimate is
    averaged over exactly one period of N samples."""
    amplitude: float = 0.1         # a, of full valve command
    period_samples: int = 16       # N ≥ 4 (20.8 Hz at Ts = 3 ms)
    axis: str | None = None        # the task axis the tool is dithered along; None: the most compliant (smallest K_d)
    speed: float = 0.08            # m/s: the dither fades out as the tool's speed exceeds this (E-63)
    AMPLITUDE_MAX: ClassVar[float] = 0.2    # a small dither: the law keeps 80 % of the valve


@dataclass(frozen=True)
class Contact:
    frame: str
    axes: tuple[str, ...] = ("x", "y")   # task directions in base axes, x y z (linear) rx ry rz (rotational); N_c of (P-14)
    force: str = "measured"        # measured | estimated (pressures, gravity removed: (E-26)) | estimated_dynamic (E-31)
                                   # | estimated_friction ((E-31) under a valve dither, averaged over its period (E-63))
    force_filter: ForceFilter | None = None   # the filter on the force the controller uses
    stiffness_range: tuple[float, float] = (1.0e4, 1.0e6)   # N/m: the contact stiffnesses the design is for
    touch_frame: str | None = None   # where the simulated machine touches its environment: {G} unless given
                                     # (a frame below passive joints, a grapple's tip); the plant's only
    dither: Dither = Dither()       # the excitation of force: estimated_friction (E-63); unused otherwise
    FORCES: ClassVar[tuple[str, ...]] = ("measured", "estimated", "estimated_dynamic", "estimated_friction")


@dataclass(frozen=True)
class Impedance:
    """Target impedance (P-30) and the gains of (P-31)."""
    D_d: Mat
    K_d: Mat
    f_d: tuple[float, ...]
    gains: str = "condition_1"     # condition_1 | explicit
    Lambda_f: Mat | None = None    # explicit only
    Lambda_chi: Mat | None = None
    F_D_PER_AXIS: ClassVar[float] = 0.0     # the default f_d: this in every contact axis


@dataclass(frozen=True)
class ThetaBounds:
    """Bounds of θ for the projection (P-3): explicit per subsystem, or relative to the nominal θ."""
    relative: float = 0.5
    absolute: float = 1.0


@dataclass(frozen=True)
class ObjectControl:
    """Local control of a rigid body, (P-22), (P-24), (P-25)."""
    K: Mat = tuple(tuple(1e3 if i == j else 0.0 for j in range(6)) for i in range(6))   # 6x6 K_A
    rho: tuple[float, ...] = (0.0,) * 13    # 13 update gains ρ_A
    lower: tuple[float, ...] | None = None   # explicit θ bounds (13 each)
    upper: tuple[float, ...] | None = None
    bandwidth: float | None = None           # 1/s: K_A = bandwidth · M_A (the object's nominal inertia), instead of K


@dataclass(frozen=True)
class Redundancy:
    """q̇_r = J_W⁺ χ̇_r + (I − J_W⁺ J) k_n W⁻¹ (q_0 − q), J_W⁺ = W⁻¹Jᵀ(J W⁻¹ Jᵀ + λ² I)⁻¹."""
    weights: tuple[float, ...]          # W (diagonal), one per moving joint
    null_space_gain: float              # k_n [1/s]
    posture: tuple[float, ...]          # q_0, rad or m
    WEIGHT_PER_JOINT: ClassVar[float] = 1.0     # the default W: this for every moving joint


@dataclass(frozen=True)
class Supervision:
    """The step's defaults for glitches, recovery and retuning (runtime parameters; docs/c-api.md)."""
    hold_samples: int = 2          # bad samples in a row held at the last good value before a fault
    recovery_time: float = 0.1     # s: the command's ramp from 0 after a fault (E-45)
    blend_time: float = 0.5        # s: a retuned gain's move to its new value (E-46)


@dataclass(frozen=True)
class Control:
    default: ObjectControl
    objects: tuple[tuple[str, ObjectControl], ...] = ()
    bounds: ThetaBounds = field(default_factory=ThetaBounds)
    derivative: str = "analytic"       # analytic | filtered
    filter_cutoff: float = 20.0        # Hz, filtered derivative of V_r
    jacobian_damping: float = 1e-3     # damped inverse of J near singular poses
    joint_velocity: str = "measured"   # measured | estimated
    joint_sensors: str = "angles"      # angles | pistons (q, q̇ inputs carry x, ẋ of cylinder joints)
    redundancy: Redundancy | None = None
    supervision: Supervision = field(default_factory=Supervision)

    def for_object(self, name: str) -> ObjectControl:
        return dict(self.objects).get(name, self.default)


@dataclass(frozen=True)
class GainRange:
    """The verified range of one runtime gain (a params block of vdcgen.controller.params): absolute
    `[lo, hi]`, or `{scale: [a, b]}` times the spec's value; lo and hi (a and b) one number for the
    whole block (a 1-tuple) or one per entry."""
    kind: str = "scale"                       # absolute | scale
    lo: tuple[float, ...] = (1.0,)
    hi: tuple[float, ...] = (1.0,)


@dataclass(frozen=True)
class Retune:
    """The box of runtime gains `vdcgen compile` verifies (the sampled loop at the design contact
    stiffnesses) and `<name>_params_check` and the step enforce. A gain not named keeps the
    default range: its spec value only (±0)."""
    gains: tuple[tuple[str, GainRange], ...] = ()
    DEFAULT: ClassVar[GainRange] = GainRange()
    STIFFNESS_POINTS: ClassVar[int] = 3       # k_min, k_max and their geometric mean
    VERTICES_MAX: ClassVar[int] = 16          # every vertex of a box of up to 4 varied entries; else the
                                              # design of vdcgen.analysis.retune (each entry's ends, corners)

    def range_of(self, gain: str) -> GainRange:
        return dict(self.gains).get(gain, self.DEFAULT)


@dataclass(frozen=True)
class Emit:
    """The `emit:` section: how `vdcgen compile` writes this machine's code, unless its options
    say otherwise (--real, --target, --footprint). None: the command's default."""
    real: str | None = None          # "double" | "float" (vdcgen.scalar)
    target: str | None = None        # a board of vdcgen.emit.targets (checked there, at emission)
    footprint: bool | None = None    # measure the step's stack and sizes (vdcgen.emit.footprint)


@dataclass(frozen=True)
class Spec:
    name: str
    file: str | None
    gravity: Vec3 = field(default=(0.0, 0.0, -9.81), kw_only=True)
    sample_time: float
    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    actuators: tuple[Actuator, ...]
    frames: tuple[Frame, ...]
    subsystems: tuple[Subsystem, ...]
    contact: Contact | None
    impedance: Impedance | None
    control: Control
    retune: Retune = field(default_factory=Retune, kw_only=True)
    emit: Emit = field(default_factory=Emit, kw_only=True)
    source_sha256: str = ""
    lines: dict = field(default_factory=dict, compare=False, repr=False)   # key path -> line

    def line(self, path: str) -> int | None:
        """The source line of a key path (`bodies[0].mass`), or of its nearest parent."""
        from .reader import line_at
        return line_at(self.lines, path)

    def error(self, path: str, problem: str, expected: str | None = None, hint: str | None = None):
        """A SpecError at `path` of this spec's file, with its line."""
        from ..errors import SpecError
        return SpecError(self.file, path, problem, expected, self.line(path), hint)

    def body(self, name: str) -> Body:
        return next(b for b in self.bodies if b.name == name)

    def joint(self, name: str) -> Joint:
        return next(j for j in self.joints if j.name == name)

    def frame(self, name: str) -> Frame:
        return next(f for f in self.frames if f.name == name)

    def actuator_of(self, joint: str) -> Actuator | None:
        return next((a for a in self.actuators if a.joint == joint), None)


def default(cls, name: str):
    """The default of field `name` of the schema dataclass `cls` (the one place it is written)."""
    for f in fields(cls):
        if f.name == name:
            if f.default is not MISSING:
                return f.default
            if f.default_factory is not MISSING:
                return f.default_factory()
            raise KeyError(f"{cls.__name__}.{name} has no default")
    raise KeyError(f"{cls.__name__} has no field {name!r}")
