"""Fixtures: the module's cluster (stopped in the finaliser, also when a test fails) and study."""
from __future__ import annotations

from pathlib import Path

import pytest

from .helpers import GRID, PRESS, start_cluster


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = start_cluster(tmp_path_factory.mktemp("dask-logs"), 2)
    yield c
    c.stop()


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("study")
    (d / "press.yaml").write_text(PRESS)
    (d / "grid.yaml").write_text(GRID)
    return d / "grid.yaml"
