"""The FMU of the controller step (vdcgen export-fmu): FMI 2.0 co-simulation, validated by fmpy,
and driven by fmpy with the inputs a vdcgen simulation fed its compiled controller, it reproduces
the commands that controller computed."""
import dataclasses

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy", reason="fmpy is a test dependency (pip install fmpy)")

from vdcgen.cli import main                      # noqa: E402
from vdcgen.emit.fmu import export_fmu           # noqa: E402
from vdcgen.sim.scenario import load_scenario    # noqa: E402

from ..conftest import SPECS                     # noqa: E402

INPUTS = ("chi_d", "dchi_d", "ddchi_d", "f_d", "q", "dq", "pa", "pb", "f_contact")


def _record_a_run(tmp_path, monkeypatch):
    """Run 1.5 s of impedance-2 (contact, noise on) and record what the compiled step got and gave."""
    import vdcgen.sim.loop as loop
    calls, built = [], {}
    build = loop.build_controller

    def recording(spec, gen_dir, progress=print, real="double"):
        model, step = build(spec, gen_dir, progress, real)
        built["model"] = model
        iu = step.output_names.index("u")

        class Recorder:
            output_names = step.output_names
            input_names = step.input_names

            def __call__(self, *args):
                res = step(*args)
                calls.append(([np.array(a, float).ravel().copy() for a in args[1:]], np.array(res[iu]).ravel().copy()))
                return res
        return model, Recorder()
    monkeypatch.setattr(loop, "build_controller", recording)
    sc = dataclasses.replace(load_scenario("impedance-2"), duration=1.8)
    rec, info = loop.run(SPECS / "hydraulic_2dof.yaml", sc, tmp_path / "gen", lambda *a: None)
    assert info["finite"] and np.max(np.abs([u for _, u in calls])) > 0.01
    return built["model"], calls, info["Ts"]


def test_fmu_validates_and_reproduces_the_simulated_commands(tmp_path, monkeypatch):
    model, calls, Ts = _record_a_run(tmp_path, monkeypatch)
    fmu = export_fmu(model, tmp_path / "ctl.fmu", progress=lambda *a: None)
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmu)) == []
    n = len(calls)
    names = [f"{port}[{k}]" for i, port in enumerate(INPUTS) for k in range(len(calls[0][0][i]))]
    table = np.zeros(n, dtype=[("time", np.float64)] + [(nm, np.float64) for nm in names])
    table["time"] = np.arange(n) * Ts
    for k, (ins, _) in enumerate(calls):
        flat = np.concatenate(ins)
        for j, nm in enumerate(names):
            table[nm][k] = flat[j]
    outs = [f"u[{k}]" for k in range(len(calls[0][1]))] + ["fault[0]"]
    res = fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=(n - 1) * Ts, step_size=Ts, output_interval=Ts,
                            input=table, output=outs, fmi_type="CoSimulation")
    u_fmu = np.stack([res[o] for o in outs[:-1]], axis=1)
    u_sim = np.stack([u for _, u in calls])
    # the output after the step from t_k to t_k+1 is the command computed from the inputs at t_k
    assert len(u_fmu) == n
    err = np.max(np.abs(u_fmu[1:] - u_sim[:-1]))
    assert err <= 1e-12, err
    assert np.all(res["fault[0]"] == 0)
    # retuned through the FMU's tunable parameters: the commands of the compiled step with those values
    from vdcgen.controller.params import default_params, param_layout
    from vdcgen.controller.step import initial_state
    from vdcgen.harness import Harness
    lay = param_layout(model)
    P = default_params(model)
    P[lay["K_d"].start + 1] *= 1.5
    P[lay["D_d"].start + 1] *= 0.8
    res2 = fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=(n - 1) * Ts, step_size=Ts, output_interval=Ts,
                             input=table, output=outs, fmi_type="CoSimulation",
                             start_values={"K_d[1]": P[lay["K_d"].start + 1], "D_d[1]": P[lay["D_d"].start + 1]})
    from vdcgen.emit.manifest import c_sources
    src = next((tmp_path / "gen").rglob(f"{model.name}.c"))
    step = Harness.from_sources(c_sources(src.parent, diagnostics=False))[f"{model.name}_controller_step"]
    x, u_ref = initial_state(model), []
    for ins, _ in calls:
        out = dict(zip(step.output_names, step(x, *ins[:-1], P)))
        u_ref.append(np.asarray(out["u"], float).ravel())
        x = np.asarray(out["state_next"], float).ravel()
    u_fmu2 = np.stack([res2[o] for o in outs[:-1]], axis=1)
    assert np.max(np.abs(u_fmu2[1:] - u_fmu[1:])) > 1e-3          # the retune acts
    err2 = np.max(np.abs(u_fmu2[1:] - np.stack(u_ref)[:-1]))
    assert err2 <= 1e-12, err2
    # a parameter outside what vdcgen check proves: the FMU refuses to leave initialisation
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=10 * Ts, step_size=Ts, input=table[:11],
                          output=outs, fmi_type="CoSimulation",
                          start_values={"Lambda_f[0]": 1e-9, "condition_1[0]": 0.0})
    # K_d,y x 10 (issue 20): inside Lemma 6, outside the verified retune box: refused as params_check refuses it
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=10 * Ts, step_size=Ts, input=table[:11],
                          output=outs, fmi_type="CoSimulation",
                          start_values={"K_d[1]": 10 * default_params(model)[lay["K_d"].start + 1]})


