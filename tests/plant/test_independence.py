"""The plant stays independent of the controller's own code (issue 12): nothing under vdcgen/plant
imports vdcgen.dynamics or vdcgen.controller, so that a mistake in a law they hold (the cylinder
(E-10)-(E-12), the spatial algebra) would not be in the simulated machine too. Of vdcgen, the plant
may import only itself and the shared primitives below. Checked on the source with `ast`, imports
inside functions included."""
import ast

from ..conftest import ROOT

PLANT = ROOT / "vdcgen" / "plant"
SHARED = ("vdcgen.plant", "vdcgen.spec", "vdcgen.errors", "vdcgen.guards", "vdcgen.mathops", "vdcgen.harness",
          "vdcgen.output_paths", "vdcgen.caches", "vdcgen.source_hash")


def _imported(path):
    """The absolute names of the vdcgen modules a file of vdcgen/plant imports, with their lines."""
    package = ".".join(path.parent.relative_to(ROOT).parts)          # vdcgen.plant
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            names = [name] if node.module else [f"{name}.{a.name}" for a in node.names]
            out += [(n, node.lineno) for n in names]
        elif isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
    return [(n, line) for n, line in out if n == "vdcgen" or n.startswith("vdcgen.")]


def _within(name, prefix):
    return name == prefix or name.startswith(prefix + ".")


def test_the_resolver_sees_relative_imports():
    names = {n for p in PLANT.glob("*.py") for n, _ in _imported(p)}
    assert {"vdcgen.mathops", "vdcgen.plant.linkage", "vdcgen.spec.schema", "vdcgen.harness"} <= names


def test_the_plant_imports_nothing_of_the_controller():
    files = sorted(PLANT.rglob("*.py"))
    assert len(files) >= 15
    bad = [f"{p.relative_to(ROOT)}:{line}: {name}" for p in files for name, line in _imported(p)
           if not any(_within(name, s) for s in SHARED)]
    assert not bad, "vdcgen/plant imports beyond the shared primitives:\n" + "\n".join(bad)
