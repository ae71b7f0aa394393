"""Compile CasADi-generated C, load it with ctypes and call or time it.

    from vdcgen.harness import Harness, time_in_c
    h = Harness.from_sources(["gen.c"])     # compiled once, cached by content hash
    y, = h["f"](x)                          # dense numpy in, dense numpy out
    ns = time_in_c(["gen.c"], "f", [x], 100_000)

`CFunction` objects are not thread-safe (each owns its buffers); make one per thread.

Modules: build (cc, content-hash cache), library (dlopen, symbols, `Harness`), cfunction (the
callable), buffers (dense arrays in and out of the nonzero buffers), sparsity (CasADi's compressed
column storage), timing (the C timing loop), errors.
"""
from .build import CompileError, compile_library, default_cache_dir
from .cfunction import CFunction
from .errors import CallError, HarnessError
from .library import Harness, Library, load_library
from .sparsity import Sparsity
from .timing import CLoopResult, driver_source, run_c_loop, time_in_c

__all__ = [
    "CompileError", "compile_library", "default_cache_dir",
    "CallError", "CFunction", "Harness", "HarnessError", "Library", "Sparsity", "load_library",
    "CLoopResult", "driver_source", "run_c_loop", "time_in_c",
]
