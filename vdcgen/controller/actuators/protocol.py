"""What the step hands a kind's law, and what the law gives back (vdcgen.controller.actuators)."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class LawInput:
    """What the step hands a kind's law for joint j (CasADi)."""
    j: object                   # the model's joint
    state: dict                 # its state blocks (short names) → their values
    x: object                   # (x, J_x) of kinematics at the measured q
    dq: object                  # the joint's measured q̇
    dq_r: object                # its required q̇_r (E-23)
    tau_r: object               # its required effort τ_r (P-26)
    pa: object = None           # its chamber pressures (kinds with pressures)
    pb: object = None
    first: object = None        # 1 on the first step after a start or a fault
    gains: dict = field(default_factory=dict)   # its GAINS → their runtime values
    Ts: float = 0.0
    name: str = ""              # the machine's name, for the Functions' names


@dataclass
class LawOutput:
    u: object                                   # the command (before the recovery ramp and slew limit)
    next: dict = field(default_factory=dict)    # its state blocks' next values (short names)
    f_cr: object = None                         # with pressures: the required effort, its f_pr, and its
    f_pr: object = None                         # VPF (ẋ_r − ẋ)(f_pr − f_p)
    vpf: object = None
    signals: list = field(default_factory=list)   # unclamped values the fault monitor checks are finite
