"""The progress bar of `vdcgen sweep`, on stderr: redrawn in place on a terminal; elsewhere (a
log, a pipe) a line at every tenth of the study, so that a log stays short."""
from __future__ import annotations

import sys
import time

WIDTH = 30


class Bar:
    def __init__(self, total: int, done: int = 0, stream=None):
        self.total, self.done, self.stream = total, done, stream or sys.stderr
        self.counts: dict[str, int] = {}
        self.t0, self.start_done = time.perf_counter(), done
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self._tenth = self._tenths()

    def _tenths(self) -> int:
        return 10 * self.done // max(self.total, 1)

    def advance(self, status: str) -> None:
        self.done += 1
        self.counts[status] = self.counts.get(status, 0) + 1
        if self.tty:
            self.stream.write("\r" + self.line())
            self.stream.flush()
        elif self._tenths() > self._tenth or self.done == self.total:
            self._tenth = self._tenths()
            print(self.line(), file=self.stream, flush=True)

    def line(self) -> str:
        filled = WIDTH * self.done // max(self.total, 1)
        el = time.perf_counter() - self.t0
        ran = self.done - self.start_done
        left = el / ran * (self.total - self.done) if ran else None
        counts = ", ".join(f"{n} {s}" for s, n in sorted(self.counts.items()) if s != "ok")
        return (f"sweep [{'#' * filled}{'.' * (WIDTH - filled)}] {self.done}/{self.total} points"
                + (f" ({counts})" if counts else "") + f", {_clock(el)} elapsed"
                + (f", ~{_clock(left)} left" if left is not None and self.done < self.total else ""))

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _clock(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
