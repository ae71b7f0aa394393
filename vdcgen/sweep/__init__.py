"""Design studies: `vdcgen sweep` runs a grid or a random sample of scenario variants on
dask.distributed, locally or on a cluster (docs/sweep.md).

    spec       the sweep file: base scenarios, `grid`, `samples` and `random`, metrics
    points     the study's points, each a scenario file with a stable id; checked before anything runs
    run        one point on a worker: the simulation and the closed-loop analysis → a result
    cluster    a LocalCluster or an existing scheduler, its workers checked; tasks and retries
    results    the journal (resume), results.csv, sweep.json, the points' scenario files
    plots, report, progress   figures, headline figures and tables, the progress bar
    api        `sweep`: all of the above in order
"""


def __getattr__(name):
    """`sweep` imports dask and the simulator on first use; a bad sweep file is reported first."""
    if name == "sweep":
        from .api import sweep
        return sweep
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["sweep"]
