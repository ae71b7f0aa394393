"""What drives the joints of the plant, composed once for both machines: every actuator (hydraulic
cylinder or ideal source), the end stops of the joint limits and the cylinder strokes, and the
rates of the actuator states, for the state layout of vdcgen.plant.layout.

    cylinder k on joint j:  x, ẋ = (E-10), (E-11);  ż, f = (E-13)-(E-18);  f += stroke stop (E-37);  τ_j = J_x f
    ideal actuator on j:    τ_j = sat(u_j) or the lag's state e, ė = (sat(u_j) − e)/T        (E-36)
    every limited joint:    τ_j += end stop (E-37)

`joint_efforts` and `project` index y and u entry by entry, so that numpy (the Python plant) and
CasADi SX (the compiled plant) run the same composition; the laws are vdcgen.plant's.
"""
from __future__ import annotations

from ..dynamics.cylinder import joint_effort, piston_force, piston_position, piston_velocity
from .hydraulic_actuator import actuator_rates, project_cylinder
from .ideal_actuator import delivered_effort, effort_rate
from .stops import end_stop_force


def joint_efforts(plant, y, u, q, dq):
    """(τ, rates): the effort of every actuator and end stop at each joint (a list over the joints),
    and the rates of the actuator states in layout order (cylinders' z, then lags' e)."""
    lay = plant.layout
    tau = [0.0 * q[j] for j in range(plant.n)]
    rates = []
    for k, (j, c) in enumerate(zip(lay.cylinders, plant.cylinders)):
        x, xdot = piston_position(c.linkage, q[j]), piston_velocity(c.linkage, q[j], dq[j])    # (E-10), (E-11)
        r, f = actuator_rates(c, lay.cylinder(y, k), u[j], x, xdot)                           # (E-13)-(E-18)
        kx, dx = plant.stroke_gains[k]
        f = f + end_stop_force(x, xdot, 0.0, c.chambers.stroke, kx, dx)                       # (E-37)
        rates += list(r)
        tau[j] = joint_effort(c.linkage, q[j], f)                                             # (E-11)
    k = 0
    for j, c in zip(map(int, plant.ideal_index), plant.ideals):
        e = lay.effort(y, k) if c.lagged else None
        tau[j] = delivered_effort(c, e, u[j])                                                 # (E-36)
        if c.lagged:
            rates.append(effort_rate(c, e, u[j]))
            k += 1
    for j, (lo, hi, ks, ds) in plant.joint_stops.items():
        tau[j] = tau[j] + end_stop_force(q[j], dq[j], lo, hi, ks, ds)                         # (E-37)
    return tau, rates


def project(plant, y) -> list:
    """Π of (E-28), entry by entry: θ, θ̇ as they are, every cylinder's spool stroke and pressure
    limits, the lags' efforts as they are."""
    lay = plant.layout
    parts = [y[i] for i in range(2 * plant.n)]
    for k, c in enumerate(plant.cylinders):
        parts += list(project_cylinder(c, lay.cylinder(y, k)))
    return parts + [y[i] for i in range(lay.e_start, lay.size)]


def actuator_efforts(plant, y, u) -> list:
    """What each actuator delivers, per joint: the piston force f_p = Aa pa − Ab pb of a cylinder
    (E-17), the torque or force of an ideal actuator (E-36) at the command u."""
    lay, out, k = plant.layout, [None] * plant.n, 0
    for i, (j, c) in enumerate(zip(lay.cylinders, plant.cylinders)):
        _, _, pa, pb = lay.cylinder(y, i)
        out[j] = piston_force(c.chambers.Aa, c.chambers.Ab, pa, pb)
    for j, c in zip(map(int, plant.ideal_index), plant.ideals):
        out[j] = delivered_effort(c, lay.effort(y, k) if c.lagged else None, u[j])
        k += int(c.lagged)
    return out
