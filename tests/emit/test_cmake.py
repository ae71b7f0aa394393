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


def test_without_a_build_type_it_builds_release_with_the_makefiles_flags(emitted, tmp_path):
    """The README's recipe (`cmake -S DIR -B build`, no CMAKE_BUILD_TYPE): an optimised
    library, compiled as the Makefile compiles it, read from compile_commands.json."""
    import json
    import re
    from vdcgen.emit.scaffold import makefile
    cmake = _cmake()
    name, (model, gen) = "hydraulic_2dof", emitted["hydraulic_2dof"]
    build = tmp_path / "build"
    _run(cmake, "-S", gen, "-B", build, "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON")
    cache = (build / "CMakeCache.txt").read_text()
    assert re.search(r"^CMAKE_BUILD_TYPE:STRING=Release$", cache, re.MULTILINE)
    _run(cmake, "--build", build)
    assert "0 faults" in _run(build / f"{name}_example")
    commands = json.loads((build / "compile_commands.json").read_text())
    lib = next(c["command"].split() for c in commands if c["file"].endswith(f"{name}.c"))
    makefile_flags = next(ln for ln in makefile(name).splitlines() if ln.startswith("CFLAGS")).split()[2:]
    opt = [f for f in lib if f.startswith("-O")]
    assert opt[-1] == next(f for f in makefile_flags if f.startswith("-O"))   # the last -O wins
    assert {f for f in makefile_flags if f.startswith("-W") or f == "-pedantic"} <= set(lib)
    assert "-fno-semantic-interposition" in lib and "-fPIC" in lib
    # an explicit build type is kept
    debug = tmp_path / "debug"
    _run(cmake, "-S", gen, "-B", debug, "-DCMAKE_BUILD_TYPE=Debug")
    assert re.search(r"^CMAKE_BUILD_TYPE:STRING=Debug$", (debug / "CMakeCache.txt").read_text(), re.MULTILINE)


def test_the_cmake_lists_default_to_release():
    from vdcgen.emit.scaffold import cmake_lists
    text = cmake_lists("m", "1.0.0")
    assert "if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)" in text
    assert 'set(CMAKE_BUILD_TYPE Release CACHE STRING' in text and "FORCE)" in text
    assert text.index("CMAKE_BUILD_TYPE Release") < text.index("add_library(m STATIC")
