"""Where the points run: dask.distributed (docs/sweep.md, Cluster).

Default: a LocalCluster on 127.0.0.1 with one single-threaded worker process per core (or
`--workers N`), started and stopped by the command. `--scheduler tcp://HOST:PORT`: an existing
cluster. Before any point is sent, every worker must answer with the same vdcgen as this process
(version and source hash, vdcgen.sweep.identity) and import the modules a point runs; otherwise,
or when the scheduler cannot be reached or no worker joins, the command exits 2 with one line.

`execute` submits one task per point and yields (task, result) as they finish. A worker that dies
has its running points rescheduled on the others by the scheduler (dask's
`distributed.scheduler.allowed-failures`, 3 deaths per point); a point that still cannot finish
(KilledWorker) or whose result is lost comes back as status "lost", never as an exception.
"""
from __future__ import annotations

import functools
import logging
import os
import re
import secrets
from contextlib import contextmanager
from dataclasses import dataclass

from ..errors import VdcgenError
from .identity import describe, identity

CONNECT_TIMEOUT = 10.0        # s to reach the scheduler
WORKER_TIMEOUT = 30.0         # s for the workers asked for to join
RETRIES = 2                   # of a task that raised (run_point returns a point's own failure)
PROBE = "__import__('vdcgen.sweep.identity', fromlist=['identity']).identity(check_imports=True)"
_ADDRESS = re.compile(r"(tcp|tls)://[^\s/:]+:\d{1,5}")


class ClusterError(VdcgenError):
    """The cluster cannot run this sweep: unreachable, no workers, or other code on the workers."""
    exit_code = 2


@dataclass
class ClusterInfo:
    scheduler: str                # "local" or the address given
    address: str                  # the scheduler's address
    workers: int                  # at the start
    identity: dict                # of this process (and so of every worker)


def check_address(address: str) -> str:
    if not _ADDRESS.fullmatch(address or ""):
        raise ClusterError(f"--scheduler: {address!r} is not a scheduler address; expected tcp://HOST:PORT "
                           "(what `dask scheduler` prints)")
    return address


@contextmanager
def connect(scheduler: str | None = None, workers: int | None = None):
    """(Client, ClusterInfo): a local cluster, or the existing one at `scheduler`, checked."""
    from distributed import Client, LocalCluster
    mine = identity(check_imports=True)
    if scheduler is None:
        n = workers or os.cpu_count() or 1
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None, silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
            yield client, ClusterInfo("local", cluster.scheduler_address, n, mine)
        return
    check_address(scheduler)
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as err:
        raise ClusterError(f"--scheduler: cannot connect to {scheduler} ({type(err).__name__}: {err}); "
                           "expected a running `dask scheduler`") from None
    try:
        n = check_workers(client, scheduler, workers or 1, mine)
        yield client, ClusterInfo(scheduler, scheduler, n, mine)
    finally:
        client.close()


def check_workers(client, scheduler: str, wanted: int, mine: dict) -> int:
    """Wait for `wanted` workers; each must run this vdcgen. → the number of workers."""
    try:
        client.wait_for_workers(wanted, timeout=WORKER_TIMEOUT)
    except (TimeoutError, OSError):
        have = len(client.scheduler_info(n_workers=-1)["workers"])
        raise ClusterError(f"--scheduler: {scheduler} has {have} worker(s) after {WORKER_TIMEOUT:g} s, "
                           f"{wanted} wanted; expected `dask worker {scheduler}` running") from None
    answers = client.run(functools.partial(eval, PROBE), on_error="return")
    for worker, ident in sorted(answers.items()):
        if isinstance(ident, BaseException):
            raise ClusterError(f"worker {worker} cannot run vdcgen's points ({type(ident).__name__}: "
                               f"{' '.join(str(ident).split())}); expected {describe(mine)} importable there")
        if (ident["version"], ident["sources_sha256"]) != (mine["version"], mine["sources_sha256"]):
            raise ClusterError(f"worker {worker} runs {describe(ident)}; this command is {describe(mine)}; "
                               "expected the same vdcgen on every worker")
    return len(answers)


def execute(client, tasks):
    """Yield (task, result) for every task as it finishes (any order)."""
    from distributed import as_completed
    from .run import run_point
    token = secrets.token_hex(4)
    futures = {client.submit(run_point, t, key=f"vdcgen-point-{t.id}-{token}", pure=False, retries=RETRIES): t
               for t in tasks}
    for future in as_completed(futures):
        task = futures.pop(future)
        try:
            result = future.result()
        except Exception as err:        # KilledWorker, a lost result, a task the worker could not load
            result = {"id": task.id, "status": "lost", "error": f"{type(err).__name__}: {' '.join(str(err).split())}"}
        future.release()
        yield task, result
