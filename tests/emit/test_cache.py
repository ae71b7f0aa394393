"""vdcgen.emit.cache: a cached output is byte for byte the one derived, and keyed by its inputs."""
import dataclasses

import pytest

import hashlib

from vdcgen import caches
from vdcgen.emit import cache
from vdcgen.emit.config import EmitConfig
from vdcgen.emit.writer import write_directory
from vdcgen.model import Model
from vdcgen.spec import load_spec

from ..conftest import SPECS


def _files(d):
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def _quiet(*_):
    pass


def test_a_cached_output_is_the_derived_one(tmp_path):
    model = Model(load_spec(SPECS / "hydraulic_2dof.yaml"))
    store = tmp_path / "cache"
    derived = write_directory(model, tmp_path / "plain", progress=_quiet)
    first = write_directory(model, tmp_path / "first", progress=_quiet, cache_dir=store)
    again = write_directory(model, tmp_path / "again", progress=_quiet, cache_dir=store)
    assert "cached" not in derived and "cached" not in first and again["cached"] is True
    plain = _files(tmp_path / "plain")
    assert plain and _files(tmp_path / "first") == plain and _files(tmp_path / "again") == plain
    name = cache.key(model.spec, EmitConfig())
    assert sorted(p.name for p in store.iterdir()) == [name, name + ".sha256"]      # the entry and its hash


def test_an_edited_example_is_kept_as_without_the_cache(tmp_path):
    model = Model(load_spec(SPECS / "hydraulic_2dof.yaml"))
    store, warned = tmp_path / "cache", []
    write_directory(model, tmp_path / "a", progress=_quiet, cache_dir=store)
    write_directory(model, tmp_path / "b", progress=_quiet)
    for d in ("a", "b"):
        (tmp_path / d / "example_main.c").write_text("/* mine */\n")
    timings = write_directory(model, tmp_path / "a", progress=_quiet, cache_dir=store, warn=warned.append)
    write_directory(model, tmp_path / "b", progress=_quiet, warn=_quiet)
    assert "cached" not in timings and timings["kept"] == ["example_main.c"]
    assert any("kept" in w for w in warned)
    assert _files(tmp_path / "a") == _files(tmp_path / "b")
    assert (tmp_path / "a" / "example_main.c").read_text() == "/* mine */\n"


def test_the_key_follows_the_spec_the_config_and_not_the_path():
    spec = load_spec(SPECS / "hydraulic_2dof.yaml")
    k = cache.key(spec, EmitConfig())
    assert len(k) == 32
    assert cache.key(dataclasses.replace(spec, file="elsewhere.yaml"), EmitConfig()) == k
    assert cache.key(dataclasses.replace(spec, sample_time=0.002), EmitConfig()) != k
    assert cache.key(spec, EmitConfig(inline="never")) != k
    assert cache.key(dataclasses.replace(spec, source_sha256=""), EmitConfig()) is None


# ---------------------------------------------------------------- verified before use (issue 20)
def _entry_hash(d):
    """The entry's digest recomputed here: sha256 over the sorted (name, sha256 of the bytes)."""
    h = hashlib.sha256()
    for p in sorted(d.iterdir()):
        h.update(p.name.encode() + b"\0" + hashlib.sha256(p.read_bytes()).hexdigest().encode() + b"\0")
    return h.hexdigest()


def test_the_entry_carries_its_content_hash(tmp_path):
    model = Model(load_spec(SPECS / "hydraulic_2dof.yaml"))
    store = tmp_path / "cache"
    write_directory(model, tmp_path / "a", progress=_quiet, cache_dir=store)
    entry = store / cache.key(model.spec, EmitConfig())
    assert (store / (entry.name + ".sha256")).read_text().strip() == _entry_hash(entry)


@pytest.mark.parametrize("damage", ["gravity doubled", "truncated", "file missing", "record missing"])
def test_a_damaged_entry_is_discarded_derived_again_and_reported(tmp_path, capsys, damage):
    """The issue's finding: an edited cached <key>/*.c (gravity doubled) ran without a word."""
    model = Model(load_spec(SPECS / "hydraulic_2dof.yaml"))
    store = tmp_path / "cache"
    write_directory(model, tmp_path / "plain", progress=_quiet)
    write_directory(model, tmp_path / "first", progress=_quiet, cache_dir=store)
    entry = store / cache.key(model.spec, EmitConfig())
    c = entry / "hydraulic_2dof.c"
    if damage == "gravity doubled":
        text = c.read_text()
        assert "9.81" in text
        c.write_text(text.replace("9.81", "19.62"))
    elif damage == "truncated":
        c.write_bytes(c.read_bytes()[:1000])
    elif damage == "file missing":
        c.unlink()
    else:
        (store / (entry.name + ".sha256")).unlink()
    capsys.readouterr()
    again = write_directory(model, tmp_path / "again", progress=_quiet, cache_dir=store)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"warning: cached generated output {entry} ")
    assert "cached" not in again                                   # derived, not copied
    assert _files(tmp_path / "again") == _files(tmp_path / "plain")
    assert (store / (entry.name + ".sha256")).read_text().strip() == _entry_hash(entry)   # kept again, sound
    assert write_directory(model, tmp_path / "third", progress=_quiet, cache_dir=store)["cached"] is True
    assert capsys.readouterr().err == ""


def test_a_symlinked_entry_is_removed_not_its_target(tmp_path, capsys):
    model = Model(load_spec(SPECS / "hydraulic_2dof.yaml"))
    store, mine = tmp_path / "cache", tmp_path / "mine"
    write_directory(model, mine, progress=_quiet)
    before = _files(mine)
    store.mkdir()
    entry = store / cache.key(model.spec, EmitConfig())
    entry.symlink_to(mine, target_is_directory=True)
    caches.seal(entry, _entry_hash(mine))                  # even with a matching record
    assert "cached" not in write_directory(model, tmp_path / "out", progress=_quiet, cache_dir=store)
    assert "is a symlink" in capsys.readouterr().err
    assert _files(mine) == before and not entry.is_symlink() and entry.is_dir()
