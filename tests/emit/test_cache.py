"""vdcgen.emit.cache: a cached output is byte for byte the one derived, and keyed by its inputs."""
import dataclasses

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
    assert [p.name for p in store.iterdir()] == [cache.key(model.spec, EmitConfig())]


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
