"""Errors that the CLI reports as one clear message, never a traceback."""
from __future__ import annotations


class VdcgenError(Exception):
    """Base class. `exit_code` is what the CLI returns."""

    exit_code = 1


class SpecError(VdcgenError):
    """Bad input: names the file, the key path (and line), what is wrong and what was expected."""

    exit_code = 2

    def __init__(self, file: str | None, path: str, problem: str,
                 expected: str | None = None, line: int | None = None,
                 hint: str | None = None):
        self.file, self.path, self.problem = file, path, problem
        self.expected, self.line, self.hint = expected, line, hint
        super().__init__(self.format())

    def format(self) -> str:
        where = self.file or "<spec>"
        if self.line is not None:
            where += f":{self.line}"
        msg = f"{where}: {self.path or '<document>'}: {self.problem}"
        if self.expected:
            msg += f"; expected {self.expected}"
        if self.hint:
            msg += f" ({self.hint})"
        return msg


class InternalError(VdcgenError):
    exit_code = 1
