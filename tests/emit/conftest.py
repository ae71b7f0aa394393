import shutil
from pathlib import Path

import pytest

from vdcgen.emit.writer import write_directory

from ..conftest import REFERENCE_SPECS


@pytest.fixture(scope="session")
def emitted(tmp_path_factory, models):
    """Fresh output of both reference specs: {name: (model, directory)}."""
    root = tmp_path_factory.mktemp("emit")
    out = {}
    for p in REFERENCE_SPECS:
        model = models[p.stem]
        d = root / model.name
        write_directory(model, d, progress=lambda *a: None)
        out[model.name] = (model, d)
    return out


def need_cc():
    if shutil.which("cc") is None and shutil.which("gcc") is None:
        pytest.skip("no C compiler")
