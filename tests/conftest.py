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