@pytest.fixture(scope="module")
def rig_fmu(tmp_path_factory, models):
    """The rig's FMU, exported once by the CLI: (path, model, what the command printed)."""
    import contextlib
    import io
    out, printed = tmp_path_factory.mktemp("fmu") / "rig.fmu", io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["export-fmu", str(SPECS / "hydraulic_2dof.yaml"), "-o", str(out)]) == 0
    return out, models["hydraulic_2dof"], printed.getvalue()


def test_export_fmu_cli_and_bad_path(tmp_path, capsys, rig_fmu):
    assert rig_fmu[0].is_file() and "FMI 2.0 co-simulation" in rig_fmu[2]
    (tmp_path / "adir").mkdir()
    assert main(["export-fmu", str(SPECS / "hydraulic_2dof.yaml"), "-o", str(tmp_path / "adir")]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_fmu_of_a_torque_arm_has_its_ports_only(tmp_path):
    """An ideal-actuator arm with a 6-D task: fmpy finds nothing to object to, and the FMU carries the
    step's own ports (no chamber pressures), six task components each."""
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    from vdcgen.model import Model
    from vdcgen.spec import parse_spec
    path = SPECS / "serial_6dof.yaml"
    fmu = export_fmu(Model(parse_spec(path.read_text(), str(path))), tmp_path / "arm.fmu", progress=lambda *a: None)
    assert validate_fmu(str(fmu)) == []
    names = [v.name for v in read_model_description(str(fmu)).modelVariables]
    assert not any(n.startswith(("pa[", "pb[", "f_cr[")) for n in names)
    assert {f"chi_d[{k}]" for k in range(6)} <= set(names) and "chi_d[6]" not in names
    assert {f"q[{k}]" for k in range(6)} <= set(names) and "fault[0]" in names


# ---------------------------------------------------------------- refusals (issue 20)
def _instance(fmu):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="rig")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s, {v.name: v.valueReference for v in md.modelVariables}, float(md.defaultExperiment.stepSize)


