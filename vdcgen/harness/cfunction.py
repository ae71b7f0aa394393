"""Call CasADi-generated C functions from Python through ctypes.

For a function NAME the generated code exports (CasADi C calling convention)::

    int NAME(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
    int NAME_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);
    casadi_int NAME_n_in(void);  casadi_int NAME_n_out(void);
    const casadi_int* NAME_sparsity_in(casadi_int i);  const casadi_int* NAME_sparsity_out(...);
    const char* NAME_name_in(casadi_int i);  const char* NAME_name_out(casadi_int i);
    casadi_real NAME_default_in(casadi_int i);
    int NAME_checkout(void); void NAME_release(int mem); void NAME_incref(void);
    void NAME_decref(void); int NAME_alloc_mem(void); int NAME_init_mem(int mem);
    void NAME_free_mem(int mem);

(all but the first six optional). A `CFunction` reads the sizes and sparsities once and owns
its nonzero buffers, work vectors and `arg`/`res` pointer arrays, so a call only copies the
inputs in, makes one foreign call and copies the outputs out.

Thread safety: a `CFunction` is NOT thread-safe (its buffers are shared by every call); the
generated code itself is reentrant, so use one `CFunction` per thread (`CFunction(lib, name)`
builds a fresh one; `Library.function` returns a shared, cached one).
"""
from __future__ import annotations

import ctypes
import functools
import re
import shutil
import subprocess
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import VdcgenError
from .build import compile_library


class HarnessError(VdcgenError):
    """A library or function does not look like CasADi-generated code, or a call is wrong."""

    exit_code = 1


class CallError(HarnessError, ValueError):
    """Bad arguments to a CFunction call (count or shape), or a nonzero return flag."""


# --------------------------------------------------------------------------------------------
# Sparsity
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Sparsity:
    """Compressed column storage: `colind[ncol+1]`, `row[nnz]` (as in CasADi)."""

    nrow: int
    ncol: int
    colind: tuple[int, ...]
    row: tuple[int, ...]

    @property
    def nnz(self) -> int:
        return self.colind[-1]

    @property
    def is_dense(self) -> bool:
        return self.nnz == self.nrow * self.ncol

    @property
    def shape(self) -> tuple[int, int]:
        return (self.nrow, self.ncol)

    @property
    def dense_shape(self) -> tuple[int, ...]:
        """Shape of the dense numpy arrays the harness returns: (nrow,) for column vectors."""
        return (self.nrow,) if self.ncol == 1 else (self.nrow, self.ncol)

    def cols(self) -> np.ndarray:
        """Column index of each nonzero."""
        return np.repeat(np.arange(self.ncol, dtype=np.intp), np.diff(self.colind))

    @classmethod
    def from_compact(cls, sp) -> "Sparsity":
        """Decode CasADi's compact form: `[nrow, ncol, 1]` if dense, else
        `[nrow, ncol, colind[ncol+1], row[nnz]]` (colind[0] is always 0, so no ambiguity)."""
        nrow, ncol = int(sp[0]), int(sp[1])
        if nrow < 0 or ncol < 0:
            raise HarnessError(f"corrupt sparsity pattern (nrow={nrow}, ncol={ncol})")
        if int(sp[2]) == 1:
            colind = tuple(range(0, nrow * ncol + 1, nrow)) if nrow else (0,) * (ncol + 1)
            row = tuple(range(nrow)) * ncol
        else:
            colind = tuple(int(sp[2 + j]) for j in range(ncol + 1))
            nnz = colind[-1]
            row = tuple(int(sp[3 + ncol + k]) for k in range(nnz))
        return cls(nrow, ncol, colind, row)


# --------------------------------------------------------------------------------------------
# Library
# --------------------------------------------------------------------------------------------

_N_IN_RE = re.compile(r"\b([A-Za-z_]\w*)_n_in\s*\(\s*(?:void)?\s*\)\s*\{")
_INT_SIZE_RE = re.compile(r"\b([A-Za-z_]\w*_casadi_int_size)\s*\(")
_REQUIRED = ("", "_work", "_n_in", "_n_out", "_sparsity_in", "_sparsity_out")


