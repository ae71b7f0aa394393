"""The wheel works outside the repository: built without warnings, installed into a fresh venv
in a temporary directory, `vdcgen simulate <spec> --scenario impedance-2` runs from elsewhere with
the scenarios it ships as package data (the fault set faults/ too), `vdcgen sweep`'s shipped
studies are found by name, `vdcgen list` shows every file of specs/ and a shipped spec's name is
a SPEC (`vdcgen validate hydraulic_2dof`); the emitter's templates are in it (simulate renders them)."""
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(args, cwd, timeout=900):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    r = subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    return r


def test_wheel_installs_and_simulates_outside_the_checkout(tmp_path):
    dist = tmp_path / "dist"
    r = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", dist, ROOT], tmp_path)
    # the build's own warnings (pip's notes on this machine's index configuration are not the build's)
    build = [ln for ln in (r.stdout + r.stderr).splitlines() if "Location '" not in ln]
    assert not [ln for ln in build if "warning" in ln.lower()], "\n".join(build)
    wheel = next(dist.glob("vdcgen-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "vdcgen/_specs/scenarios/impedance-2.yaml" in names and "vdcgen/_specs/hydraulic_2dof.yaml" in names
    assert {"vdcgen/_specs/sweeps/stiffness-filter.yaml", "vdcgen/_specs/sweeps/robustness.yaml"} <= set(names)
    faults = {f"vdcgen/_specs/scenarios/faults/{p.name}" for p in (ROOT / "specs" / "scenarios" / "faults").glob("*.yaml")}
    assert len(faults) >= 16 and faults <= set(names), sorted(faults - set(names))   # issue 20's fault set
    templates = {f"vdcgen/emit/templates/{p.name}" for p in (ROOT / "vdcgen" / "emit" / "templates").glob("*.in")}
    assert len(templates) >= 19 and templates <= set(names), sorted(templates - set(names))   # vdcgen.emit.render's
    assert not [n for n in names if n.startswith("bench/") or n.startswith("tests/")]
    print(f"wheel {wheel.name}: {wheel.stat().st_size / 1024:.0f} KiB")
    venv = tmp_path / "venv"
    _run([getattr(sys, "_base_executable", sys.executable), "-m", "venv", venv], tmp_path)
    _run([venv / "bin" / "python", "-m", "pip", "install", "--quiet", wheel], tmp_path)
    work = tmp_path / "elsewhere"
    work.mkdir()
    spec = work / "rig.yaml"
    spec.write_text((ROOT / "specs" / "hydraulic_2dof.yaml").read_text())
    # `vdcgen list` and a spec by its name, from the installed package's folder
    shipped = json.loads(_run([venv / "bin" / "vdcgen", "list", "--json"], work).stdout)
    on_disk = sorted(str(p.relative_to(ROOT / "specs")) for p in (ROOT / "specs").rglob("*") if p.is_file())
    assert sorted(e["file"] for k in ("specs", "scenarios", "studies") for e in shipped[k]) == on_disk
    assert "site-packages" in shipped["folder"] and shipped["folder"].endswith("vdcgen/_specs")
    r = _run([venv / "bin" / "vdcgen", "validate", "hydraulic_2dof"], work)
    assert f"ok: {shipped['folder']}/hydraulic_2dof.yaml is valid" in r.stdout
    _run([venv / "bin" / "vdcgen", "simulate", spec, "--scenario", "impedance-2", "--out", "run"], work)
    summary = json.loads((work / "run" / "summary.json").read_text())
    assert summary["scenario"] == "impedance-2" and summary["finite"] and summary["controller_faults"] == 0
    # vdcgen sweep's shipped study by name, its scenarios by name: both from the installed package
    r = _run([venv / "bin" / "python", "-c", "from vdcgen.sweep.api import load_study; "
              "s = load_study('rig.yaml', 'stiffness-filter'); print(len(s.points), s.sweep.file)"], work)
    count, where = r.stdout.split()
    assert count == "90" and "site-packages" in where and where.endswith("_specs/sweeps/stiffness-filter.yaml")
    # a fault scenario by its set's name, from the installed package (simulate --scenario faults/...)
    r = _run([venv / "bin" / "python", "-c", "from vdcgen.sim.scenario import load_scenario; "
              "s = load_scenario('faults/dropout-pa-50', 'rig.yaml'); print(len(s.sensor_faults), s.file)"], work)
    count, where = r.stdout.split()
    assert count == "1" and "site-packages" in where and where.endswith("_specs/scenarios/faults/dropout-pa-50.yaml")
