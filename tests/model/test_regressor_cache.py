"""The regressor kept in the user cache (rigid_body.regressor_function) is the one sympy derives:
the same CasADi algorithm (serialization, instruction count, printed expression) and the same
numbers at random points; a missing, corrupt or unwritable cache derives it again."""
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from vdcgen.dynamics import rigid_body as rb


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("VDCGEN_CACHE", str(tmp_path))
    rb.regressor_function.cache_clear()
    yield tmp_path
    rb.regressor_function.cache_clear()


def _kept(cache) -> ca.Function:
    rb.regressor_function()                         # derives it and keeps it
    path = rb.regressor_cache_path()
    assert path.is_file() and path.is_relative_to(cache / "regressor")
    rb.regressor_function.cache_clear()
    return rb.regressor_function()                  # read from the file


def _assert_same(f: ca.Function, g: ca.Function):
    assert f.name() == g.name() == "regressor"
    assert f.name_in() == g.name_in() and f.name_out() == g.name_out()
    assert [f.size_in(i) for i in range(f.n_in())] == [g.size_in(i) for i in range(g.n_in())]
    assert f.size_out(0) == g.size_out(0) == (6, 13)
    assert f.n_instructions() == g.n_instructions()
    assert f.serialize() == g.serialize()
    assert str(f(*f.sx_in())) == str(g(*g.sx_in()))
    rng = np.random.default_rng(15)
    for _ in range(20):
        args = [rng.normal(size=n) for n in (3, 6, 6, 3)]
        assert np.array_equal(np.array(f(*args)), np.array(g(*args)))


def test_kept_regressor_is_the_derived_one(cache):
    kept = _kept(cache)
    assert kept.serialize() == (cache / "regressor" / rb.regressor_cache_path().name).read_text()
    _assert_same(kept, rb.derive_regressor_function())


def test_corrupt_cache_derives_again(cache):
    _kept(cache)
    rb.regressor_cache_path().write_text("not a casadi function")
    rb.regressor_function.cache_clear()
    _assert_same(rb.regressor_function(), rb.derive_regressor_function())
    rb.regressor_function.cache_clear()
    _assert_same(rb.regressor_function(), rb.derive_regressor_function())   # and rewrote it


def test_unwritable_cache_derives(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("VDCGEN_CACHE", str(blocker))          # a file: no directory below it
    rb.regressor_function.cache_clear()
    try:
        _assert_same(rb.regressor_function(), rb.derive_regressor_function())
    finally:
        rb.regressor_function.cache_clear()


def test_key_follows_source_and_versions(cache, monkeypatch):
    path = rb.regressor_cache_path()
    monkeypatch.setattr(rb, "sympy_version", lambda: "0.0")
    assert rb.regressor_cache_path() != path
    monkeypatch.undo()
    monkeypatch.setenv("VDCGEN_CACHE", str(cache))
    monkeypatch.setattr(rb, "CACHE_SCHEME", "other")
    assert rb.regressor_cache_path() != path


def test_kept_regressor_does_not_import_sympy(cache):
    _kept(cache)
    code = ("import sys; from vdcgen.dynamics import rigid_body as rb; import vdcgen.sim.api; "
            "rb.regressor_function(); print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**__import__("os").environ, "VDCGEN_CACHE": str(cache)})
    assert out.stdout.strip() == "False"


# ---------------------------------------------------------------- verified before use (issue 20)
def test_the_kept_regressor_carries_its_content_hash(cache):
    import hashlib
    _kept(cache)
    path = rb.regressor_cache_path()
    record = path.with_name(path.name + ".sha256").read_text().strip()
    assert record == hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_replaced_regressor_is_discarded_derived_again_and_reported(cache, capsys):
    """The issue's finding: a valid but different regressor in the cache went into the C."""
    _kept(cache)
    path = rb.regressor_cache_path()
    x = ca.SX.sym("x", 3)
    other = ca.Function("regressor", [x, ca.SX.sym("V", 6), ca.SX.sym("dV", 6), ca.SX.sym("g", 3)],
                        [ca.SX.zeros(6, 13) + 2 * x[0]], ["omega", "V_r", "dV_r", "g"], ["Y"])
    path.write_text(other.serialize())                       # a function that loads, but is not Y_A
    rb.regressor_function.cache_clear()
    capsys.readouterr()
    got = rb.regressor_function()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"warning: cached regressor {path} does not match")
    _assert_same(got, rb.derive_regressor_function())
    rb.regressor_function.cache_clear()
    _assert_same(rb.regressor_function(), rb.derive_regressor_function())   # kept again, sound
    assert capsys.readouterr().err == ""


def test_a_symlinked_regressor_is_not_followed(cache, tmp_path, capsys):
    _kept(cache)
    path = rb.regressor_cache_path()
    mine = tmp_path / "mine.txt"
    mine.write_text("my file\n")
    path.unlink()
    path.symlink_to(mine)
    rb.regressor_function.cache_clear()
    _assert_same(rb.regressor_function(), rb.derive_regressor_function())
    assert "is a symlink" in capsys.readouterr().err
    assert mine.read_text() == "my file\n" and not path.is_symlink()