class Library:
    """A loaded shared library of CasADi-generated functions."""

    def __init__(self, path: Path | str, *, sources: Sequence[Path | str] | None = None):
        self.path = Path(path)
        try:
            self.cdll = ctypes.CDLL(str(self.path))
        except OSError as exc:
            raise HarnessError(f"cannot load shared library {self.path}: {exc}") from exc
        self.sources = tuple(Path(s) for s in sources) if sources else ()
        self._functions: dict[str, CFunction] = {}
        self._names: list[str] | None = None
        self.int_size = self._detect_int_size()
        self.c_int_t = {8: ctypes.c_longlong, 4: ctypes.c_int}.get(self.int_size)
        if self.c_int_t is None:
            raise HarnessError(f"{self.path.name}: unsupported casadi_int size {self.int_size}")

    # ---- symbols -------------------------------------------------------------------------
    def has_symbol(self, sym: str) -> bool:
        try:
            getattr(self.cdll, sym)
            return True
        except AttributeError:
            return False

    def symbol(self, sym: str):
        return getattr(self.cdll, sym)

    @functools.cached_property
    def _exported(self) -> list[str] | None:
        """Dynamic symbols defined by the library (via `nm -D`), or None if unavailable."""
        nm = shutil.which("nm")
        if nm is None:
            return None
        args = [nm, "-g", "-U", str(self.path)] if _is_macho(self.path) else \
               [nm, "-D", "--defined-only", str(self.path)]
        try:
            out = subprocess.run(args, capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.SubprocessError):
            return None
        if out.returncode != 0:
            return None
        syms = []
        for line in out.stdout.splitlines():
            parts = line.split()
            if len(parts) >= 2:
                s = parts[-1]
                syms.append(s[1:] if _is_macho(self.path) and s.startswith("_") else s)
        return syms

    def _candidates(self) -> list[str] | None:
        if self.sources:
            text = "\n".join(Path(s).read_text(errors="replace") for s in self.sources)
            return sorted(set(_N_IN_RE.findall(text))) + \
                [m for m in set(_INT_SIZE_RE.findall(text))]
        syms = self._exported
        if syms is None:
            return None
        return [s[: -len("_n_in")] for s in syms if s.endswith("_n_in")] + \
               [s for s in syms if s.endswith("_casadi_int_size")]

    def _detect_int_size(self) -> int:
        cands = self._candidates() or []
        for sym in cands:
            if sym.endswith("_casadi_int_size") and self.has_symbol(sym):
                fn = self.symbol(sym)
                fn.restype, fn.argtypes = ctypes.c_int, []
                size = int(fn())
                real_sym = sym[: -len("_int_size")] + "_real_size"
                if self.has_symbol(real_sym):
                    rf = self.symbol(real_sym)
                    rf.restype, rf.argtypes = ctypes.c_int, []
                    if int(rf()) != 8:
                        raise HarnessError(f"{self.path.name}: casadi_real is not double "
                                           f"(size {int(rf())}); only double is supported")
                return size
        return 8    # CasADi's default: long long int

    def names(self) -> list[str]:
        """Names of the CasADi functions the library exports (from the sources it was built
        from, else from `nm`). Raises HarnessError if they cannot be discovered."""
        if self._names is None:
            cands = self._candidates()
            if cands is None:
                raise HarnessError(f"{self.path.name}: cannot list functions (no sources known "
                                   "and `nm` unavailable); ask for functions by name")
            self._names = sorted({c for c in cands if not c.endswith("_casadi_int_size")
                                  and all(self.has_symbol(c + s) for s in _REQUIRED)})
        return list(self._names)

    def __contains__(self, name: str) -> bool:
        return all(self.has_symbol(name + s) for s in _REQUIRED)

    def function(self, name: str) -> "CFunction":
        """The (cached, shared) CFunction for `name`. For an independent instance with its
        own buffers (e.g. one per thread) construct `CFunction(library, name)`."""
        f = self._functions.get(name)
        if f is None or f.closed:
            f = self._functions[name] = CFunction(self, name)
        return f

    def __repr__(self) -> str:
        return f"Library({str(self.path)!r})"


