"""The shared library's flags: -fno-semantic-interposition when the compiler accepts it, probed
once per compiler; without it when the compiler rejects it; the flags in the cache key."""
from __future__ import annotations

import shutil
import stat
from pathlib import Path

import numpy as np
import pytest

from vdcgen.harness import Harness, build, compile_library

from .test_build import _write_hand

FLAG = build.NO_INTERPOSITION

# A compiler wrapper: logs every argument list, rejects FLAG like an old clang when REJECT=1,
# otherwise runs the real compiler. Its --version differs from the real one's (own cache keys).
WRAPPER = """#!/bin/sh
echo "$*" >> {log}
case "$1" in --version) echo "fake-cc reject={reject}"; exec {cc} --version ;; esac
if [ "{reject}" = 1 ]; then
  for a in "$@"; do
    if [ "$a" = "{flag}" ]; then echo "clang: error: unknown argument: '$a'" >&2; exit 1; fi
  done
fi
exec {cc} "$@"
"""


def _wrapper(tmp: Path, reject: bool) -> tuple[Path, Path]:
    cc = shutil.which("cc") or shutil.which("gcc")
    log = tmp / f"cc-{int(reject)}.log"
    script = tmp / f"fake-cc-{int(reject)}"
    script.write_text(WRAPPER.format(log=log, cc=cc, flag=FLAG, reject=int(reject)))
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return script, log


def _compile_lines(log: Path) -> list[str]:
    return [ln for ln in log.read_text().splitlines() if " -shared" in ln]


@pytest.mark.parametrize("reject", [False, True], ids=["accepts", "rejects"])
def test_the_flag_follows_the_compiler(tmp_path, monkeypatch, reject):
    script, log = _wrapper(tmp_path, reject)
    monkeypatch.setenv("CC", str(script))
    cache = tmp_path / "cache"
    x = np.array([1.0, -2.0])
    for k in (2.0, 5.0):                                   # two builds, one probe
        src = _write_hand(tmp_path / f"src{k}", k)
        h = Harness.from_sources([src], cache_dir=cache)
        np.testing.assert_array_equal(h["hand"](x)[0], [k, -2 * k])
    compiles = _compile_lines(log)
    assert len(compiles) == 2
    assert all((FLAG in ln) is (not reject) for ln in compiles)
    probes = [ln for ln in log.read_text().splitlines() if ln.startswith(f"{FLAG} -Werror")]
    assert len(probes) == 1                                 # probed once, the answer kept
    assert build.accepts_flag([str(script)], FLAG) is (not reject)


def test_the_system_compiler_gets_the_flag(tmp_path):
    """gcc >= 5 and clang >= 9 accept it: the machines vdcgen supports."""
    assert FLAG in build.shared_flags(build.compiler_command())


def test_the_flag_is_in_the_cache_key(tmp_path, monkeypatch):
    src = _write_hand(tmp_path / "src", 3.0)
    cache = tmp_path / "cache"
    with_flag = compile_library([src], cache_dir=cache)
    monkeypatch.setattr(build, "accepts_flag", lambda cc, flag: False)
    without = compile_library([src], cache_dir=cache)
    assert without != with_flag and with_flag.is_file() and without.is_file()


def test_the_optimisation_level_is_the_makefiles():
    from vdcgen.emit.scaffold import makefile
    cflags = next(ln for ln in makefile("m").splitlines() if ln.startswith("CFLAGS"))
    opt = [f for f in build.BASE_FLAGS if f.startswith("-O")]
    assert opt == [f for f in cflags.split() if f.startswith("-O")]
