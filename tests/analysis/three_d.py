"""A 3-D task for the loop analysis (issue 21): serial_6dof (the torque arm, gravity −z) with the
contact axes [x, y, z] (the position of {tool}; three joints are redundant, held by the null-space
posture term), pressing a horizontal table (normal z). Derived from the shipped spec's text, so
it follows the shipped machine; written under names of its own (a spec named serial_6dof would
find specs/scenarios/serial_6dof/).

Compliant along z: K_d,z = 2000 N/m against 1e4 along x and y, so a plane that varied y would
start from another point (D_d,y = 400, K_d,y = 1e4) than one that varies z (400, 2000).
"""
from __future__ import annotations

from pathlib import Path

from ..conftest import SPECS

SIX = SPECS / "serial_6dof.yaml"
START = "[0.5136, -0.1392, 0.2298]"     # press-table's start: the tool 3 cm above the table
TABLE = 0.1998                          # press-table's table top (z up)

TASK = """contact:
  frame: tool
  axes: {axes}
  force: measured
  force_filter: none
  stiffness_range: [1.0e4, 1.0e5]

impedance:
  D_d: {D_d}
  K_d: {K_d}
  gains: condition_1

control:
  default:
    bandwidth: 150.0
    rho: 1.0e-3
  redundancy:
    null_space_gain: 5.0
    posture: [-0.16, 0.69, -1.61, -2.07, 0.91, 1.4]
"""


def arm_spec(tmp: Path, name: str = "torque_arm_3d", axes: str = "[x, y, z]") -> Path:
    """serial_6dof's machine with a position task on `axes` ("[x, y, z]" or "[x, y]")."""
    text = SIX.read_text()
    n = axes.count(",") + 1
    D_d, K_d = [400.0] * n, [1.0e4, 1.0e4, 2.0e3][:n]
    out = tmp / f"{name}.yaml"
    out.write_text(text[:text.index("contact:")].replace("name: serial_6dof", f"name: {name}")
                   + TASK.format(axes=axes, D_d=D_d, K_d=K_d))
    return out


def press(tmp: Path, name: str = "press-3d", D_z: float | None = None, plane: str | None = None,
          delta: str = "[0.0, 0.0, -0.031]", f_d: str = "[0.0, 0.0, -100.0]") -> Path:
    """Onto the table in 1.5 s with Gf_d = −100 N along z at the end, held 1.5 s (3 s in all);
    `D_z`: D_d,z in the scenario's spec_overrides (gains by Condition 1); `plane`: a plane
    instead of the table."""
    where = f"plane: {plane}" if plane else f"surface: {TABLE}"
    text = (f"name: {name}\nstart: {START}\nduration: 3.0\npath:\n"
            f"  - {{duration: 1.5, delta: {delta}, f_d: {f_d}}}\n  - {{duration: 1.5}}\n"
            f"{where}\ncontact: {{k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.2}}\n"
            "force: measured\ndelay: 1\nnoise: false\nsubstep: 1.0e-4\n")
    if D_z is not None:
        text += (f"spec_overrides: {{impedance: {{D_d: [400.0, 400.0, {D_z}], K_d: [1.0e+4, 1.0e+4, 2.0e+3], "
                 "gains: condition_1}}\n")
    out = tmp / f"{name}.yaml"
    out.write_text(text)
    return out