def test_do_step_refuses_a_non_finite_non_positive_or_huge_step(rig_fmu):
    """The issue's finding: a double-to-long cast took h = NaN, Inf, 1e300 as fmi2OK."""
    from fmpy.fmi1 import FMICallException
    from vdcgen.emit.fmu import MAX_STEPS
    fmu, model, _ = rig_fmu
    s, vr, Ts = _instance(fmu)
    try:
        for h in (float("nan"), float("inf"), -float("inf"), 1e300, (MAX_STEPS + 1) * Ts, 0.0, -Ts, 0.5 * Ts):
            with pytest.raises(FMICallException, match="fmi2DoStep failed with status 3"):
                s.doStep(0.0, h)
        s.doStep(0.0, Ts)                                # a whole number of Ts still runs
        s.doStep(Ts, 3 * Ts)
    finally:
        s.terminate()
        s.freeInstance()


def test_set_real_refuses_outputs_and_lets_the_step_fault_on_a_bad_sensor(rig_fmu):
    from fmpy.fmi1 import FMICallException
    from vdcgen.controller.fault import BIT
    fmu, model, _ = rig_fmu
    s, vr, Ts = _instance(fmu)
    try:
        state = s.getReal([vr["u[0]"], vr["fault[0]"]])
        for name in ("u[0]", "fault[0]", "p_G[0]"):
            with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):
                s.setReal([vr["q[0]"], vr[name]], [0.1, 0.5])
        assert s.getReal([vr["u[0]"], vr["fault[0]"]]) == state
        assert s.getReal([vr["q[0]"]]) == [0.0]          # a refused call sets nothing
        # NaN in a sensor is the step's to handle (docs/c-api.md): set, and the step faults, u = 0
        s.setReal([vr["q[0]"]], [float("nan")])
        s.doStep(0.0, Ts)
        fault, u0, u1 = s.getReal([vr["fault[0]"], vr["u[0]"], vr["u[1]"]])
        assert int(fault) & BIT["SENSOR_NONFINITE"] and u0 == 0.0 and u1 == 0.0
    finally:
        s.terminate()
        s.freeInstance()


def test_every_input_either_guarded_by_the_step_or_refused_non_finite(models):
    """Each reference spec's FMU inputs: guarded by the step's fault contract (names from
    docs/c-api.md's SENSOR_NONFINITE and REFERENCE_NONFINITE rows), else set only when finite."""
    from vdcgen.controller.fault import FAULTS
    from vdcgen.controller.params import default_params, param_layout
    from vdcgen.emit.fmu import Variable, set_rule, variables, wrapper_source
    from vdcgen.emit.function_set import function_set
    import re
    meanings = set(re.findall(r"[a-z_]+", " ".join(f.meaning for f in FAULTS
                                                    if f.name in ("SENSOR_NONFINITE", "REFERENCE_NONFINITE"))))
    for name in ("hydraulic_2dof", "serial_6dof"):          # cylinders and pressures; torque actuators
        model = models[name]
        e = {x.short: x for x in function_set(model)}["controller_step"]
        vs = variables(e.function, e.units, param_layout(model), default_params(model))
        for v in vs:
            rule = set_rule(v)
            assert rule == {"output": "o", "parameter": "a"}.get(v.causality, "a" if v.port in meanings else "f")
        src = wrapper_source(model.name, model.spec.sample_time, vs)
        assert "static const char SET_RULE[N_VARS] = { " + ", ".join(f"'{set_rule(v)}'" for v in vs) + " };" in src
    assert set_rule(Variable("x[0]", "x_new_sensor", 0, "input", "m")) == "f"


