"""An ideal actuator: a torque (revolute) or force (prismatic) source, saturated at its effort
limit, optionally behind a first-order lag (E-36).

    τ = sat(u)                                  time_constant T = 0
    T ė = sat(u) − e,   τ = e                   T > 0 (state e, the delivered effort)
    sat(u) = clip(u, −τ_max, τ_max)             no limit: sat(u) = u

Written once over `vdcgen.mathops`: numpy for the Python plant, CasADi SX for the compiled one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from ..mathops import ops


@dataclass(frozen=True)
class IdealParams:
    """One ideal actuator of the plant (spec `effort_limit`, `time_constant`)."""
    name: str
    joint: str
    effort_limit: float | None = None     # N m or N; None: unlimited
    time_constant: float = 0.0            # s; 0: no lag
    encoder_step: float = 0.0             # joint encoder quantum [rad or m]; 0: ideal
    type: ClassVar[str] = "ideal"         # its kind (vdcgen.plant.actuators)

    @property
    def lagged(self) -> bool:
        return self.time_constant > 0.0


def saturate(c: IdealParams, u):
    """sat(u): the command clipped at ±effort_limit   (E-36)"""
    if c.effort_limit is None or math.isinf(c.effort_limit):
        return u
    return ops(u).clip(u, -c.effort_limit, c.effort_limit)


def effort_rate(c: IdealParams, effort, u):
    """ė = (sat(u) − e) / T of a lagged actuator   (E-36)"""
    return (saturate(c, u) - effort) / c.time_constant


def delivered_effort(c: IdealParams, effort, u):
    """τ: sat(u) without a lag, else the lag's state e   (E-36)"""
    return effort if c.lagged else saturate(c, u)
