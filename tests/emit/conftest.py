import hashlib
import shutil
import subprocess
from pathlib import Path

import pytest

from vdcgen.emit.writer import write_directory

from ..conftest import REFERENCE_SPECS, made_once, session_dir
from vdcgen.emit.manifest import c_sources

# the generated C under AddressSanitizer and UndefinedBehaviorSanitizer, warnings as errors
SANITIZE = ("-std=c99", "-O1", "-g", "-fsanitize=address,undefined", "-fno-omit-frame-pointer",
            "-fno-sanitize-recover=all")
PEDANTIC = ("-Wall", "-Wextra", "-Werror", "-pedantic")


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


def cc() -> str:
    return shutil.which("cc") or shutil.which("gcc")


def need_cc():
    if shutil.which("cc") is None and shutil.which("gcc") is None:
        pytest.skip("no C compiler")


@pytest.fixture(scope="session")
def sanitized_object(tmp_path_factory):
    """sanitized_object(directory, name) → the C files of `directory` (its manifest's
    c_sources) compiled with SANITIZE and PEDANTIC into objects for a test's driver to link (with
    SANITIZE). Compiled once per session for the same bytes of each file and `<name>.h`: the
    sanitizer test and the fault contract of a spec (or of an unchanged variant of it) link the
    same objects."""
    root = session_dir(tmp_path_factory, "sanitized")

    def one(src: Path, header: Path) -> Path:
        key = hashlib.sha256(src.read_bytes() + b"\0" + header.read_bytes()).hexdigest()[:24]

        def make(tmp: Path) -> None:
            r = subprocess.run([cc(), *SANITIZE, *PEDANTIC, "-c", str(src), "-o", str(tmp)],
                               capture_output=True, text=True)
            assert r.returncode == 0, r.stderr
        return made_once(root / f"{src.stem}-{key}.o", make)

    def get(d: Path, name: str) -> list[Path]:
        return [one(src, d / f"{name}.h") for src in c_sources(d)]
    return get