def _is_macho(path: Path) -> bool:
    return path.suffix == ".dylib"


def load_library(path: Path | str, *, sources: Sequence[Path | str] | None = None) -> Library:
    """Load a shared library of CasADi-generated code. `sources` (optional) lets `names()`
    work without `nm`."""
    return Library(path, sources=sources)


# --------------------------------------------------------------------------------------------
# CFunction
# --------------------------------------------------------------------------------------------

def _cleanup(release, free_mem, decref, mem):
    if release is not None:
        release(mem)
    elif free_mem is not None:
        free_mem(mem)
    if decref is not None:
        decref()


_ndarray = np.ndarray


class _In:
    """Scatter a dense input into its nonzero buffer. `load` is a closure specialised for the
    pattern (dense vector / dense matrix / sparse) with a fast path for float64 ndarrays of the
    canonical shape; anything else goes through `load_general` (conversion + shape check)."""

    __slots__ = ("name", "sp", "buf", "nz", "accepted", "view", "rows", "cols", "default",
                 "load")

    def __init__(self, name: str, sp: Sparsity, default: float):
        self.name, self.sp, self.default = name, sp, default
        self.buf = np.zeros(max(sp.nnz, 1), dtype=np.float64)
        self.nz = nz = self.buf[: sp.nnz]
        n, m = sp.shape
        acc = {(n, m)}
        if m == 1:
            acc.add((n,))
        if n == 1:
            acc.add((m,))
        if n * m == 1:
            acc.add(())
        self.accepted = acc
        general = self.load_general
        if sp.is_dense:
            # (nrow, ncol) Fortran-ordered view onto the nonzeros: assignment = scatter.
            self.view = view = nz.reshape(m, n).T
            self.rows = self.cols = None
            if m == 1:
                shp = (n,)

                def load(x):
                    if type(x) is _ndarray and x.shape == shp:
                        nz[:] = x
                    else:
                        general(x)
            else:
                shp = (n, m)

                def load(x):
                    if type(x) is _ndarray and x.shape == shp:
                        view[...] = x
                    else:
                        general(x)
        else:
            self.view = None
            self.rows = rows = np.asarray(sp.row, dtype=np.intp)
            self.cols = cols = sp.cols()
            shp = (n,) if m == 1 else (n, m)
            take = (lambda x: x[rows]) if m == 1 else (lambda x: x[rows, cols])

            def load(x):
                if type(x) is _ndarray and x.shape == shp:
                    nz[:] = take(x)
                else:
                    general(x)
        self.load = load
        if default != 0.0:
            self.buf[:] = default

    def load_general(self, x) -> None:
        if x is None:
            self.buf[:] = self.default
            return
        try:
            a = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise CallError(f"input {self.name!r}: cannot convert to a float array: {exc}") \
                from exc
        if a.shape not in self.accepted:
            raise CallError(f"input {self.name!r}: shape {a.shape} does not match "
                            f"{self.sp.nrow}x{self.sp.ncol} (accepted: "
                            f"{', '.join(map(str, sorted(self.accepted, key=len)))})")
        a = a.reshape(self.sp.shape)
        if self.view is not None:
            self.view[...] = a
        elif self.sp.nnz:
            self.nz[:] = a[self.rows, self.cols]


