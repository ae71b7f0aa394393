"""The sampled-data closed loop, linearised exactly: its stability against the contact stiffness
and the impedance it renders (the Z-width map). See docs/zwidth.md.

    case            spec + scenario → the controller's spec, the plant, the two set points
    linearisation   what the linear model leaves out (Coulomb friction, adaptation) and the valve's side
    loop            Φ: X_k → X_k+1 in CasADi, with its exact Jacobians
    equilibrium     Φ(X) = X by Newton's method from a static guess
    modes           eigenvalues → frequency, damping, the quasi-static cluster, stable or not
    impedance       the stiffness and damping rendered at the contact
    point           one operating point on both sides of the valve
    zwidth          the grid over k, k_max_stable, the (D_d, K_d) plane on the compliant axis
    report, plots   JSON, text, figures;  api: `zwidth`, the command's entry
"""
from .case import Case, load_case
from .point import LoopAnalysis, PointResult

__all__ = ["Case", "load_case", "LoopAnalysis", "PointResult"]
