"""`python -m bench.sweep`: how fast `vdcgen sweep` runs points, locally (docs/sweep.md, Benchmark).

The study: impedance-2 (10 s simulated, the closed-loop analysis on) at N contact stiffnesses,
one controller. Measured, after a warm-up that fills the on-disk caches (compiled controller and
plants):

    plain       the same points in this process, one after another (vdcgen.sweep.run.run_point,
                no dask): the time a point costs by itself; the loop alone (summary wall_s)
    plain × 2   two such processes at once: what this machine gives two busy processes
    1, 2        `vdcgen.sweep.api.sweep` with a LocalCluster of 1 and 2 workers: the wall time,
                the start-up (study checked, cluster started) and the steady rate (after each
                worker's first point, which carries its imports and builds)
    scheduler   no-op tasks through a 2-worker LocalCluster: dask's own cost per task

Each is run `--repeat` times, interleaved, and the best kept (the machine may be shared). Writes
bench/sweep.json; prints the table docs/sweep.md quotes.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "hydraulic_2dof.yaml"


def study_file(d: Path, n: int) -> Path:
    ks = ", ".join(f"{k:.6g}" for k in np.logspace(4, 6, n))
    f = d / "bench-sweep.yaml"
    f.write_text(f"scenario: impedance-2\ngrid:\n  contact.k: [{ks}]\nmetrics: [max_force_deviation_N]\n")
    return f


def plain(sweep_file: Path) -> dict:
    from vdcgen.sweep.api import load_study, tasks
    from vdcgen.sweep.run import run_point
    study = load_study(SPEC, sweep_file)
    times, loops = [], []
    for task in tasks(study, study.points):
        t0 = time.perf_counter()
        r = run_point(task)
        times.append(time.perf_counter() - t0)
        loops.append(r["summary"]["wall_s"])
    return {"per_point_s": float(np.median(times[1:])), "first_point_s": times[0],
            "loop_s": float(np.median(loops)), "points": len(times)}


def plain_concurrent(sweep_file: Path, processes: int) -> dict:
    """`plain` in `processes` processes at once, no dask: what this machine gives two busy processes."""
    cmd = [sys.executable, "-m", "bench.sweep", "--plain-only", str(sweep_file)]
    procs = [subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, text=True) for _ in range(processes)]
    each = [json.loads(p.communicate()[0]) for p in procs]
    rate = sum(1 / e["per_point_s"] for e in each)
    return {"processes": processes, "per_point_s": [e["per_point_s"] for e in each], "points_per_s": rate}


def timed_sweep(sweep_file: Path, workers: int, out: Path) -> dict:
    """The sweep with `workers` local workers, the time of each result recorded."""
    from vdcgen.sweep import api, cluster
    stamps, execute = {}, cluster.execute

    def recording(client, tasks):
        stamps["submit"] = time.perf_counter()
        for item in execute(client, tasks):
            stamps.setdefault("results", []).append(time.perf_counter())
            yield item
    cluster.execute = recording
    try:
        t0 = time.perf_counter()
        with contextlib.redirect_stderr(io.StringIO()):          # the progress bar
            res = api.sweep(SPEC, sweep_file, out, workers=workers, progress=lambda *a: None)
        wall = time.perf_counter() - t0
    finally:
        cluster.execute = execute
    done = stamps["results"]
    steady = (len(done) - workers) / (done[-1] - done[workers - 1])
    task = float(np.median([r["point_s"] for r in res.rows]))       # run_point's own time, on the worker
    return {"workers": workers, "points": len(res.rows), "wall_s": wall, "startup_s": stamps["submit"] - t0,
            "task_s": task, "overhead_per_point_s": workers / steady - task,
            "first_result_s": done[0] - stamps["submit"], "finish_s": t0 + wall - done[-1],
            "points_per_s": len(res.rows) / wall, "steady_points_per_s": steady}


def scheduler_cost(n: int = 2000) -> dict:
    from distributed import Client, LocalCluster, wait
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None, host="127.0.0.1") as lc, \
            Client(lc) as c:
        wait(c.map(abs, range(50)))
        t0 = time.perf_counter()
        wait(c.map(abs, range(n), key=[f"noop-{i}" for i in range(n)]))
        dt = time.perf_counter() - t0
    return {"tasks": n, "tasks_per_s": n / dt, "per_task_ms": 1e3 * dt / n}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=24)
    ap.add_argument("--repeat", type=int, default=2, help="runs of each measurement, interleaved; the best is kept")
    ap.add_argument("--json", default=str(ROOT / "bench" / "sweep.json"))
    ap.add_argument("--plain-only", metavar="SWEEP", help=argparse.SUPPRESS)   # one process of plain_concurrent
    args = ap.parse_args(argv)
    if args.plain_only:
        plain(Path(args.plain_only))
        print(json.dumps(plain(Path(args.plain_only))))
        return 0
    with tempfile.TemporaryDirectory(prefix="vdcgen-bench-sweep-") as tmp:
        tmp = Path(tmp)
        f = study_file(tmp, args.points)
        plain(f)                                   # warm-up: the on-disk caches, this process's imports
        from vdcgen.sweep.api import load_study
        t0 = time.perf_counter()
        load_study(SPEC, f)
        check_s = (time.perf_counter() - t0) / args.points
        runs = []
        for i in range(args.repeat):               # interleaved, the best of each kept: a busy machine
            runs.append({"plain": plain(f), "plain_2": plain_concurrent(f, 2),
                         "local": [timed_sweep(f, w, tmp / f"out-{i}-{w}") for w in (1, 2)]})
        res = {"plain": min((r["plain"] for r in runs), key=lambda p: p["per_point_s"]),
               "plain_2": max((r["plain_2"] for r in runs), key=lambda p: p["points_per_s"]),
               "local": [max((r["local"][j] for r in runs), key=lambda s: s["points_per_s"]) for j in (0, 1)],
               "check_per_point_s": check_s, "repeats": args.repeat, "scheduler": scheduler_cost(),
               "cores": os.cpu_count(), "load_average": os.getloadavg()}
    one, two = res["local"]
    res["scaling_efficiency"] = two["points_per_s"] / (2 * one["points_per_s"])
    res["steady_scaling_efficiency"] = two["steady_points_per_s"] / (2 * one["steady_points_per_s"])
    res["overhead_per_point_s"] = 1 / one["steady_points_per_s"] - res["plain"]["per_point_s"]     # against the plain loop
    res["machine_scaling_efficiency"] = res["plain_2"]["points_per_s"] * res["plain"]["per_point_s"] / 2
    Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
    print(table(res))
    return 0


def table(r: dict) -> str:
    p, one = r["plain"], r["local"][0]
    lines = [f"plain loop: {p['per_point_s']:.3f} s per point ({p['loop_s']:.3f} s of it the closed loop), "
             f"{1 / p['per_point_s']:.2f} points/s; checking a point before the run: {1e3 * r['check_per_point_s']:.1f} ms",
             "| workers | points | wall [s] | start-up [s] | first result [s] | points/s | steady points/s |",
             "|---|---|---|---|---|---|---|"]
    for s in r["local"]:
        lines.append(f"| {s['workers']} | {s['points']} | {s['wall_s']:.1f} | {s['startup_s']:.1f} | "
                     f"{s['first_result_s']:.1f} | {s['points_per_s']:.2f} | {s['steady_points_per_s']:.2f} |")
    lines += [f"scaling efficiency 1 → 2 workers: {r['scaling_efficiency']:.2f} end to end, "
              f"{r['steady_scaling_efficiency']:.2f} steady; the machine itself (two plain loops at once, no dask): "
              f"{r['machine_scaling_efficiency']:.2f}",
              f"overhead per point (1 worker, steady): {1e3 * r['overhead_per_point_s']:.0f} ms against the plain loop, "
              f"{1e3 * one['overhead_per_point_s']:.0f} ms against the task's own time on the worker "
              f"({one['task_s']:.3f} s)",
              f"dask alone: {r['scheduler']['tasks_per_s']:.0f} no-op tasks/s ({r['scheduler']['per_task_ms']:.2f} ms "
              f"per task), load average {r['load_average'][0]:.1f} on {r['cores']} cores"]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
