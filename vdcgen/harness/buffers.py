"""Dense numpy arrays in and out of a CasADi function's nonzero buffers (scatter and gather).

Each input and output owns one buffer of its nonzeros in the library's `casadi_real` (float64,
or float32 for a float build: an input is rounded to it, an output returned as float64, exactly);
the loaders and writers are closures specialised for the pattern (dense vector, dense matrix,
sparse), with a fast path for float64 ndarrays of the canonical shape.
"""
from __future__ import annotations

import numpy as np

from .errors import CallError
from .sparsity import Sparsity

_ndarray = np.ndarray


class InputBuffer:
    """Scatter a dense input into its nonzero buffer. `load` is a closure specialised for the
    pattern (dense vector / dense matrix / sparse) with a fast path for float64 ndarrays of the
    canonical shape; anything else goes through `load_general` (conversion + shape check)."""

    __slots__ = ("name", "sp", "buf", "nz", "accepted", "view", "rows", "cols", "default",
                 "load")

    def __init__(self, name: str, sp: Sparsity, default: float, dtype=np.float64):
        self.name, self.sp, self.default = name, sp, default
        self.buf = np.zeros(max(sp.nnz, 1), dtype=dtype)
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


class OutputBuffer:
    """Gather a nonzero buffer into a dense output (structural zeros are zero). `new()`
    returns a fresh array; `write(out)` fills a preallocated one."""

    __slots__ = ("name", "sp", "buf", "nz", "shape", "view", "rows", "cols", "new", "write")

    def __init__(self, name: str, sp: Sparsity, dtype=np.float64):
        self.name, self.sp = name, sp
        self.buf = np.zeros(max(sp.nnz, 1), dtype=dtype)
        self.nz = nz = self.buf[: sp.nnz]
        self.shape = shape = sp.dense_shape
        n, m = sp.shape
        if sp.is_dense:
            self.view = nz if m == 1 else nz.reshape(m, n).T
            self.rows = self.cols = None
            # ndarray.copy() is C-ordered; a float32 buffer's values are float64 exactly
            self.new = self.view.copy if dtype == np.float64 else (lambda v=self.view: v.astype(np.float64))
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
