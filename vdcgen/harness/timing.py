"""Time a generated function in a plain C loop (no Python in the measurement): the timing driver.

`time_in_c(c_files, "f", inputs, n_calls)` builds (cached) an executable from the generated
sources plus a small driver that declares the CasADi calling-convention prototypes itself
(`extern`, no generated header), reads the input nonzeros from stdin, calls `f` `n_calls`
times between two `clock_gettime(CLOCK_MONOTONIC)` reads, and prints ns per call. The driver
depends only on the function's name and which optional symbols it exports, so one executable
serves every input and call count.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .build import build, compile_library, default_cache_dir
from .cfunction import CFunction
from .errors import HarnessError
from .library import load_library

_OPTIONAL = ("incref", "decref", "checkout", "release", "alloc_mem", "init_mem", "free_mem")

_DRIVER = r"""/* vdcgen timing driver for {name} (generated; CasADi C calling convention). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef double vdc_real;
typedef {int_type} vdc_int;

extern int {name}(const vdc_real** arg, vdc_real** res, vdc_int* iw, vdc_real* w, int mem);
extern int {name}_work(vdc_int* sz_arg, vdc_int* sz_res, vdc_int* sz_iw, vdc_int* sz_w);
extern vdc_int {name}_n_in(void);
extern vdc_int {name}_n_out(void);
extern const vdc_int* {name}_sparsity_in(vdc_int i);
extern const vdc_int* {name}_sparsity_out(vdc_int i);
{optional_decls}
static vdc_int nnz_of(const vdc_int* sp) {{
  /* compact form: [nrow, ncol, 1] if dense, else [nrow, ncol, colind[ncol+1], row[nnz]] */
  return sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]];
}}

static double now_ns(void) {{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double) t.tv_sec * 1e9 + (double) t.tv_nsec;
}}

static void* xcalloc(vdc_int n, size_t size) {{
  void* p = calloc((size_t) (n > 0 ? n : 1), size);
  if (!p) {{ fprintf(stderr, "out of memory\n"); exit(2); }}
  return p;
}}