def test_the_fmu_binary_keeps_calls_between_its_functions_direct(tmp_path, monkeypatch):
    """Issue 24: the FMU's binary is built as the harness builds its libraries, with
    -fno-semantic-interposition; a compiler that refuses the flag builds without it."""
    import subprocess as sp
    import vdcgen
    from vdcgen.emit import fmu
    calls = []
    real = sp.run

    def refusing(cmd, *a, **k):                     # a compiler that does not know the flag
        calls.append(list(cmd))
        if fmu.NO_INTERPOSITION in cmd:
            return sp.CompletedProcess(cmd, 1, "", f"cc: error: unrecognized option '{fmu.NO_INTERPOSITION}'")
        return real(cmd, *a, **k)
    monkeypatch.setattr(fmu.subprocess, "run", refusing)
    out = fmu.export_fmu(vdcgen.load(SPECS / "hydraulic_2dof.yaml"), tmp_path / "rig.fmu", progress=lambda *_: None)
    assert out.is_file() and len(calls) == 2
    assert fmu.NO_INTERPOSITION in calls[0] and fmu.NO_INTERPOSITION not in calls[1]
    calls.clear()
    monkeypatch.setattr(fmu.subprocess, "run", lambda cmd, *a, **k: calls.append(list(cmd)) or real(cmd, *a, **k))
    fmu.export_fmu(vdcgen.load(SPECS / "hydraulic_2dof.yaml"), tmp_path / "rig2.fmu", progress=lambda *_: None)
    assert len(calls) == 1 and fmu.NO_INTERPOSITION in calls[0]          # this machine's cc takes it


def test_a_float_fmu_runs_the_float_step_behind_its_double_interface(tmp_path, float_emitted):
    """`export-fmu --real float`: fmpy validates it; over 30 periods at operating inputs its
    commands and fault codes are the float C's (the harness's float library, given the same
    inputs as doubles) to the bit; a sensor value beyond float's range is +Inf to the step (a
    SENSOR_NONFINITE fault, commands 0), and a parameter beyond it is refused before a step."""
    from fmpy.fmi1 import FMICallException
    from fmpy.validation import validate_fmu
    from vdcgen.controller.fault import BIT
    from vdcgen.controller.layout import initial_state
    from vdcgen.controller.step import Controller
    from vdcgen.emit.manifest import c_sources
    from vdcgen.harness import Harness
    from .conftest import operating_inputs
    model, d = float_emitted["hydraulic_2dof"]
    out = tmp_path / "rig-float.fmu"
    assert main(["export-fmu", str(SPECS / "hydraulic_2dof.yaml"), "-o", str(out), "--real", "float"]) == 0
    assert validate_fmu(str(out)) == []
    step = Harness.from_sources(c_sources(d, diagnostics=False))[f"{model.name}_controller_step"]
    assert step.library.real_size == 4
    ctl = Controller(model)
    f = ctl.step_function()
    rng = np.random.default_rng(7)
    s, vr, Ts = _instance(out)
    try:
        x = initial_state(model)                         # the FMU's own start (NAME_init)
        acting = 0
        for k in range(30):
            ins = dict(zip([f.name_in(i) for i in range(f.n_in())], operating_inputs(model, f, rng, ctl)))
            ins["params"] = np.asarray(ins["params"], float)
            names = [(f"{p}[{i}]", v) for p in INPUTS for i, v in enumerate(np.ravel(ins[p]))]
            s.setReal([vr[n] for n, _ in names], [float(v) for _, v in names])
            s.doStep(k * Ts, Ts)
            res = dict(zip(step.output_names, step(x, *[ins[p] for p in step.input_names[1:]])))
            x = np.asarray(res["state_next"], float).ravel()
            got = s.getReal([vr[f"u[{i}]"] for i in range(model.n_dof)] + [vr["fault[0]"]])
            assert got == [*np.asarray(res["u"], float).ravel().tolist(), float(np.ravel(res["fault"])[0])], k
            acting += got[-1] == 0 and any(v != 0 for v in got[:-1])
        assert acting >= 5, acting                       # the random inputs' jumps fault the others
        s.setReal([vr["pa[0]"]], [1e39])                 # finite as a double, +Inf as a float
        s.doStep(30 * Ts, Ts)
        fault, u0 = s.getReal([vr["fault[0]"], vr["u[0]"]])
        assert int(fault) & BIT["SENSOR_NONFINITE"] and u0 == 0.0
        s.setReal([vr["K_d[0]"]], [1e39])
        with pytest.raises(FMICallException, match="fmi2DoStep failed with status 3"):
            s.doStep(31 * Ts, Ts)
    finally:
        s.terminate()
        s.freeInstance()
