"""Call CasADi-generated C functions from Python through ctypes: the callable `CFunction`.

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
its nonzero buffers (vdcgen.harness.buffers), work vectors and `arg`/`res` pointer arrays, so a
call only copies the inputs in, makes one foreign call and copies the outputs out.

Thread safety: a `CFunction` is NOT thread-safe (its buffers are shared by every call); the
generated code itself is reentrant, so use one `CFunction` per thread (`CFunction(lib, name)`
builds a fresh one; `Library.function` returns a shared, cached one).
"""
from __future__ import annotations

import ctypes
import functools
import weakref
from types import SimpleNamespace
from typing import Sequence

import numpy as np

from .buffers import InputBuffer, OutputBuffer
from .errors import CallError, HarnessError
from .library import REQUIRED, Library
from .sparsity import Sparsity


def _cleanup(release, free_mem, decref, mem):
    if release is not None:
        release(mem)
    elif free_mem is not None:
        free_mem(mem)
    if decref is not None:
        decref()


def _symbols(lib: Library, name: str) -> SimpleNamespace:
    """The function's exported symbols with their ctypes signatures; None where one is absent."""
    missing = [name + s for s in REQUIRED if not lib.has_symbol(name + s)]
    if missing:
        raise HarnessError(f"{lib.path.name}: no CasADi function {name!r} "
                           f"(missing symbol(s) {', '.join(missing)})")
    I, P = lib.c_int_t, ctypes.POINTER

    def sym(suffix, restype, argtypes):
        if not lib.has_symbol(name + suffix):
            return None
        fn = lib.symbol(name + suffix)
        fn.restype, fn.argtypes = restype, argtypes
        return fn

    return SimpleNamespace(
        n_in=sym("_n_in", I, []), n_out=sym("_n_out", I, []),
        sparsity_in=sym("_sparsity_in", P(I), [I]), sparsity_out=sym("_sparsity_out", P(I), [I]),
        work=sym("_work", ctypes.c_int, [P(I)] * 4),
        name_in=sym("_name_in", ctypes.c_char_p, [I]), name_out=sym("_name_out", ctypes.c_char_p, [I]),
        default_in=sym("_default_in", {8: ctypes.c_double, 4: ctypes.c_float}[lib.real_size], [I]),
        incref=sym("_incref", None, []), decref=sym("_decref", None, []),
        checkout=sym("_checkout", ctypes.c_int, []), release=sym("_release", None, [ctypes.c_int]),
        alloc_mem=sym("_alloc_mem", ctypes.c_int, []), init_mem=sym("_init_mem", ctypes.c_int, [ctypes.c_int]),
        free_mem=sym("_free_mem", None, [ctypes.c_int]))


def _sparsity(f, i: int, name: str, what: str) -> Sparsity:
    p = f(i)
    if not p:
        raise HarnessError(f"{name}_sparsity_{what}({i}) returned NULL")
    return Sparsity.from_compact(p)


