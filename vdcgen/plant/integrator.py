"""The plant's fixed-step integrators, each with a projection after every substep (E-28), for numpy
arrays and CasADi alike: RK4 (explicit, order 4, the default) and ROS2 (linearly implicit, order 2,
L-stable), chosen per plant by a scenario's `integrator` (docs/simulation.md, Integrator).

RK4:

    y⁺ = Π(y + h/6 (k1 + 2 k2 + 2 k3 + k4)),   k1 = f(y), k2 = f(y + h/2 k1), k3 = f(y + h/2 k2),
                                                k4 = f(y + h k3)

The command is held over the substeps (zero-order hold), so `f` is ẏ = f(y) at that command. Π
keeps the spool stroke and the chamber pressures inside their stops (vdcgen.plant.stops).
"""
from __future__ import annotations


def rk4_step(f, y, h, project=lambda y: y):
    """One RK4 substep of size h of ẏ = f(y), then the projection Π   (E-28)"""
    k1 = f(y)
    k2 = f(y + 0.5 * h * k1)
    k3 = f(y + 0.5 * h * k2)
    k4 = f(y + h * k3)
    return project(y + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4))


def rk4(f, y, h, steps, project=lambda y: y):
    """`steps` substeps of `rk4_step`: the state after steps·h   (E-28)"""
    for _ in range(steps):
        y = rk4_step(f, y, h, project)
    return y


ROS2_GAMMA = 1.0 + 2.0 ** -0.5


def ros2_step(f, y, h, project=lambda y: y, jacobian=None, solve=None):
    """One step of ROS2 (a linearly implicit, L-stable Rosenbrock method of order 2), then Π:

        W = I − γ h J,  J = ∂f/∂y (y),  γ = 1 + 1/√2
        W k1 = f(y)
        W k2 = f(y + h k1) − 2 k1
        y⁺ = Π(y + h (3/2 k1 + 1/2 k2))

    Stiff modes (|hλ| ≫ 1) are damped instead of amplified; an inexact J keeps order 2 (a W-method).
    `jacobian(y)` → J and `solve(W, b)` are the caller's (CasADi: ca.jacobian, ca.solve)."""
    W = jacobian(y) * (-ROS2_GAMMA * h)
    for i in range(W.shape[0]):
        W[i, i] += 1.0
    k1 = solve(W, f(y))
    k2 = solve(W, f(y + h * k1) - 2.0 * k1)
    return project(y + h * (1.5 * k1 + 0.5 * k2))


INTEGRATORS = ("rk4", "ros2")
# the largest h·|λ| on the negative real axis inside each scheme's stability region (RK4's
# |1 + z + z²/2 + z³/6 + z⁴/24| = 1 at z = −2.785; ROS2 is L-stable: every h·λ with Re λ < 0)
STABLE_H_LAMBDA = {"rk4": 2.785, "ros2": float("inf")}


def casadi_step(name: str, f, y, h, project, scale=None):
    """One substep of the integrator `name` on CasADi expressions (ROS2's J = ∂f/∂y by CasADi's
    AD, its two solves with the same W by ca.solve; CSE in the caller's Function shares W).
    `scale`: the states' typical magnitudes D (a plant's radians and pascals): ROS2 solves the
    equilibrated (D⁻¹ W D) z = D⁻¹ b, k = D z, since CasADi's symbolic solve does not pivot."""
    import casadi as ca
    if name == "rk4":
        return rk4_step(f, y, h, project)
    if name == "ros2":
        if scale is None:
            solve = ca.solve
        else:
            D = ca.DM(scale)
            left, right = ca.diag(1.0 / D), ca.diag(D)

            def solve(W, b):                                          # rows ÷ D_i, columns × D_j
                return D * ca.solve(ca.mtimes(ca.mtimes(left, W), right), b / D)
        return ros2_step(f, y, h, project, jacobian=lambda x: ca.jacobian(f(x), x), solve=solve)
    raise ValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, not {name!r}")
