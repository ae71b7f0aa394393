"""Logs of a controller's sensors, references and commands (issue 26): the format of a spec's log
(`format`) and its CSV and .npz files (`io`). `vdcgen simulate --log-out` writes one; `vdcgen
replay` reads one (docs/identify.md)."""
from .format import Log, columns  # noqa: F401
from .io import check_log_path, read_log, write_log  # noqa: F401
