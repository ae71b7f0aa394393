"""CasADi's compressed column storage, decoded from the compact form its generated code exports."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import HarnessError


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
