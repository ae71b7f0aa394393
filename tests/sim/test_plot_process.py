"""The figures drawn by the forked plotting process (vdcgen.sim.plot_process) are the bytes
vdcgen.sim.plots draws in this process; without the process (it died) they are drawn here."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from vdcgen.sim import plots
from vdcgen.sim.loop import run
from vdcgen.sim.plot_process import Plotter
from vdcgen.sim.scenario import load_scenario
from vdcgen.sim.summary import analyse

SPEC = Path(__file__).resolve().parents[2] / "specs" / "hydraulic_2dof.yaml"
NAMES = ("tracking.png", "joints.png", "hydraulics.png")


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    sc = dataclasses.replace(load_scenario("collision-1s"), duration=0.3)
    rec, info = run(SPEC, sc, tmp_path_factory.mktemp("gen"), lambda *_: None)
    sc = info.pop("scenario")
    before = dict(rec)                  # what the loop returned: analyse adds e, Gf, f_pred to rec
    return rec, analyse(rec, info, sc), sc, info, before


def _draw(tmp_path, name, finished, plotter=None):
    out = tmp_path / name
    out.mkdir()
    rec, s, sc, info, _ = finished
    files = (plotter.plot_run if plotter else plots.plot_run)(rec, s, sc, out, info)
    assert [f.name for f in files] == list(NAMES)
    return {n: (out / n).read_bytes() for n in NAMES}


def test_the_forked_process_draws_the_same_bytes(tmp_path, finished):
    here = _draw(tmp_path, "here", finished)
    plotter = Plotter()
    try:
        plotter.ready()
        assert plotter._proc is not None            # Linux: forked
        assert _draw(tmp_path, "forked", finished, plotter) == here
    finally:
        plotter.close()


def test_a_dead_plotting_process_means_drawing_here(tmp_path, finished):
    here = _draw(tmp_path, "here", finished)
    plotter = Plotter()
    try:
        plotter._proc.kill()
        plotter._proc.join()
        assert _draw(tmp_path, "fallback", finished, plotter) == here
    finally:
        plotter.close()


def test_started_before_the_summary_the_same_bytes(tmp_path, finished, monkeypatch):
    """As vdcgen simulate runs it: the run handed over before the analysis (joints.png and
    hydraulics.png drawn meanwhile), the summary after; drawn by the child, not here."""
    here = _draw(tmp_path, "here", finished)
    rec, s, sc, info, before = finished
    plotter = Plotter()
    try:
        plotter.ready()
        assert plotter._proc is not None
        out = tmp_path / "started"
        out.mkdir()
        plotter.start(before, out, info)
        monkeypatch.setattr(plots, "plot_run", lambda *a: pytest.fail("drawn here, not by the child"))
        files = plotter.plot_run(rec, s, sc, out, info)
    finally:
        plotter.close()
    assert [f.name for f in files] == list(NAMES)
    assert {n: (out / n).read_bytes() for n in NAMES} == here
