"""`import_urdf`: read the URDF (vdcgen.urdf.read), ask Pinocchio for its model, plan the spec
(vdcgen.urdf.plan), write it (vdcgen.spec.writer) and check it against `pinocchio.rnea`."""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InternalError
from ..guards import read_text
from ..spec.writer import spec_text
from .plan import ImportPlan, plan_import
from .read import read_urdf
from .reference import check_against_pinocchio, pinocchio_model


@dataclass(frozen=True)
class ImportResult:
    yaml: str                    # the spec text
    name: str                    # spec name
    joint_names: dict            # URDF joint name → spec joint name (moving joints, spec order)
    n_dof: int
    notes: tuple                 # what was merged, ignored or renamed
    check_error: float | None    # max relative error of ID vs pinocchio.rnea (None: not checked)
    plan: ImportPlan | None = None


def plan_text(plan: ImportPlan, file: str) -> str:
    """The spec YAML of an import plan, with a header and the import notes as comments."""
    header = [f"Spec skeleton imported from {Path(file).name} by `vdcgen import-urdf` (vdcgen/urdf/).",
              "Bodies, joints and inertias follow the URDF (inertias about the COM, link axes, URDF sign",
              "convention); every moving joint has an ideal torque/force actuator. Add frames, subsystems,",
              "contact, impedance and control gains as needed (docs/spec.md)."]
    comments = {"frames": "URDF links on fixed joints: welded to the base, or merged into a body (docs/urdf.md)"}
    footer = ["import notes:"] + [f"  {n}" for n in plan.notes] if plan.notes else []
    return spec_text(plan.spec_data(), header=header, comments=comments, footer=footer)


def import_urdf(text: str, file: str = "<urdf>", name: str | None = None, sample_time: float = 1e-3,
                check: bool = True, n_check: int = 20) -> ImportResult:
    """URDF text → spec YAML text (docs/urdf.md). Raises SpecError on bad input."""
    robot = read_urdf(text, file)
    pm = pinocchio_model(text, file)
    plan = plan_import(robot, file, name, sample_time)
    result = ImportResult(plan_text(plan, file), plan.name, plan.joint_names, len(plan.actuators),
                          plan.notes, None, plan)
    if check:
        err = check_against_pinocchio(result, pm, n_check)
        if not err <= 1e-9:
            raise InternalError(f"import of {file}: the spec's inverse dynamics differ from pinocchio.rnea "
                                f"on the URDF model (max relative error {err:.3g})")
        result = replace(result, check_error=err)
    return result


def import_urdf_file(path, out=None, **kw) -> ImportResult:
    """Import the URDF at `path`; with `out`, write the spec there (atomically; an existing file
    there is replaced: the user named it)."""
    from ..output_paths import atomic_write, check_file_path
    if out is not None:
        check_file_path(out, "the spec YAML")
    path = Path(path)
    file = str(path)
    text, _ = read_text(path, "a URDF (XML) file")
    result = import_urdf(text, file, **kw)
    if out is not None:
        atomic_write(out, result.yaml, "the spec YAML")
    return result