int main(int argc, char** argv) {{
  long long n_calls, warmup, k;
  int repeats, r, flag = 0, mem = 0;
  vdc_int sz_arg, sz_res, sz_iw, sz_w, n_in, n_out, i, j;
  const vdc_real** arg;
  vdc_real** res;
  vdc_int* iw;
  vdc_real* w;
  double t0, t1, checksum = 0;
  if (argc < 4) {{ fprintf(stderr, "usage: %s n_calls repeats warmup < inputs\n", argv[0]); return 2; }}
  n_calls = atoll(argv[1]); repeats = atoi(argv[2]); warmup = atoll(argv[3]);
  if (n_calls < 1 || repeats < 1 || warmup < 0) {{ fprintf(stderr, "bad arguments\n"); return 2; }}

  if ({name}_work(&sz_arg, &sz_res, &sz_iw, &sz_w)) {{ fprintf(stderr, "work failed\n"); return 3; }}
  n_in = {name}_n_in(); n_out = {name}_n_out();
  if (sz_arg < n_in) sz_arg = n_in;
  if (sz_res < n_out) sz_res = n_out;
  arg = (const vdc_real**) xcalloc(sz_arg, sizeof(vdc_real*));
  res = (vdc_real**) xcalloc(sz_res, sizeof(vdc_real*));
  iw = (vdc_int*) xcalloc(sz_iw, sizeof(vdc_int));
  w = (vdc_real*) xcalloc(sz_w, sizeof(vdc_real));
  for (i = 0; i < n_in; ++i) {{
    vdc_int nz = nnz_of({name}_sparsity_in(i));
    vdc_real* buf = (vdc_real*) xcalloc(nz, sizeof(vdc_real));
    if (nz > 0 && fread(buf, sizeof(vdc_real), (size_t) nz, stdin) != (size_t) nz) {{
      fprintf(stderr, "short input for argument %lld\n", (long long) i); return 2;
    }}
    arg[i] = buf;
  }}
  for (i = 0; i < n_out; ++i) res[i] = (vdc_real*) xcalloc(nnz_of({name}_sparsity_out(i)), sizeof(vdc_real));

{setup}
  for (k = 0; k < warmup; ++k) flag |= {name}(arg, res, iw, w, mem);
  for (r = 0; r < repeats; ++r) {{
    t0 = now_ns();
    for (k = 0; k < n_calls; ++k) flag |= {name}(arg, res, iw, w, mem);
    t1 = now_ns();
    printf("ns_per_call %.6f\n", (t1 - t0) / (double) n_calls);
  }}
  for (i = 0; i < n_out; ++i) {{
    vdc_int nz = nnz_of({name}_sparsity_out(i));
    printf("out %lld", (long long) i);
    for (j = 0; j < nz; ++j) {{ printf(" %a", res[i][j]); checksum += res[i][j]; }}
    printf("\n");
  }}
  printf("checksum %.17g\n", checksum);
{teardown}
  if (flag) {{ fprintf(stderr, "{name} returned a nonzero flag\n"); return 4; }}
  return 0;
}}
"""


@dataclass(frozen=True)
class CLoopResult:
    ns_per_call: float                   # best (minimum) over the repeats
    ns_per_call_all: tuple[float, ...]   # one per repeat
    outputs: tuple[np.ndarray, ...]      # output nonzeros after the last call
    executable: Path                     # the driver: `executable n_calls repeats warmup < stdin`
    stdin: bytes = b""                   # the input nonzeros it reads (float64, argument order)


def driver_source(name: str, present: Sequence[str], int_type: str = "long long int") -> str:
    """The C driver for function `name`; `present` lists the optional symbols it exports
    (suffixes from: incref, decref, checkout, release, alloc_mem, init_mem, free_mem)."""
    has = set(present)
    protos = {
        "incref": f"extern void {name}_incref(void);",
        "decref": f"extern void {name}_decref(void);",
        "checkout": f"extern int {name}_checkout(void);",
        "release": f"extern void {name}_release(int mem);",
        "alloc_mem": f"extern int {name}_alloc_mem(void);",
        "init_mem": f"extern int {name}_init_mem(int mem);",
        "free_mem": f"extern void {name}_free_mem(int mem);",
    }
    decls = "\n".join(protos[s] for s in _OPTIONAL if s in has)
    setup, teardown = [], []
    if "incref" in has:
        setup.append(f"  {name}_incref();")
    if "checkout" in has:
        setup.append(f"  mem = {name}_checkout();")
        setup.append('  if (mem < 0) { fprintf(stderr, "checkout failed\\n"); return 3; }')
        if "release" in has:
            teardown.append(f"  {name}_release(mem);")
    elif "alloc_mem" in has:
        setup.append(f"  mem = {name}_alloc_mem();")
        setup.append('  if (mem < 0) { fprintf(stderr, "alloc_mem failed\\n"); return 3; }')
        if "init_mem" in has:
            setup.append(f'  if ({name}_init_mem(mem)) {{ fprintf(stderr, "init_mem failed\\n"); '
                         'return 3; }')
        if "free_mem" in has:
            teardown.append(f"  {name}_free_mem(mem);")
    if "decref" in has:
        teardown.append(f"  {name}_decref();")
    return _DRIVER.format(name=name, int_type=int_type, optional_decls=decls,
                          setup="\n".join(setup), teardown="\n".join(teardown))


def _write_atomic(path: Path, text: str) -> None:
    if path.is_file() and path.read_text() == text:
        return
    tmp = path.with_name(f".tmp-{path.name}-{os.getpid()}-{uuid.uuid4().hex[:12]}")
    tmp.write_text(text)
    tmp.replace(path)


def run_c_loop(c_files: Sequence[Path | str], function_name: str, inputs: Sequence,
               n_calls: int, *, repeats: int = 3, warmup: int | None = None,
               include_dirs=(), extra_flags=(), cache_dir=None,
               timeout: float | None = 600, via_library: bool = False) -> CLoopResult:
    """Like `time_in_c`, returning every repeat's timing and the outputs' nonzeros.
    `via_library`: the driver calls the function in the harness's shared library (as
    `compile_library` built it, the code a simulation calls through ctypes) instead of an
    executable compiled from the sources, so the shared library's build flags are measured."""
    if n_calls < 1 or repeats < 1:
        raise ValueError("n_calls and repeats must be >= 1")
    warmup = max(1, n_calls // 10) if warmup is None else int(warmup)
    c_files = [Path(f) for f in c_files]
    kw = dict(include_dirs=include_dirs, extra_flags=extra_flags, cache_dir=cache_dir)
    # Load the library in Python once: sparsity (to scatter the dense inputs), the optional
    # symbols present and casadi_int's size decide the driver.
    lib_path = compile_library(c_files, **kw)
    lib = load_library(lib_path, sources=c_files)
    if lib.real_size != 8:       # the driver's buffers are double (a float build: bench/embedded.py times it)
        raise HarnessError(f"{function_name}: casadi_real is {lib.real_size} bytes; the C timing loop "
                           f"times double builds only")
    f = CFunction(lib, function_name)
    try:
        f.load_inputs(list(inputs))
        payload = b"".join(np.ascontiguousarray(nz, dtype=np.float64).tobytes() for nz in f.nz_in)
        present = [s for s in _OPTIONAL if lib.has_symbol(f"{function_name}_{s}")]
        nnz_out = [sp.nnz for sp in f.output_sparsity]
    finally:
        f.close()
    int_type = "long long int" if lib.int_size == 8 else "int"

    out_dir = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
    drivers = out_dir / "drivers"
    drivers.mkdir(parents=True, exist_ok=True)
    src = driver_source(function_name, present, int_type)
    # Content-named, so concurrent runs for different libraries never share a driver file.
    driver = drivers / f"vdc_time_{function_name}_{hashlib.sha256(src.encode()).hexdigest()[:12]}.c"
    _write_atomic(driver, src)
    linked = [driver, lib_path] if via_library else [*c_files, driver]   # an absolute .so path: no rpath
    exe = build(linked, kind="exe", stem=f"time_{function_name}{'_so' if via_library else ''}", **kw)

    try:
        proc = subprocess.run([str(exe), str(int(n_calls)), str(int(repeats)), str(warmup)],
                              input=payload, capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise HarnessError(f"timing driver for {function_name} timed out after {timeout} s") \
            from exc
    if proc.returncode != 0:
        err = proc.stderr.decode(errors="replace").strip()
        raise HarnessError(f"timing driver for {function_name} failed "
                           f"(exit {proc.returncode}): {err}")
    times, outs = [], {}
    for line in proc.stdout.decode().splitlines():
        parts = line.split()
        if parts and parts[0] == "ns_per_call":
            times.append(float(parts[1]))
        elif parts and parts[0] == "out":
            outs[int(parts[1])] = np.array([float.fromhex(v) for v in parts[2:]])
    if len(times) != repeats or len(outs) != len(nnz_out):
        raise HarnessError(f"timing driver for {function_name}: unexpected output "
                           f"{proc.stdout.decode(errors='replace')[:500]!r}")
    return CLoopResult(min(times), tuple(times), tuple(outs[i] for i in range(len(nnz_out))), exe, payload)


def time_in_c(c_files: Sequence[Path | str], function_name: str, inputs: Sequence,
              n_calls: int, **kwargs) -> float:
    """Nanoseconds per call of `function_name` (from the generated `c_files`) evaluated
    `n_calls` times in a C loop at the given dense `inputs`; the minimum over `repeats`
    (default 3) timed loops after `warmup` (default n_calls // 10) untimed calls.
    Compiled with `-O2 -std=c99` like `compile_library` (executable cached the same way).
    Other kwargs: repeats, warmup, include_dirs, extra_flags, cache_dir, timeout."""
    return run_c_loop(c_files, function_name, inputs, n_calls, **kwargs).ns_per_call
