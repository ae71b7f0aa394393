"""The controller's side of every actuator kind: one module per kind, found by the spec's `type`
(KINDS). The step, the state and parameter layouts, the plausibility bounds, the force estimate
and the checks iterate over the joints and ask the joint's kind; nothing else branches on kinds.

A kind module provides (a: the spec's actuator, j: the model's joint, q: its position):

    TYPE                        the spec's type
    (the spec's dataclass of the kind says `pressures`: True when it reads two chamber pressures,
    an entry of the step's pa, pb inputs in joint order over these kinds, and is commanded by a valve)
    STATE_BLOCKS                ((name, size), ...) of its controller state, each `<joint>.<name>`
    CLAMPED, BRIDGING           of those, the ones a projection (E-5) holds in bounds; the ones that
                                bridge time (re-initialised on a fault)
    GAINS                       its runtime gains, params blocks `<joint>.<gain>` (≥ 0)
    EFFORT_UNIT                 the unit of its own effort f_cr, f_pr, f_p (kinds with pressures)
    initial_state(a)            block name → its initial value
    gain_defaults(a)            gain → the spec's value
    adaptation_gains(a)         name → ρ, for the check of the projection (P-4)
    command_limit(a)            |u| at most (None: none);   command_unit(a, j): the unit of u
    slew(a, Ts), slew_floor(a)  the default slew limit of u per second, the least one (None: none)
    kinematics(a, j, q)         (x, J_x): the actuator's own coordinate and dx/dq (numpy or CasADi)
    reading(a, j, q_in, dq_in)  the joint's (q, q̇) from its sensor with joint_sensors: pistons
    reading_range(a, j)         (lo, hi) of that reading when it is not the joint's position, else None
    rate_default(a, j, spec)    |rate| bound of its reading (plausible.rate, E-41)
    joint_rate(a, j, q, rate)   the joint's |q̇| bound at q from that rate bound (E-41)
    effort_bound(a, j, Q)       its largest joint effort at the poses Q (numpy, E-43)
    pressure_bounds(a)          (p_lo, p_hi, p_rate) of its chamber pressures (the kinds with pressures, E-40, E-42)
    domain(a, j, q_in, x, J_x, pistons)   fault name → conditions (1 = violated) of its sensors' domain
    law(c: LawInput) -> LawOutput         its control: u from τ_r (and its state's next value)
    joint_effort(a, j, q, dq, pa, pb, theta_f)   the joint effort its sensors measure, less the
                                adapted friction when theta_f is given (E-26), (E-31)

A new kind is a module here, one in vdcgen.plant.actuators and a parser in
vdcgen.spec.parse.actuators (tests/controller/test_actuator_kinds.py adds one that way).
"""
from __future__ import annotations

from . import hydraulic_cylinder, hydraulic_motor, ideal
from .protocol import LawInput, LawOutput  # noqa: F401  (what a kind's law takes and gives)

KINDS = {m.TYPE: m for m in (hydraulic_cylinder, hydraulic_motor, ideal)}


def kind(a):
    """The module of the actuator a's kind."""
    return KINDS[a.type]


def of(j):
    """The module of joint j's actuator."""
    return KINDS[j.actuator.type]


def reads_pressures(model) -> list:
    """The joints whose actuators read chamber pressures, in joint order: the step's pa, pb entries."""
    return [j for j in model.joints if j.actuator is not None and j.actuator.pressures]