class _Out:
    """Gather a nonzero buffer into a dense output (structural zeros are zero). `new()`
    returns a fresh array; `write(out)` fills a preallocated one."""

    __slots__ = ("name", "sp", "buf", "nz", "shape", "view", "rows", "cols", "new", "write")

    def __init__(self, name: str, sp: Sparsity):
        self.name, self.sp = name, sp
        self.buf = np.zeros(max(sp.nnz, 1), dtype=np.float64)
        self.nz = nz = self.buf[: sp.nnz]
        self.shape = shape = sp.dense_shape
        n, m = sp.shape
        if sp.is_dense:
            self.view = nz if m == 1 else nz.reshape(m, n).T
            self.rows = self.cols = None
            self.new = self.view.copy          # ndarray.copy() is C-ordered
            view, general = self.view, self.write_general

            def write(out):
                if out.shape == shape:
                    out[...] = view
                else:
                    general(out)
            self.write = write
        else:
            self.view = None
            self.rows = rows = np.asarray(sp.row, dtype=np.intp)
            self.cols = cols = sp.cols()
            zeros = np.zeros
            if m == 1:
                def new():
                    out = zeros(shape)
                    out[rows] = nz
                    return out
            else:
                def new():
                    out = zeros(shape)
                    out[rows, cols] = nz
                    return out
            self.new = new
            self.write = self.write_general

    def write_general(self, out: np.ndarray) -> None:
        shp = out.shape
        if shp != self.shape and shp != self.sp.shape:
            raise CallError(f"output {self.name!r}: array of shape {shp} given, "
                            f"expected {self.shape}")
        if self.view is not None:
            out[...] = self.view if shp == self.view.shape else self.view.reshape(shp)
        else:
            out[...] = 0.0
            if self.sp.nnz:
                if out.ndim == 1:
                    out[self.rows] = self.nz
                else:
                    out[self.rows, self.cols] = self.nz


