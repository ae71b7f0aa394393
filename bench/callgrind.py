"""Instructions per call of an emitted function, counted by valgrind's callgrind."""
from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path


def valgrind_available() -> bool:
    return shutil.which("valgrind") is not None


def instruction_count(c_files, function: str, inputs, n_calls: int = 10, cache_dir=None,
                      timeout: float = 600) -> float | None:
    """Instructions per call of `function`, by callgrind on vdcgen's C timing driver.

    The driver (vdcgen.harness.run_c_loop's executable) runs under
    `valgrind --tool=callgrind --toggle-collect=<function>`, which counts only inside the
    function (and what it calls). It runs twice, with 2 and 2 + n_calls calls, and the difference
    of the two totals is divided by n_calls, so one-time costs (lazy symbol binding of sin and
    cos on the first call, cold paths) drop out. Returns None without valgrind.
    """
    if not valgrind_available():
        return None
    from vdcgen.harness import run_c_loop
    res = run_c_loop(c_files, function, inputs, 1, repeats=1, warmup=0, cache_dir=cache_dir)

    def total(calls: int) -> float:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "callgrind.out"
            cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                   f"--toggle-collect={function}", str(res.executable), str(calls), "1", "0"]
            proc = subprocess.run(cmd, input=res.stdin, capture_output=True, timeout=timeout)
            if proc.returncode != 0:
                raise RuntimeError(f"callgrind failed: {proc.stderr.decode(errors='replace')[-500:]}")
            for line in out.read_text().splitlines():
                if line.startswith("summary:") or line.startswith("totals:"):
                    return float(line.split()[1])
        raise RuntimeError("callgrind output has no summary line")
    return (total(2 + n_calls) - total(2)) / n_calls
