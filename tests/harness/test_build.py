"""compile_library: content-hash cache, fresh paths for changed code, clear compile errors."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from vdcgen.errors import VdcgenError
from vdcgen.harness import (CompileError, Harness, HarnessError, compile_library,
                            default_cache_dir, load_library)

# A hand-written function in CasADi's calling convention: y = K * x (+ OFFSET from a header),
# with only the required exports plus alloc_mem/init_mem/free_mem and incref/decref counters.
HAND_C = r"""
#include "hand_const.h"
typedef long long int casadi_int;
typedef double casadi_real;
static const casadi_int sp_x[3] = {2, 1, 1};
static int n_alloc = 0, n_init = 0, n_free = 0, refs = 0, last_mem = -1;
int hand(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  last_mem = mem;
  if (res[0]) { res[0][0] = K * arg[0][0] + OFFSET; res[0][1] = K * arg[0][1] + OFFSET; }
  return 0;
}
int hand_work(casadi_int* a, casadi_int* r, casadi_int* iw, casadi_int* w) {
  if (a) *a = 1; if (r) *r = 1; if (iw) *iw = 0; if (w) *w = 0; return 0;
}
casadi_int hand_n_in(void) { return 1; }
casadi_int hand_n_out(void) { return 1; }
const casadi_int* hand_sparsity_in(casadi_int i) { return i == 0 ? sp_x : 0; }
const casadi_int* hand_sparsity_out(casadi_int i) { return i == 0 ? sp_x : 0; }
int hand_alloc_mem(void) { return 7 + n_alloc++; }
int hand_init_mem(int mem) { n_init++; return 0; }
void hand_free_mem(int mem) { n_free++; }
void hand_incref(void) { refs++; }
void hand_decref(void) { refs--; }
int hand_stats(int i) {
  switch (i) { case 0: return n_alloc; case 1: return n_init; case 2: return n_free;
               case 3: return refs; default: return last_mem; }
}
"""


def _write_hand(d: Path, k: float, offset: float = 0.0) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    (d / "hand_const.h").write_text(f"#define OFFSET {offset!r}\n")
    src = d / "hand.c"
    src.write_text(HAND_C.replace("K *", f"{k!r} *"))
    return src


def test_cache_same_path_and_new_path_on_change(tmp_path, cache_dir):
    src = _write_hand(tmp_path / "src", 2.0)
    p1 = compile_library([src], cache_dir=cache_dir)
    mtime = p1.stat().st_mtime_ns
    p2 = compile_library([src], cache_dir=cache_dir)
    assert p1 == p2 and p2.stat().st_mtime_ns == mtime          # cache hit, not rebuilt
    assert p1.parent == cache_dir and "hand" in p1.name

    h1 = Harness.from_sources([src], cache_dir=cache_dir)
    x = np.array([1.0, -2.0])
    np.testing.assert_array_equal(h1["hand"](x)[0], [2.0, -4.0])

    _write_hand(tmp_path / "src", 3.0)                            # source changes
    p3 = compile_library([src], cache_dir=cache_dir)
    assert p3 != p1 and p1.is_file()
    h3 = Harness.from_sources([src], cache_dir=cache_dir)         # same process
    np.testing.assert_array_equal(h3["hand"](x)[0], [3.0, -6.0])
    np.testing.assert_array_equal(h1["hand"](x)[0], [2.0, -4.0])  # old one still the old code

    _write_hand(tmp_path / "src", 3.0, offset=0.5)                # only the header changes
    p4 = compile_library([src], cache_dir=cache_dir)
    assert p4 not in (p1, p3)
    np.testing.assert_array_equal(Harness.from_sources([src], cache_dir=cache_dir)["hand"](x)[0],
                                  [3.5, -5.5])

    p5 = compile_library([src], cache_dir=cache_dir, extra_flags=["-DUNUSED_FLAG=1"])
    assert p5 not in (p1, p3, p4)                                 # flags are in the key
    assert not [f for f in os.listdir(cache_dir) if f.startswith(".tmp-")]


def test_memory_lifecycle_without_checkout(tmp_path, cache_dir):
    src = _write_hand(tmp_path, 1.0)
    lib = load_library(compile_library([src], cache_dir=cache_dir))
    import ctypes
    stats = lib.symbol("hand_stats")
    stats.restype, stats.argtypes = ctypes.c_int, [ctypes.c_int]
    f = lib.function("hand")
    assert (stats(0), stats(1), stats(2), stats(3)) == (1, 1, 0, 1)
    assert f.input_names == ("i0",) and f.output_names == ("o0",)   # no name_in exported
    f(np.zeros(2))
    assert stats(4) == f.mem == 7                                    # alloc_mem's id is passed
    f.close()
    assert (stats(2), stats(3)) == (1, 0)
    assert lib.names() == ["hand"]                                   # via nm (no sources given)


def test_compile_error_carries_compiler_message(tmp_path, cache_dir):
    bad = tmp_path / "bad.c"
    bad.write_text("int broken(void) { return undeclared_identifier_xyz + ; }\n")
    with pytest.raises(CompileError) as ei:
        compile_library([bad], cache_dir=cache_dir)
    err = ei.value
    assert isinstance(err, VdcgenError) and err.exit_code == 1
    assert "bad.c" in str(err) and "undeclared_identifier_xyz" in str(err)
    assert "error" in err.stderr and err.returncode not in (0, None)
    assert not [f for f in os.listdir(cache_dir) if f.startswith(".tmp-")]


def test_several_translation_units_and_an_object_link_into_one_library(tmp_path, cache_dir, monkeypatch):
    """An emitted machine's controller step is a translation unit of its own: compile_library
    compiles the C files at once and links them with an object given among them; a unit that does
    not compile is named, and no object is left behind."""
    import ctypes
    import subprocess
    import vdcgen.harness.build as build_module
    from vdcgen.harness.build import compiler_command
    (tmp_path / "a.c").write_text("double twice(double x);\ndouble four(double x) { return twice(twice(x)); }\n")
    (tmp_path / "b.c").write_text("double twice(double x) { return 2.0 * x; }\n")
    (tmp_path / "c.c").write_text("double three(double x) { return 3.0 * x; }\n")
    subprocess.run([*compiler_command(), "-fPIC", "-c", str(tmp_path / "c.c"), "-o", str(tmp_path / "c.o")], check=True)
    lib = ctypes.CDLL(str(compile_library([tmp_path / "a.c", tmp_path / "b.c", tmp_path / "c.o"], cache_dir=cache_dir)))
    for f in (lib.four, lib.three):
        f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double]
    assert lib.four(1.5) == 6.0 and lib.three(2.0) == 6.0
    monkeypatch.setattr(build_module, "PARALLEL_BYTES", 0)               # large sources: one compiler each
    lib = ctypes.CDLL(str(compile_library([tmp_path / "a.c", tmp_path / "b.c", tmp_path / "c.o"],
                                          cache_dir=tmp_path / "other")))
    lib.four.restype, lib.four.argtypes = ctypes.c_double, [ctypes.c_double]
    assert lib.four(1.5) == 6.0
    (tmp_path / "b.c").write_text("double twice(double x) { return 2.0 * x }\n")
    with pytest.raises(CompileError) as ei:
        compile_library([tmp_path / "a.c", tmp_path / "b.c"], cache_dir=cache_dir)
    assert "C compilation of b.c failed" in str(ei.value)
    assert not [f for f in os.listdir(cache_dir) if f.startswith(".tmp-")]


def test_compiler_from_env_and_missing(tmp_path, cache_dir, monkeypatch):
    src = _write_hand(tmp_path, 1.0)
    monkeypatch.setenv("CC", "no-such-compiler-vdcgen")
    with pytest.raises(CompileError, match="not found"):
        compile_library([src], cache_dir=cache_dir)
    with pytest.raises(CompileError, match="not found"):
        compile_library([tmp_path / "missing.c"], cache_dir=cache_dir)


def test_default_cache_dir(monkeypatch, tmp_path):
    monkeypatch.setenv("VDCGEN_CACHE", str(tmp_path / "c"))
    assert default_cache_dir() == tmp_path / "c" / "build"
    monkeypatch.delenv("VDCGEN_CACHE")
    assert default_cache_dir() == Path.home() / ".cache" / "vdcgen" / "build"


def test_load_errors(tmp_path):
    with pytest.raises(HarnessError, match="cannot load"):
        load_library(tmp_path / "nothing.so")


# ---------------------------------------------------------------- verified before dlopen (issue 20)
def _load_and_call(path, x):
    lib = load_library(path)
    return np.asarray(lib.function("hand")(np.asarray(x, float))[0]).ravel()


def test_the_library_carries_its_content_hash(tmp_path):
    import hashlib
    p = compile_library([_write_hand(tmp_path / "src", 6.0)], cache_dir=tmp_path / "c")
    assert (p.parent / (p.name + ".sha256")).read_text().strip() == hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.mark.parametrize("damage", ["truncated", "replaced", "record missing"])
def test_a_damaged_library_is_rebuilt_before_it_is_loaded(tmp_path, capsys, damage):
    """The issue's finding: a truncated cached .so gave SIGBUS on every run. A child process loads
    it, so a crash would show as its exit status instead of killing the test run."""
    import subprocess
    import sys
    cache = tmp_path / "c"
    p = compile_library([_write_hand(tmp_path / "src", 7.0)], cache_dir=cache)
    other = compile_library([_write_hand(tmp_path / "other", -1.0)], cache_dir=cache)
    good = p.read_bytes()
    if damage == "truncated":
        p.write_bytes(good[: len(good) // 3])
    elif damage == "replaced":
        p.write_bytes(other.read_bytes())                 # loads fine, computes -x
    else:
        (p.parent / (p.name + ".sha256")).unlink()
    code = ("import sys, numpy as np; from vdcgen.harness import compile_library, load_library; "
            f"p = compile_library([{str(tmp_path / 'src' / 'hand.c')!r}], cache_dir={str(cache)!r}); "
            "print(np.asarray(load_library(p).function('hand')(np.array([1.0, 2.0]))[0]).ravel().tolist())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[7.0, 14.0]"
    err = out.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"warning: cached compiled library {p} "), out.stderr
    assert _load_and_call(p, [1.0, 1.0]).tolist() == [7.0, 7.0]             # rebuilt in place
