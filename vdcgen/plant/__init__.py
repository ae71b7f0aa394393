"""Plant components of the simulated hydraulic manipulator (numpy functions, frozen dataclasses).

One module per concept; see docs/plant.md for the equations, defaults and the integrator advice.

- cylinder            piston position x(θ) and lever J_x(θ)                      (equations.md §4)
- valve               four-edge valve flows, regularised ν, spool lag + stroke   (§5)
- chambers            ṗa, ṗb, leakage, pressure limits, piston force, energy     (§5)
- friction            Stribeck/Tustin (and optional LuGre) piston friction
- contact             Hunt–Crossley contact with a horizontal surface, Coulomb friction in X
- sensors             encoder quantisation, pressure noise and range clamp
- params              PlantParams from a Spec plus a dict of plant overrides
- hydraulic_actuator  one cylinder composed: [s, ṡ, pa, pb] → derivative, rod force
- stiffness           linearised cylinder + lumped mass, eigenvalues
- machine             the whole machine in Python: Pinocchio ABA + cylinders + contact (`Plant`)
- compiled            the same machine emitted as C by CasADi and integrated in C (`CompiledPlant`)

`Plant` and `CompiledPlant` are imported on first use (they load Pinocchio, CasADi and the compiler).
"""
from .chambers import ChamberParams
from .contact import ContactParams, contact_force
from ..dynamics.cylinder import Linkage, joint_effort, lever, piston_position, piston_velocity
from .friction import LuGreFriction, PlantFriction, friction_force
from .hydraulic_actuator import (STATE_NAMES, HoldingError, actuator_derivative, forces, holding_state,
                                 project_state, stack)
from .params import CylinderParams, PlantParams, plant_params_from_spec
from .sensors import SensorParams, encoder_reading, make_rng, pressure_reading, quantise
from .valve import ValveParams, flows, signed_sqrt

__all__ = [
    "ChamberParams", "ContactParams", "CylinderParams", "HoldingError", "Linkage", "LuGreFriction", "PlantFriction",
    "PlantParams", "STATE_NAMES", "SensorParams", "ValveParams", "actuator_derivative", "contact_force",
    "encoder_reading", "flows", "forces", "friction_force", "holding_state", "joint_effort", "lever",
    "make_rng", "piston_position", "piston_velocity", "plant_params_from_spec", "pressure_reading",
    "project_state", "quantise", "signed_sqrt", "stack", "Plant", "CompiledPlant",
]


def __getattr__(name):
    if name == "Plant":
        from .machine import Plant
        return Plant
    if name == "CompiledPlant":
        from .compiled import CompiledPlant
        return CompiledPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
