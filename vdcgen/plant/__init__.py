"""The simulated hydraulic manipulator: its laws, written once, and the two machines built from them.

One module per concept; see docs/plant.md for the equations, defaults and the integrator advice.
Each law is a plain function over `vdcgen.mathops` with a frozen dataclass of parameters: numpy
evaluates it for the Python plant (elementwise over a stack of cylinders, if wanted), CasADi SX for
the compiled one. The actuators are composed from the laws by kind, one module per kind.

- valve               orifice law ν with the laminar blend, flows, spool lag     (E-13), (E-14), (E-15)
- chambers            volumes, leakage, ṗa, ṗb held at the limits, energy        (E-16)
- friction            Stribeck/Tustin (and optional LuGre) piston friction       (E-18)
- contact             Hunt–Crossley contact with a plane of any orientation      (E-27)
- stops               an end stop: the outward rate held, the projection          (E-15), (E-16)
- integrator          fixed-step RK4 with the projection after each substep      (E-28)
- linkage             the cylinder from its pins: x, J_x = a·(p_B × u), ẋ, τ, θ(x)  (E-38)
- ideal_actuator      a torque or force source, saturated, optionally lagged     (E-36)
- hydraulic_actuator  valve + chambers + friction in the actuator's own x: [s, ṡ, pa, pb] → rates,
                      force                                                       (E-13)-(E-18)
- actuators           the kinds (protocol, KINDS): hydraulic_cylinder (E-38), hydraulic_motor
                      (E-54), ideal (E-36), each composing the laws above
- layout, actuation   the state y by parts in joint order; every actuator and stop at the joints
- sensors             encoder quantisation, pressure noise and range clamp
- overrides, params   PlantParams from a Spec plus a dict of plant overrides (checked)
- stiffness           linearised cylinder + lumped mass, eigenvalues
- machine             the machine in Python: Pinocchio ABA + cylinders + contact (`Plant`)
- rnea                the compiled plant's rigid body: Newton–Euler over the Pinocchio model, in SX
- compiled            the same machine from the same laws, emitted as C by CasADi (`CompiledPlant`)

The plant imports nothing of the controller's own code (vdcgen.dynamics, vdcgen.controller): its
cylinder kinematics (E-38) and piston force (E-17) are its own, so that a mistake in the
controller's cylinder law (E-10)-(E-12) shows in the closed loop. `Plant` and `CompiledPlant` are
imported on first use (they load Pinocchio, CasADi and the compiler).
"""
from .chambers import ChamberParams
from .contact import ContactParams, contact_force
from .friction import LuGreFriction, PlantFriction, friction_force
from .hydraulic_actuator import (STATE_NAMES, HoldingError, actuator_derivative, forces, holding_state,
                                 project_state, stack)
from .linkage import (CylinderMounts, joint_angle, joint_effort, lever, mounts_from_geometry, piston_position,
                      piston_velocity, prismatic_mounts)
from .actuators import KINDS
from .actuators.hydraulic_cylinder import CylinderParams
from .actuators.hydraulic_motor import MotorParams
from .params import PlantParams, plant_params_from_spec
from .sensors import SensorParams, encoder_reading, make_rng, pressure_reading, quantise, quantiser
from .valve import ValveParams, flows, signed_sqrt

__all__ = [
    "ChamberParams", "ContactParams", "CylinderMounts", "CylinderParams", "HoldingError", "KINDS", "LuGreFriction",
    "MotorParams",
    "PlantFriction", "PlantParams", "STATE_NAMES", "SensorParams", "ValveParams", "actuator_derivative",
    "contact_force", "encoder_reading", "flows", "forces", "friction_force", "holding_state", "joint_angle",
    "joint_effort", "lever", "make_rng", "mounts_from_geometry", "piston_position", "piston_velocity",
    "plant_params_from_spec", "pressure_reading", "prismatic_mounts", "project_state", "quantise", "signed_sqrt",
    "stack", "Plant", "CompiledPlant",
]


def __getattr__(name):
    if name == "Plant":
        from .machine import Plant
        return Plant
    if name == "CompiledPlant":
        from .compiled import CompiledPlant
        return CompiledPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