def _io_name(f, i: int, prefix: str) -> str:
    if f is not None:
        s = f(i)
        if s:
            return s.decode()
    return f"{prefix}{i}"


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
        sym = _symbols(library, name)
        self._read_signature(sym)
        self._allocate(sym)
        self._checkout(sym)
        self.closed = False

        # A private function object (CDLL[...] is not cached) without argtypes, called with
        # prebuilt ctypes arguments: the cheapest ctypes call (~0.5 us less than converting).
        fn = library.cdll[name]
        fn.restype, fn.argtypes = ctypes.c_int, None
        self._raw = functools.partial(fn, self._arg, self._res,
                                      ctypes.c_void_p(self._iw.ctypes.data),
                                      ctypes.c_void_p(self._w.ctypes.data), ctypes.c_int(self.mem))
        self._keep = (library,)   # the library must outlive this object

    def _read_signature(self, sym: SimpleNamespace) -> None:
        """Counts, sparsities, names and defaults of the inputs and outputs; the work sizes."""
        name = self.name
        self.n_in, self.n_out = int(sym.n_in()), int(sym.n_out())
        self.input_sparsity = tuple(_sparsity(sym.sparsity_in, i, name, "in") for i in range(self.n_in))
        self.output_sparsity = tuple(_sparsity(sym.sparsity_out, i, name, "out") for i in range(self.n_out))
        self.input_names = tuple(_io_name(sym.name_in, i, "i") for i in range(self.n_in))
        self.output_names = tuple(_io_name(sym.name_out, i, "o") for i in range(self.n_out))
        self._defaults = [float(sym.default_in(i)) if sym.default_in is not None else 0.0
                          for i in range(self.n_in)]
        sz = [self.library.c_int_t(0) for _ in range(4)]
        flag = sym.work(*(ctypes.byref(s) for s in sz))
        if flag:
            raise HarnessError(f"{name}_work returned {flag}")
        sz_arg, sz_res, sz_iw, sz_w = (int(s.value) for s in sz)
        self.work_sizes = {"sz_arg": sz_arg, "sz_res": sz_res, "sz_iw": sz_iw, "sz_w": sz_w}

    def _allocate(self, sym: SimpleNamespace) -> None:
        """The nonzero buffers, work vectors and the arg/res pointer arrays, once."""
        ws = self.work_sizes
        real = self.library.real_dtype
        self._ins = [InputBuffer(n, sp, d, real) for n, sp, d in
                     zip(self.input_names, self.input_sparsity, self._defaults)]
        self._outs = [OutputBuffer(n, sp, real) for n, sp in zip(self.output_names, self.output_sparsity)]
        self.nz_in = tuple(x.nz for x in self._ins)
        self.nz_out = tuple(x.nz for x in self._outs)
        self._loaders = tuple(x.load for x in self._ins)
        self._getters = tuple(x.new for x in self._outs)
        self._writers = tuple(x.write for x in self._outs)
        self._iw = np.zeros(max(ws["sz_iw"], 1), dtype=np.int64 if self.library.int_size == 8 else np.int32)
        self._w = np.zeros(max(ws["sz_w"], 1), dtype=real)
        # arg/res carry extra slots beyond n_in/n_out that the generated code uses as scratch.
        self._arg = (ctypes.c_void_p * max(ws["sz_arg"], self.n_in, 1))()
        self._res = (ctypes.c_void_p * max(ws["sz_res"], self.n_out, 1))()
        for i, x in enumerate(self._ins):
            self._arg[i] = x.buf.ctypes.data
        for i, x in enumerate(self._outs):
            self._res[i] = x.buf.ctypes.data
        self._res_ptr = [self._res[i] for i in range(self.n_out)]

    def _checkout(self, sym: SimpleNamespace) -> None:
        """Memory: the generated `checkout` allocates/initialises memory itself (it calls
        alloc_mem/init_mem); only without `checkout` do we call alloc_mem/init_mem."""
        name, decref = self.name, sym.decref
        if sym.incref is not None:
            sym.incref()
        if sym.checkout is not None:
            mem = int(sym.checkout())
            if mem < 0:
                if decref is not None:
                    decref()
                raise HarnessError(f"{name}_checkout failed ({mem})")
            free = None
        elif sym.alloc_mem is not None:
            mem = int(sym.alloc_mem())
            if mem < 0 or (sym.init_mem is not None and sym.init_mem(mem)):
                if sym.free_mem is not None and mem >= 0:
                    sym.free_mem(mem)
                if decref is not None:
                    decref()
                raise HarnessError(f"{name}: alloc_mem/init_mem failed")
            free = sym.free_mem
        else:
            mem, free = 0, None
        self.mem = mem
        self._finalizer = weakref.finalize(self, _cleanup, sym.release if sym.checkout else None,
                                           free, decref, mem)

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

    @property
    def c_call(self) -> tuple[int, int, int, int, int, int]:
        """(the function's address, arg, res, iw, w, mem): what C code needs to call it on these
        buffers itself, `f(arg, res, iw, w, mem)` (vdcgen.sim.compiled_loop); valid while this
        object is open."""
        self._check_open()
        fn = self.library.cdll[self.name]
        return (ctypes.cast(fn, ctypes.c_void_p).value, ctypes.addressof(self._arg), ctypes.addressof(self._res),
                int(self._iw.ctypes.data), int(self._w.ctypes.data), int(self.mem))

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
