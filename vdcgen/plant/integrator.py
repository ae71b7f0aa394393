"""Fixed-step RK4 with a projection after every substep (E-28), for numpy arrays and CasADi alike.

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
