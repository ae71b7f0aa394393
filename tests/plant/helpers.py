"""Shared helpers of the plant tests."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from vdcgen.plant import plant_params_from_spec
from vdcgen.plant.integrator import rk4_step
from vdcgen.spec import load_spec

SPEC = Path(__file__).resolve().parents[2] / "specs" / "hydraulic_2dof.yaml"


def reference_spec():
    return load_spec(SPEC)


def reference_plant(overrides=None):
    return plant_params_from_spec(reference_spec(), overrides)


def of_type(p, type_: str) -> tuple:
    """The actuators of one kind of a PlantParams (its `actuators`) or a Plant (its drives), in
    spec (joint) order."""
    acts = p.actuators if hasattr(p, "actuators") else [d.params for d in p.drives]
    return tuple(a for a in acts if a.type == type_)


def cylinders(p) -> tuple:
    return of_type(p, "hydraulic_cylinder")


def ideals(p) -> tuple:
    return of_type(p, "ideal")


def reference_cylinders(overrides=None) -> tuple:
    return cylinders(reference_plant(overrides))


RIG_START = np.radians([35.9, -99.8])


def random_states(plant, count, seed=0, start=RIG_START):
    """(y, u) of a two-joint hydraulic machine (two parts [s, ṡ, pa, pb]) near `start`: in and out
    of contact, near-zero joint speed, spools past their stops, pressures at and beyond their
    limits, commands beyond ±1."""
    rng = np.random.default_rng(seed)
    y0 = plant.rest_state(start)
    for i in range(count):
        y = y0.copy()
        y[:2] += rng.normal(0, 0.05, 2)
        y[2:4] = rng.normal(0, 0.2, 2) * (1e-3 if i % 5 == 0 else 1.0)
        z = y[4:].reshape(2, 4)          # a view: writes into y
        z[:, 0] = rng.uniform(-1.2, 1.2, 2)
        z[:, 1] = rng.normal(0, 50, 2)
        z[:, 2:] = rng.uniform(-1e6, 21e6, (2, 2))
        if i % 3 == 0:
            z[:, 2:] = rng.choice([0.0, 1e6, 19e6, 20e6], (2, 2))
        yield y, rng.uniform(-1.3, 1.3, 2)


def rk4(f, z, h, n, project=lambda z: z):
    """n substeps of the plant's RK4 with projection (E-28) of ż = f(z); the trajectory (n+1, ...)."""
    out = [np.asarray(z, dtype=float)]
    for _ in range(n):
        out.append(rk4_step(f, out[-1], h, project))
    return np.array(out)


MOTOR_ACTUATORS = """actuators:
  - name: lift_motor            # a slew drive: 10 cm³/rad (63 cm³/rev) through a 100:1 gear
    joint: lift
    type: hydraulic_motor
    hydraulics:
      displacement: 1.0e-5
      ratio: 100.0
      Va0: 1.0e-3
      Vb0: 1.0e-3
      <<: &oil {beta: 8.0e8, p_supply: 19.0e6, p_return: 1.0e6, leakage: 1.0e-13,
                valve: {c: 8.9e-7, spool_frequency: 40.0, spool_damping: 0.7}}
    control: &gains {k_x: 1.0e-2, k_f: 5.0e-10, rho_friction: 1.0e6, rho_pressure: 0.0}
  - name: tilt_cylinder
    joint: tilt
    type: hydraulic_cylinder
    geometry: {L1: 1.132, L11: 0.309, x0: 0.85, angle_offset: -0.20, angle_sign: -1}
    hydraulics: {<<: *oil, bore: 0.080, rod: 0.045, stroke: 0.59, Va0: 4.0e-3, Vb0: 4.0e-3}
    control: *gains
"""


def motor_spec_text() -> str:
    """hydraulic_2dof with its lift cylinder replaced by a hydraulic motor (a slew drive), its tilt
    cylinder as it is, the rest (the retune box of the lift's gains too) as they are."""
    text = SPEC.read_text()
    start, end = text.index("actuators:\n"), text.index("\nframes:")
    return text[:start] + MOTOR_ACTUATORS + text[end:]


def motor_spec():
    from vdcgen.spec import parse_spec
    return parse_spec(motor_spec_text(), "hydraulic_motor_2dof.yaml")
