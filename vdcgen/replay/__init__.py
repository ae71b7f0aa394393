"""`vdcgen replay`: the generated step on a log's sensors and references (docs/identify.md, Replay)."""
from .api import replay_log  # noqa: F401
