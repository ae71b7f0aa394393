"""The harness's errors: a library or call that is not what CasADi generates, or a bad call."""
from __future__ import annotations

from ..errors import VdcgenError


class HarnessError(VdcgenError):
    """A library or function does not look like CasADi-generated code, or a call is wrong."""

    exit_code = 1


class CallError(HarnessError, ValueError):
    """Bad arguments to a CFunction call (count or shape), or a nonzero return flag."""
