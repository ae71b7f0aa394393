"""The scalar type the emitted code computes in (`casadi_real`), and every bound derived from it.

A controller's guards are numbers in its expression graph: the finiteness test (E-29), the floors
of divisors and square roots, the tolerances of the runtime conditions. They must hold in the
arithmetic the C runs: 1e300 is +Inf as a float, 1e-300 is 0. So the graph is built for one
`Scalar` (`Controller(model, scalar)`), chosen at emission (`EmitConfig.real`, `vdcgen compile
--real`), and each bound below is a function of the type's largest value, smallest normal value
and epsilon, as numpy reports them. The simulator and the analysis evaluate the double graph.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RTOL_DOUBLE = 1e-9      # the conditions' relative tolerance in double: vdcgen check's
RTOL_ULPS = 64          # at least this many epsilons in a narrower type


@dataclass(frozen=True)
class Scalar:
    name: str            # the C type: "double" | "float"
    max: float           # largest finite value
    tiny: float          # smallest normal value
    eps: float           # machine epsilon
    size: int            # bytes

    @property
    def finite_bound(self) -> float:
        """The finiteness test's bound on a sum of squares (E-29): below it every |x| is at most
        `finite_max`, and a product of two accepted values, summed 2^27 times, is still finite.
        NaN and ±Inf never pass (double: 1.3e300, |x| ≤ 1.2e150; float: 2.5e30, |x| ≤ 1.6e15)."""
        return self.max * 2.0 ** -27

    @property
    def finite_max(self) -> float:
        """|x| the finiteness test accepts."""
        return math.sqrt(self.finite_bound)

    @property
    def rtol(self) -> float:
        """The relative tolerance of a comparison the step or params_check makes at run time
        ((P-35), (P-36), A1 = 0 under Condition 1, a retune's blending): vdcgen check's 1e-9, or
        RTOL_ULPS epsilons where the type is coarser (float: 7.6e-6)."""
        return max(RTOL_DOUBLE, RTOL_ULPS * self.eps)

    @property
    def alpha_one(self) -> float:
        """x = 2π f_c Ts at or below this: a filter's α = exp(−x) rounds to 1 (1 − x, half an ulp
        below 1 or less)   (E-25)"""
        return self.eps / 4

    @property
    def alpha_zero(self) -> float:
        """x at or above this: α = exp(−x) is at most half the smallest subnormal and rounds to 0
        (double: 1075 ln 2, float: 150 ln 2)   (E-25)"""
        return (1.0 - math.log2(self.tiny) - math.log2(self.eps)) * math.log(2.0)   # exact: powers of 2

    def literal(self, v: float) -> str:
        """v as a C literal of this type, exact (a float's value rounded to the type first)."""
        if self.name == "double":
            return repr(float(v))
        return repr(float(np.float32(v))) + "f"


def _of(t, name: str) -> Scalar:
    f = np.finfo(t)
    return Scalar(name, float(f.max), float(f.tiny), float(f.eps), np.dtype(t).itemsize)


DOUBLE = _of(np.float64, "double")
FLOAT = _of(np.float32, "float")
SCALARS = {s.name: s for s in (DOUBLE, FLOAT)}
# a floor valid in every supported type: the smallest normal float, for laws shared with the
# plant (the cylinder's triangle, the four-bar), whose arguments are lengths squared in m²
TINY = FLOAT.tiny


def scalar(name: str) -> Scalar:
    return SCALARS[name]
