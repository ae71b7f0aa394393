"""The demo's sections for every shipped spec besides the rig: each simulates its scenarios into
<out>/<spec>/<scenario>/ and gets a table against its targets in the report (`vdcgen demo`)."""
from __future__ import annotations

from pathlib import Path

from ..resources import SPECS_DIR
from .scenario import list_scenarios

SPECS = SPECS_DIR                      # the shipped specs (vdcgen.resources)
# spec → the scenarios the demo runs (None: all of its own, specs/scenarios/<spec>/)
SHIPPED = {
    "crane_3dof": ("free-space", "collision-3s", "impedance-1", "impedance-2", "impedance-3"),
    "serial_6dof": None,
    "panda": None,
    "timber_crane_4dof": None,
}
ABOUT = {
    "crane_3dof": "the rig plus a hydraulic telescope: three cylinders for a 2-D task, the telescope in the null space",
    "serial_6dof": "a 6-DOF arm with ideal torque actuators, a 6-D task (position and orientation, E-35)",
    "panda": "the Franka Panda of example-robot-data through import-urdf: seven joints, a 6-D task, redundant",
    "timber_crane_4dof": "a forwarder crane: a slew motor, a lift cylinder on pins, a jib cylinder through a four-bar, "
                         "a telescope, a passive two-axis grapple below {G}; a 3-D task",
}


def other_specs(specs, rig: Path | None) -> list[tuple[Path, list[str]]]:
    """(spec path, scenario names) of every spec the demo runs besides `rig` (None: no rig)."""
    chosen = SHIPPED if specs is None else {Path(p).stem: SHIPPED.get(Path(p).stem) for p in specs}
    out = []
    for stem, names in chosen.items():
        path = SPECS / f"{stem}.yaml" if specs is None else next(Path(p) for p in specs if Path(p).stem == stem)
        if rig is not None and path.resolve() == Path(rig).resolve():
            continue
        out.append((path, list(names) if names else list_scenarios(path)))
    return out


def run_dirs(out: Path, others) -> list[Path]:
    return [out / p.stem / name for p, names in others for name in names]


def spec_section(spec_path: Path, names, out: Path, progress, force: bool) -> list[str]:
    """Simulate `names` with `spec_path` into <out>/<spec>/<name>/; the report's lines for them."""
    from .api import PAPER, _simulate
    from .tables import rendered_impedance_table, spec_table
    stem = spec_path.stem
    lines = [f"## {stem}", "", f"`specs/{spec_path.name}`: {ABOUT.get(stem, '')}.", ""]
    runs = []
    for name in names:
        rec, s, sc = _simulate(spec_path, name, out / stem / name, progress, force=force)
        runs.append((s, sc))
    lines += spec_table([(sc.name, s) for s, sc in runs])
    lines.append("")
    lines += rendered_impedance_table(s for s, _ in runs)
    for s, sc in runs:
        note = PAPER.get(sc.name, "")
        lines += [f"### {stem}: {sc.name}", "", sc.description + (f" — {note}" if note else ""), "",
                  f"![{sc.name}]({stem}/{sc.name}/tracking.png)", f"![{sc.name} joints]({stem}/{sc.name}/joints.png)", ""]
    return lines
