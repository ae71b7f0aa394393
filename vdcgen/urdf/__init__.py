"""`vdcgen import-urdf`: a URDF robot description → a vdcgen spec skeleton (YAML text).

Modules: elements (the XML, within the guards), read (links and joints, checked), plan (the
pure import plan: bodies, joints, frames, merges, notes), reference (Pinocchio's model and the
rnea check), importer (read → plan → vdcgen.spec.writer → check).

What is read, and how (docs/urdf.md has the full rules):

* The file is parsed twice. Pinocchio's URDF parser (`pinocchio.buildModelFromXML`, no meshes)
  is the reference: the URDF must be one that Pinocchio accepts, and after writing the spec the
  importer checks that the spec's inverse dynamics (the VDC recursion, `Model.inverse_dynamics`)
  equal `pinocchio.rnea` on Pinocchio's own model of the URDF at random states. The raw link
  inertias and the fixed joints, which Pinocchio folds into frames and merged inertias, are read
  from the XML itself (`xml.parsers.expat`, which also gives the line of every element for
  error messages). That read enforces the input limits of vdcgen.guards before Pinocchio sees
  the file: size, no DOCTYPE (so no entities: no billion laughs, no external files), element
  depth and count, number literals and magnitudes, and at most MAX_PARTS links and joints.
* Links become bodies (mass, COM, inertia about the COM in link axes, URDF product sign
  convention); joints become joints (`continuous` → `revolute` without limits); every moving
  joint gets an `ideal` actuator with the URDF effort limit.
* The URDF root link is `base`. Links welded to it (through fixed joints) become frames on
  `base`: they never move, so their mass has no effect on the dynamics.
* A link on a fixed joint whose own inertia vdcgen would reject (mass 0, a zero or singular
  tensor, a broken triangle inequality) is merged into the nearest body it is welded to
  (parallel-axis theorem) and becomes a frame there. A moving link whose own inertia is
  rejected takes its whole welded subtree. Dynamically this is exact: it is what Pinocchio does
  with every fixed joint.
* Names become unique C identifiers; the spec is written by vdcgen.spec.writer (PyYAML's safe
  emitter), with the import notes as comments at the end.
* Bad input raises `SpecError` (exit 2 in the CLI) naming the URDF file, the element and line.
"""
from .importer import ImportResult, import_urdf, import_urdf_file, plan_text
from .plan import ImportPlan, plan_import
from .read import read_urdf
from .reference import check_against_pinocchio, pinocchio_model, urdf_configuration

__all__ = ["ImportPlan", "ImportResult", "check_against_pinocchio", "import_urdf", "import_urdf_file",
           "pinocchio_model", "plan_import", "plan_text", "read_urdf", "urdf_configuration"]
