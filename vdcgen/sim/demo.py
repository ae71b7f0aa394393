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


def _row(s: dict, checks: str) -> str:
    from .api import _fmt, _oscillation_cell
    steady = s.get("steady_contact_force_N")
    dev = s.get("max_force_deviation_N")
    pct = "—" if dev is None or not steady else f"{100 * dev / abs(steady):.2f} %"
    sat = s.get("effort_saturated_fraction") if s.get("effort_saturated_fraction") is not None \
        else s.get("valve_saturated_fraction")
    limits = ", ".join(f"{j} +{v['excursion'] * 1e3:.1f} mrad" for j, v in
                       (s.get("limit_violations") or {}).items()) or "none"
    return (f"| {s['scenario']} | {_fmt(s['max_cartesian_error_m'], 1e3, 3)} | "
            f"{_fmt(s.get('max_orientation_error_rad'), 1e3, 2)} | {_fmt(s.get('max_tangential_error_m'), 1e3, 2)} | "
            f"{_fmt(steady, 1, 1)} | {_fmt(dev, 1, 2)} / {_fmt(s.get('rms_force_deviation_N'), 1, 2)} | "
            f"{_fmt(s.get('max_force_deviation_sensed_N'), 1, 2)} / {_fmt(s.get('rms_force_deviation_sensed_N'), 1, 2)} | "
            f"{pct} | "
            f"{_fmt(sat, 1, 2)} | {limits} | {_oscillation_cell(s)} | {_fmt(s['realtime_factor'], 1, 1)} | {checks} |")


def spec_section(spec_path: Path, names, out: Path, progress, force: bool) -> list[str]:
    """Simulate `names` with `spec_path` into <out>/<spec>/<name>/; the report's lines for them."""
    from .api import PAPER, _simulate, rendered_impedance_lines, target_checks
    stem = spec_path.stem
    lines = [f"## {stem}", "", f"`specs/{spec_path.name}`: {ABOUT.get(stem, '')}.", "",
             "| scenario | max pos. err [mm] | max orient. err [mrad] | max tangential err [mm] | steady Gf_n [N] "
             "| max / rms dev. (P-40) [N] | the controller's force: max / rms dev. [N] | dev. / steady | sat. frac "
             "| limit violations | oscillating "
             "(HF rms command / force [N]) | RT factor | targets |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    runs = []
    for name in names:
        rec, s, sc = _simulate(spec_path, name, out / stem / name, progress, force=force)
        runs.append((s, sc))
        checks = ", ".join(f"{lbl} {'✓' if ok else '✗'}" for lbl, ok in target_checks(sc.name, s)) or "—"
        lines.append(_row(s, checks))
    lines.append("")
    lines += rendered_impedance_lines(s for s, _ in runs)
    for s, sc in runs:
        note = PAPER.get(sc.name, "")
        lines += [f"### {stem}: {sc.name}", "", sc.description + (f" — {note}" if note else ""), "",
                  f"![{sc.name}]({stem}/{sc.name}/tracking.png)", f"![{sc.name} joints]({stem}/{sc.name}/joints.png)", ""]
    return lines
