"""The output directory as a CMake project: built on its own, through add_subdirectory, and
installed for find_package and pkg-config (cmake from PyPI, a test dependency)."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

APP = """#include <stdio.h>
#include "{name}.h"
int main(void) {{
  {name}_workspace ws;
  {name}_inverse_dynamics_in in = {{{{0}}}};
  {name}_inverse_dynamics_out out;
  if ({name}_inverse_dynamics_eval(&in, &out, &ws) != 0) return 1;
  printf("tau0 %.6f\\n", out.tau[0]);
  return 0;
}}
"""


def _cmake() -> str:
    exe = Path(sys.executable).with_name("cmake")
    found = str(exe) if exe.exists() else shutil.which("cmake")
    if found is None:
        pytest.fail("cmake not found: it is a test dependency (pip install cmake)")
    return found


def _run(*args, cwd=None):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return r.stdout


def _consumer(tmp: Path, name: str, how: str, gen: Path) -> Path:
    src = tmp / f"app-{how}"
    src.mkdir()
    (src / "main.c").write_text(APP.format(name=name))
    find = f"add_subdirectory({gen} gen)" if how == "subdirectory" else f"find_package({name} REQUIRED)"
    (src / "CMakeLists.txt").write_text(
        f"cmake_minimum_required(VERSION 3.16...4.5)\nproject(app LANGUAGES C)\n{find}\n"
        f"add_executable(app main.c)\ntarget_link_libraries(app PRIVATE {name}::{name})\n")
    return src


def test_cmake_builds_alone_as_a_subdirectory_and_installed(emitted, tmp_path):
    cmake = _cmake()
    name, (model, gen) = "hydraulic_2dof", emitted["hydraulic_2dof"]
    build = tmp_path / "build"
    _run(cmake, "-S", gen, "-B", build, "-DCMAKE_BUILD_TYPE=Release")
    _run(cmake, "--build", build)
    assert "0 faults" in _run(build / f"{name}_example")
    # add_subdirectory from another project
    sub = _consumer(tmp_path, name, "subdirectory", gen)
    _run(cmake, "-S", sub, "-B", tmp_path / "b-sub")
    _run(cmake, "--build", tmp_path / "b-sub")
    tau_sub = _run(tmp_path / "b-sub" / "app")
    # installed: find_package and pkg-config
    prefix = tmp_path / "prefix"
    _run(cmake, "--install", build, "--prefix", prefix)
    found = _consumer(tmp_path, name, "installed", gen)
    _run(cmake, "-S", found, "-B", tmp_path / "b-inst", f"-DCMAKE_PREFIX_PATH={prefix}")
    _run(cmake, "--build", tmp_path / "b-inst")
    assert _run(tmp_path / "b-inst" / "app") == tau_sub
    pcs = list(prefix.rglob(f"{name}.pc"))
    assert len(pcs) == 1
    text = pcs[0].read_text()
    assert f"-l{name}" in text and "@" not in text
    flags = {k.strip(): v.strip() for k, v in (ln.split(":", 1) for ln in text.splitlines() if ": " in ln)}
    vars_ = {k: v for k, v in (ln.split("=", 1) for ln in text.splitlines() if "=" in ln and ":" not in ln.split("=")[0])}

    vars_["pcfiledir"] = str(pcs[0].parent)

    def expand(s):
        for _ in range(4):
            for k, v in vars_.items():
                s = s.replace("${" + k + "}", v)
        return s
    exe = tmp_path / "app-pc"
    cc = shutil.which("cc") or shutil.which("gcc")
    _run(cc, "-std=c99", found / "main.c", *expand(flags["Cflags"]).split(), *expand(flags["Libs"]).split(),
         *flags["Libs.private"].split(), "-o", exe)
    assert _run(exe) == tau_sub
