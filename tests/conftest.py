import fcntl
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
REFERENCE_SPECS = [SPECS / "hydraulic_2dof.yaml", SPECS / "serial_6dof.yaml", SPECS / "crane_3dof.yaml",
                   SPECS / "panda.yaml", SPECS / "timber_crane_4dof.yaml"]


@pytest.fixture(scope="session")
def models():
    import vdcgen
    return {p.stem: vdcgen.load(p) for p in REFERENCE_SPECS}


def session_dir(tmp_path_factory, name: str) -> Path:
    """A directory of this test session that every pytest-xdist worker of it sees (the workers'
    temporary roots are siblings under the session's)."""
    base = tmp_path_factory.getbasetemp()
    d = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / name
    d.mkdir(exist_ok=True)
    return d


def made_once(path: Path, make) -> Path:
    """`path`, made by `make(tmp)` (then renamed into place) by the first worker of the session
    that asks; the others wait on an exclusive lock beside it and then take the same file."""
    with open(path.with_name(path.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not path.exists():
            tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
            make(tmp)
            os.replace(tmp, path)
    return path
