"""`vdcgen compile SPEC -o OUT` with its file-system steps slowed or cut, for the kill tests.

    python kill_helper.py SPEC OUT DELAY [--no-exchange] [--kill-at N]

Each mkdir, write_text and rmtree sleeps DELAY seconds before and after, each rename and exchange
3 DELAY, so that a SIGKILL at a random moment often lands inside the output swap. With
--kill-at N the process SIGKILLs itself just before its N-th such step (1-based). Prints "ready"
once everything compile needs is imported. --no-exchange forces the two-rename fallback of
vdcgen.output_paths.
"""
import functools
import os
import shutil
import signal
import sys
import time
from pathlib import Path

import vdcgen.emit.writer  # noqa: F401  (imported before "ready": the kills land in the work)
import vdcgen.output_paths as op
import vdcgen.spec  # noqa: F401
import vdcgen.controller.step  # noqa: F401
from vdcgen.cli import main

steps = 0


def slowed(fn, delay, kill_at):
    @functools.wraps(fn)
    def wrapper(*a, **k):
        global steps
        steps += 1
        if steps == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
        time.sleep(delay)
        out = fn(*a, **k)
        time.sleep(delay)
        return out
    return wrapper


def run(spec: str, out: str, delay: float, exchange: bool, kill_at: int | None) -> int:
    for mod, name in ((os, "mkdir"), (shutil, "rmtree"), (Path, "write_text")):
        setattr(mod, name, slowed(getattr(mod, name), delay, kill_at))
    for mod, name in ((os, "rename"), (os, "replace")):
        setattr(mod, name, slowed(getattr(mod, name), 3 * delay, kill_at))
    op._exchange = slowed(op._exchange if exchange else (lambda a, b: False), 3 * delay, kill_at)
    print("ready", flush=True)
    return main(["compile", spec, "-o", out])


if __name__ == "__main__":
    argv = sys.argv
    kill_at = int(argv[argv.index("--kill-at") + 1]) if "--kill-at" in argv else None
    sys.exit(run(argv[1], argv[2], float(argv[3]), "--no-exchange" not in argv, kill_at))
