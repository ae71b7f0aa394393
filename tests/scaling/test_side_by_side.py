"""The Python side of bench/side_by_side.py, fast: the C++ benchmark itself (Pinocchio's templates,
one to two minutes of c++) runs only in `make bench`, never here."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bench import cpp, side_by_side

ROOT = Path(__file__).resolve().parents[2]


def test_toolchain_found_or_says_what_to_install():
    try:
        tc = cpp.toolchain()
    except cpp.EigenMissing as exc:
        assert "cmeel-eigen" in str(exc)
        pytest.skip(str(exc))
    except cpp.MissingDependency as exc:
        pytest.skip(str(exc))
    assert (tc.prefix / "include" / "pinocchio" / "multibody.hpp").is_file()
    rec = tc.flags_record()
    assert "-O2" in rec["c"] and "-O2" in rec["cxx"] and "-DNDEBUG" in rec["cxx"]


def test_input_sets_of_a_rotational_task_step_without_faults():
    """serial_6dof has rotational task axes (E-35): χ_d near log(R), and every set steps with fault 0."""
    from vdcgen.emit.function_set import function_set
    model = side_by_side.load_model("serial_6dof")
    fs = {e.short: e.function for e in function_set(model)}
    sets = side_by_side.input_sets(model, fs)          # raises on a fault
    gen = sets["generated"]
    assert set(gen) == {"vdcgen_inverse_dynamics", "vdcgen_regressor", "vdcgen_controller_step"}
    assert all(np.asarray(a).shape[0] == side_by_side.K for a in gen["vdcgen_controller_step"])
    text = side_by_side.data_text(model.to_pinocchio(), sets)
    assert text.startswith("vdcgen-side-by-side 1\n") and text.endswith("end\n")


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_glue_is_strict_c99(tmp_path):
    name = "hydraulic_2dof"
    glue = tmp_path / "glue.c"
    glue.write_text(side_by_side.glue_source(name, [(k, v) for k, v in side_by_side.GENERATED.items()]))
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{ROOT / 'generated' / name}",
                    f"-I{cpp.HERE}", "-c", str(glue), "-o", str(tmp_path / "glue.o")], check=True)


@pytest.mark.skipif(shutil.which("cc") is None or shutil.which("nm") is None, reason="no C compiler or nm")
def test_code_bytes_count_the_generated_body_not_its_wrapper(tmp_path):
    """The exported <name>_inverse_dynamics is a few bytes that call the static <name>_f0 (and gcc's
    clones of it): code_bytes must count those, and a step of 2 joints is larger than its ID."""
    name = "hydraulic_2dof"
    objs = {}
    for unit in (name, f"{name}_controller_step"):              # the step is a translation unit of its own
        src, objs[unit] = ROOT / "generated" / name / f"{unit}.c", tmp_path / f"{unit}.o"
        subprocess.run(["cc", "-std=c99", "-O2", "-c", str(src), "-o", str(objs[unit])], check=True)
    nm = subprocess.run(["nm", "-S", str(objs[name])], capture_output=True, text=True).stdout
    wrapper = next(int(p.split()[1], 16) for p in nm.splitlines() if p.split()[-1] == f"{name}_inverse_dynamics")
    id_bytes = side_by_side.code_bytes(objs[name], (ROOT / "generated" / name / f"{name}.c").read_text(),
                                       f"{name}_inverse_dynamics")
    step_unit = f"{name}_controller_step"
    step_bytes = side_by_side.code_bytes(objs[step_unit], (ROOT / "generated" / name / f"{step_unit}.c").read_text(),
                                         f"{name}_controller_step")
    assert id_bytes > 20 * wrapper and step_bytes > id_bytes, (wrapper, id_bytes, step_bytes)