class CFunction:
    """One CasADi-generated C function, with its buffers allocated once.

    `f(*inputs)` takes dense array-likes (shape (nrow, ncol); column vectors also as (nrow,);
    scalars as ()), drops structurally-zero entries, calls the C function and returns a tuple
    of new dense arrays (shape (nrow,) for column vectors, else (nrow, ncol)). `None` as an
    input means the function's default (`NAME_default_in`, normally 0).
    `f.call_into(inputs, outputs)` writes into preallocated arrays instead (`None` in
    `outputs` skips that output: CasADi then does not compute it).
    `f.nz_in` / `f.nz_out` and `f.call_raw()` are the bare nonzero buffers and call.

    Not thread-safe: every call uses this instance's buffers (see module docstring).
    """

    def __init__(self, library: Library, name: str):
        self.library, self.name = library, name
        self.closed = True
        lib = library
        missing = [name + s for s in _REQUIRED if not lib.has_symbol(name + s)]
        if missing:
            raise HarnessError(f"{lib.path.name}: no CasADi function {name!r} "
                               f"(missing symbol(s) {', '.join(missing)})")
        I = lib.c_int_t
        P = ctypes.POINTER

        def sym(suffix, restype, argtypes):
            if not lib.has_symbol(name + suffix):
                return None
            fn = lib.symbol(name + suffix)
            fn.restype, fn.argtypes = restype, argtypes
            return fn

        n_in_f = sym("_n_in", I, [])
        n_out_f = sym("_n_out", I, [])
        sp_in_f = sym("_sparsity_in", P(I), [I])
        sp_out_f = sym("_sparsity_out", P(I), [I])
        work_f = sym("_work", ctypes.c_int, [P(I)] * 4)
        name_in_f = sym("_name_in", ctypes.c_char_p, [I])
        name_out_f = sym("_name_out", ctypes.c_char_p, [I])
        default_f = sym("_default_in", ctypes.c_double, [I])
        incref = sym("_incref", None, [])
        decref = sym("_decref", None, [])
        checkout = sym("_checkout", ctypes.c_int, [])
        release = sym("_release", None, [ctypes.c_int])
        alloc_mem = sym("_alloc_mem", ctypes.c_int, [])
        init_mem = sym("_init_mem", ctypes.c_int, [ctypes.c_int])
        free_mem = sym("_free_mem", None, [ctypes.c_int])

        self.n_in, self.n_out = int(n_in_f()), int(n_out_f())

        def sparsity(f, i, what):
            p = f(i)
            if not p:
                raise HarnessError(f"{name}_sparsity_{what}({i}) returned NULL")
            return Sparsity.from_compact(p)

        def io_name(f, i, prefix):
            if f is not None:
                s = f(i)
                if s:
                    return s.decode()
            return f"{prefix}{i}"

        self.input_sparsity = tuple(sparsity(sp_in_f, i, "in") for i in range(self.n_in))
        self.output_sparsity = tuple(sparsity(sp_out_f, i, "out") for i in range(self.n_out))
        self.input_names = tuple(io_name(name_in_f, i, "i") for i in range(self.n_in))
        self.output_names = tuple(io_name(name_out_f, i, "o") for i in range(self.n_out))
        defaults = [float(default_f(i)) if default_f is not None else 0.0
                    for i in range(self.n_in)]

        sz = [I(0) for _ in range(4)]
        flag = work_f(*(ctypes.byref(s) for s in sz))
        if flag:
            raise HarnessError(f"{name}_work returned {flag}")
        sz_arg, sz_res, sz_iw, sz_w = (int(s.value) for s in sz)
        self.work_sizes = {"sz_arg": sz_arg, "sz_res": sz_res, "sz_iw": sz_iw, "sz_w": sz_w}

        self._ins = [_In(n, sp, d) for n, sp, d in
                     zip(self.input_names, self.input_sparsity, defaults)]
        self._outs = [_Out(n, sp) for n, sp in zip(self.output_names, self.output_sparsity)]
        self.nz_in = tuple(x.nz for x in self._ins)
        self.nz_out = tuple(x.nz for x in self._outs)
        self._loaders = tuple(x.load for x in self._ins)
        self._getters = tuple(x.new for x in self._outs)
        self._writers = tuple(x.write for x in self._outs)
        self._iw = np.zeros(max(sz_iw, 1), dtype=np.int64 if lib.int_size == 8 else np.int32)
        self._w = np.zeros(max(sz_w, 1), dtype=np.float64)
        # arg/res carry extra slots beyond n_in/n_out that the generated code uses as scratch.
        self._arg = (ctypes.c_void_p * max(sz_arg, self.n_in, 1))()
        self._res = (ctypes.c_void_p * max(sz_res, self.n_out, 1))()
        for i, x in enumerate(self._ins):
            self._arg[i] = x.buf.ctypes.data
        for i, x in enumerate(self._outs):
            self._res[i] = x.buf.ctypes.data
        self._res_ptr = [self._res[i] for i in range(self.n_out)]

        # Memory: the generated `checkout` allocates/initialises memory itself (it calls
        # alloc_mem/init_mem); only without `checkout` do we call alloc_mem/init_mem.
        if incref is not None:
            incref()
        if checkout is not None:
            mem = int(checkout())
            if mem < 0:
                if decref is not None:
                    decref()
                raise HarnessError(f"{name}_checkout failed ({mem})")
            free = None
        elif alloc_mem is not None:
            mem = int(alloc_mem())
            if mem < 0 or (init_mem is not None and init_mem(mem)):
                if free_mem is not None and mem >= 0:
                    free_mem(mem)
                if decref is not None:
                    decref()
                raise HarnessError(f"{name}: alloc_mem/init_mem failed")
            free = free_mem
        else:
            mem, free = 0, None
        self.mem = mem
        self._finalizer = weakref.finalize(self, _cleanup, release if checkout else None,
                                           free, decref, mem)
        self.closed = False

        # A private function object (CDLL[...] is not cached) without argtypes, called with
        # prebuilt ctypes arguments: the cheapest ctypes call (~0.5 us less than converting).
        fn = lib.cdll[name]
        fn.restype, fn.argtypes = ctypes.c_int, None
        self._raw = functools.partial(fn, self._arg, self._res,
                                      ctypes.c_void_p(self._iw.ctypes.data),
                                      ctypes.c_void_p(self._w.ctypes.data), ctypes.c_int(mem))
        self._keep = (library,)   # the library must outlive this object

    # ---- introspection ------------------------------------------------------------------
    @property
    def input_shapes(self) -> tuple[tuple[int, ...], ...]:
        """Canonical dense input shapes ((nrow,) for column vectors)."""
        return tuple(sp.dense_shape for sp in self.input_sparsity)

    @property
    def output_shapes(self) -> tuple[tuple[int, ...], ...]:
        """Dense output shapes as returned ((nrow,) for column vectors)."""
        return tuple(sp.dense_shape for sp in self.output_sparsity)

    def __repr__(self) -> str:
        ins = ", ".join(f"{n}{list(s)}" for n, s in zip(self.input_names, self.input_shapes))
        outs = ", ".join(f"{n}{list(s)}" for n, s in zip(self.output_names, self.output_shapes))
        return f"CFunction {self.name}:({ins})->({outs})"

    # ---- calls --------------------------------------------------------------------------
    def _check_open(self):
        if self.closed:
            raise HarnessError(f"CFunction {self.name!r} is closed")

    def load_inputs(self, inputs: Sequence) -> None:
        """Scatter dense inputs into the nonzero buffers (`nz_in`)."""
        if len(inputs) != self.n_in:
            raise CallError(f"{self.name}: expected {self.n_in} inputs "
                            f"({', '.join(self.input_names)}), got {len(inputs)}")
        for load, v in zip(self._loaders, inputs):
            load(v)

    def call_raw(self) -> None:
        """Evaluate on the current `nz_in` buffers into `nz_out` (no marshalling)."""
        flag = self._raw()
        if flag:
            raise CallError(f"{self.name} returned error flag {flag}")

    def __call__(self, *inputs) -> tuple[np.ndarray, ...]:
        if self.closed:
            self._check_open()
        if len(inputs) != self.n_in:
            self.load_inputs(inputs)        # raises the count error
        for load, v in zip(self._loaders, inputs):
            load(v)
        flag = self._raw()
        if flag:
            raise CallError(f"{self.name} returned error flag {flag}")
        return tuple([g() for g in self._getters])

    def call_into(self, inputs: Sequence, outputs: Sequence) -> None:
        """Evaluate, writing dense results into the preallocated float64 arrays `outputs`
        (shape as in `output_shapes`, or (nrow, ncol)); a `None` output is not computed."""
        if self.closed:
            self._check_open()
        if len(outputs) != self.n_out:
            raise CallError(f"{self.name}: expected {self.n_out} outputs, got {len(outputs)}")
        if len(inputs) != self.n_in:
            self.load_inputs(inputs)        # raises the count error
        for load, v in zip(self._loaders, inputs):
            load(v)
        res, skipped = self._res, None
        for i, arr in enumerate(outputs):
            if arr is None:
                res[i] = None
                skipped = [i] if skipped is None else skipped + [i]
        try:
            flag = self._raw()
        finally:
            if skipped is not None:
                for i in skipped:
                    res[i] = self._res_ptr[i]
        if flag:
            raise CallError(f"{self.name} returned error flag {flag}")
        for write, arr in zip(self._writers, outputs):
            if arr is not None:
                write(arr)

    # ---- lifetime -----------------------------------------------------------------------
    def close(self) -> None:
        """Release the function's memory (`release`/`free_mem`, `decref`). Idempotent."""
        if not self.closed:
            self.closed = True
            self._finalizer()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --------------------------------------------------------------------------------------------
# Harness
# --------------------------------------------------------------------------------------------

class Harness:
    """Compiled-and-loaded generated code: `Harness.from_sources(files)["f"](x, ...)`."""

    def __init__(self, library: Library):
        self.library = library

    @classmethod
    def from_sources(cls, c_files: Sequence[Path | str], **compile_kwargs) -> "Harness":
        """Compile (cached, see `compile_library`) and load; kwargs go to `compile_library`."""
        path = compile_library(c_files, **compile_kwargs)
        return cls(load_library(path, sources=c_files))

    @classmethod
    def from_library(cls, path: Path | str) -> "Harness":
        return cls(load_library(path))

    @property
    def path(self) -> Path:
        return self.library.path

    def __getitem__(self, name: str) -> CFunction:
        if name not in self.library:
            raise KeyError(name)
        return self.library.function(name)

    def __contains__(self, name: str) -> bool:
        return name in self.library

    def names(self) -> list[str]:
        return self.library.names()

    def __repr__(self) -> str:
        return f"Harness({str(self.library.path)!r})"
