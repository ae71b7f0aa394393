"""`vdcgen simulate` and `vdcgen check` tell the truth (issue 9, part 4).

- a run that goes non-finite exits 1 and writes strict JSON with "finite": false;
- every spec_overrides key matches something, and override errors point at the scenario;
- an unreachable start, a start outside the joint limits and a load the cylinders cannot hold
  are exit 2 naming the scenario key; a payload lighter than the nominal one works;
- a spec simulate cannot run is exit 2 before anything is compiled;
- a !!python tag in the spec is the same exit-2 line under simulate as under validate;
- `check` holds for a spec without rho (no adaptation) and for an unedited import-urdf skeleton.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import vdcgen
from vdcgen import cli
from vdcgen.errors import SpecError
from vdcgen.model import Model
from vdcgen.plant import plant_params_from_spec
from vdcgen.plant.machine import Plant
from vdcgen.sim.preflight import controller_spec
from vdcgen.sim.scenario import load_scenario, parse_scenario
from vdcgen.sim.summary import json_text, strict
from vdcgen.spec import load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "specs" / "hydraulic_2dof.yaml"
SHORT = "name: t\nduration: 0.1\npath:\n  - {duration: 0.1}\n"


def simulate(tmp_path, scenario_text: str, capsys, spec=SPEC):
    sc = tmp_path / "sc.yaml"
    sc.write_text(scenario_text)
    out = tmp_path / "out"
    rc = cli.main(["simulate", str(spec), "--scenario", str(sc), "--out", str(out)])
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err + cap.out
    return rc, cap, sc, out


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def strict_load(text: str):
    def no_constant(name):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=no_constant)


# ---------------------------------------------------------------- a diverging run
def test_a_run_that_goes_non_finite_exits_1_with_strict_json(tmp_path, capsys):
    text = (ROOT / "specs" / "scenarios" / "collision-1s.yaml").read_text()
    text = text.replace("mu: 0.3", "mu: 1.0e+6").replace("duration: 3.0", "duration: 1.5")
    rc, cap, sc, out = simulate(tmp_path, text, capsys)
    assert rc == 1
    msg = [ln for ln in cap.err.splitlines() if ln.startswith("error:")]
    assert len(msg) == 1 and "went non-finite" in msg[0] and '"finite": false' in msg[0]
    summary = strict_load((out / "summary.json").read_text())
    assert summary["finite"] is False and summary["simulated_s"] < 1.5
    assert None in summary.values()                       # the NaN statistics are null
    printed = cap.out[cap.out.index("{"):cap.out.rindex("}") + 1]
    assert strict_load(printed)["finite"] is False        # so is the printed copy


def test_strict_json_has_no_nan():
    s = {"a": math.nan, "b": [1.0, math.inf, -math.inf], "c": np.float64("nan"), "d": np.int64(3),
         "e": np.array([1.0, np.nan]), "f": np.bool_(True), "finite": False}
    assert strict(s) == {"a": None, "b": [1.0, None, None], "c": None, "d": 3, "e": [1.0, None], "f": True,
                         "finite": False}
    assert "NaN" not in json_text(s) and "Infinity" not in json_text(s)


# ---------------------------------------------------------------- spec_overrides
@pytest.mark.parametrize("overrides, path, says", [
    ("{actuators: {nope: {control: {k_x: 1.0}}}}", "spec_overrides.actuators.nope",
     "no entry of the spec's actuators is named 'nope'; expected one of: lift_cylinder, tilt_cylinder"),
    ("{bodies: {lift_lnk: {mass: 90.0}}}", "spec_overrides.bodies.lift_lnk", "did you mean 'lift_link'?"),
    ("{nope: 1.0}", "spec_overrides.nope", "unknown key 'nope'"),
    ("{contact: {nope: 1.0}}", "spec_overrides.contact.nope", "unknown key 'nope'"),
    ("{contact: {force_filter: -1.0}}", "spec_overrides.contact.force_filter", "must be > 0"),
    ("{actuators: {lift_cylinder: {hydraulics: {rod: 0.09}}}}", "spec_overrides.actuators.lift_cylinder.hydraulics.rod",
     "is not smaller than bore"),
    ("{actuators: {lift_cylinder: 3}}", "spec_overrides.actuators.lift_cylinder", "expected a mapping"),
    ("{actuators: {lift_cylinder: {hydraulics: {bore: 0.04}}}}", "spec_overrides",
     "makes the spec invalid at actuators[0].hydraulics.rod"),
])
def test_override_errors_point_at_the_scenario(overrides, path, says, tmp_path, capsys):
    text = SHORT + f"spec_overrides: {overrides}   # marker\n"
    rc, cap, sc, out = simulate(tmp_path, text, capsys)
    assert rc == 2
    line = one_line(cap.err)
    assert line.startswith(f"error: {sc}:5: {path}: "), line
    assert says in line, line
    assert ".cache" not in line and "generated" not in line
    assert not (out / "generated").exists()               # nothing was compiled


def test_force_choice_is_merged_into_the_controller_spec(tmp_path):
    sc = parse_scenario(SHORT + "force: measured\n", "sc.yaml")
    spec, path = controller_spec(SPEC, sc, tmp_path)
    assert spec.contact.force == "measured" and load_spec(SPEC).contact.force == "estimated"


@pytest.mark.parametrize("value", ["none", "null", "0"])
def test_force_filter_none_reaches_the_controller_spec_and_check(value, tmp_path, capsys):
    """spec_overrides.contact.force_filter: none turns the spec's 0.4 Hz low-pass off: in the parsed
    controller spec, in the merged YAML written as its record, and in `vdcgen check` of that file."""
    sc = parse_scenario(SHORT + f"spec_overrides: {{contact: {{force_filter: {value}}}}}\n", "sc.yaml")
    spec, path = controller_spec(SPEC, sc, tmp_path)
    assert spec.contact.force_filter is None and load_spec(SPEC).contact.force_filter.cutoff == 0.4
    assert load_spec(path).contact.force_filter is None
    # unfiltered, the pressure-estimated force closes an unstable loop: check says so (closed_loop)
    assert cli.main(["check", str(path), "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    items = {i["name"] for i in doc["items"]}
    assert "force_filter" not in items and "theorem_2" in items and doc["failures"] == ["closed_loop"]
    assert cli.main(["check", str(SPEC), "--json"]) == 0
    assert "force_filter" in {i["name"] for i in json.loads(capsys.readouterr().out)["items"]}


def test_an_override_without_force_filter_keeps_the_spec_cutoff(tmp_path):
    sc = parse_scenario(SHORT + "spec_overrides: {contact: {force: measured}}\n", "sc.yaml")
    assert controller_spec(SPEC, sc, tmp_path)[0].contact.force_filter.cutoff == 0.4


def test_overrides_merge_by_name_and_leave_shared_anchors_alone(tmp_path):
    """The reference spec shares one cylinder between both actuators by a merge key; an override of
    one actuator's valve must not change the other's."""
    sc = parse_scenario(SHORT + "spec_overrides: {actuators: {lift_cylinder: {hydraulics: {valve: {c: 1.0e-6}}}},"
                        " bodies: {payload: {mass: 400.0}}}\n", "sc.yaml")
    spec, path = controller_spec(SPEC, sc, tmp_path)
    base = load_spec(SPEC)
    lift, tilt = spec.actuators
    assert lift.hydraulics.valve.cp1 == 1e-6 and tilt.hydraulics.valve == base.actuators[1].hydraulics.valve
    assert spec.body("payload").mass == 400.0 and base.body("payload").mass == 475.0
    assert path.parent == tmp_path and path.read_text().startswith("# generated by vdcgen.sim")


# ---------------------------------------------------------------- the start pose and the load
def test_unreachable_start_exits_2_naming_start_and_the_residual(tmp_path, capsys):
    rc, cap, sc, out = simulate(tmp_path, SHORT + "start: [100, 100]\n", capsys)
    assert rc == 2
    line = one_line(cap.err)
    assert line.startswith(f"error: {sc}:5: start: [100.0, 100.0] is out of reach"), line
    assert "IK residual" in line


def test_start_outside_the_joint_limits_exits_2(tmp_path, capsys):
    """(1.2738, 2.5027) is the tool point at q = (1.6, -1.0): lift beyond its upper limit 1.40."""
    rc, cap, sc, out = simulate(tmp_path, SHORT + "start: [1.27381775, 2.50274572]\n", capsys)
    assert rc == 2
    line = one_line(cap.err)
    assert line.startswith(f"error: {sc}:5: start: ") and "joint 'lift' at 1.6" in line, line
    assert "outside its limits [-0.17, 1.4]" in line


def test_a_payload_the_cylinders_cannot_hold_exits_2(tmp_path, capsys):
    rc, cap, sc, out = simulate(tmp_path, SHORT + "plant: {payload_mass: 4750}\n", capsys)
    assert rc == 2
    line = one_line(cap.err)
    assert line.startswith(f"error: {sc}:5: plant.payload_mass: the cylinders cannot hold"), line
    assert "4750 kg payload" in line and "lift_cylinder" in line and "MPa" in line


@pytest.mark.parametrize("payload", ["0", "-1.0"])
def test_payload_must_be_positive(payload, tmp_path, capsys):
    rc, cap, sc, out = simulate(tmp_path, SHORT + f"plant: {{payload_mass: {payload}}}\n", capsys)
    assert rc == 2 and one_line(cap.err).startswith(f"error: {sc}:5: plant.payload_mass: ")


@pytest.mark.parametrize("mass", [1e-6, 300.0, 617.5])
def test_plant_payload_lighter_or_heavier_than_nominal(mass):
    """The plant's rigid body equals a model whose payload body has that mass (inertia scaled with
    it). A lighter payload used to subtract a pin.Inertia of negative mass: Pinocchio refused."""
    model = vdcgen.load(SPEC)
    plant = Plant(model, plant_params_from_spec(model.spec, {"payload_mass": mass}))
    spec = model.spec
    b = spec.body("payload")
    r = mass / b.mass
    inertia = dataclasses.replace(b.inertia, **{k: getattr(b.inertia, k) * r
                                               for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")})
    heavy = dataclasses.replace(spec, bodies=tuple(dataclasses.replace(x, mass=mass, inertia=inertia)
                                                   if x.name == "payload" else x for x in spec.bodies))
    ref = Model(heavy).to_pinocchio()
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, dq, ddq = rng.uniform(-1, 1, (3, 2))
        tau = pin.rnea(plant.pin, plant.pin.createData(), q, dq, ddq)
        assert np.allclose(tau, pin.rnea(ref, ref.createData(), q, dq, ddq), rtol=1e-9, atol=1e-9)
    y = plant.rest_state(np.array([0.615, -1.655]))      # and it is held at rest
    assert np.all(np.isfinite(y))


# ---------------------------------------------------------------- specs simulate cannot run
def test_a_spec_simulate_cannot_run_exits_2_before_compiling(tmp_path, capsys):
    """A moving joint without an actuator: exit 2 naming the joint, before anything is compiled."""
    text = (ROOT / "specs" / "serial_6dof.yaml").read_text()
    spec = tmp_path / "bare.yaml"
    spec.write_text(text.replace("  - {name: m6, joint: j6, type: ideal, effort_limit: 10.0}\n", ""))
    rc, cap, sc, out = simulate(tmp_path, SHORT, capsys, spec=spec)
    assert rc == 2
    line = one_line(cap.err)
    assert "bare.yaml:" in line and "joints[5]" in line and "no actuator" in line
    assert not (out / "generated" / "serial_6dof").exists()


SIX = ROOT / "specs" / "serial_6dof.yaml"
POSE = "[0.5136, -0.1392, 0.2298, 1.0466, 2.4764, -1.0453]"


def test_a_start_with_the_wrong_number_of_task_axes_exits_2(tmp_path, capsys):
    rc, cap, sc, out = simulate(tmp_path, SHORT + "start: [0.5, 0.0, 0.3]\n", capsys, spec=SIX)
    line = one_line(cap.err)
    assert rc == 2 and line.startswith(f"error: {sc}:5: start: has 3 entries") and "6 axes" in line, line


def test_an_unreachable_pose_exits_2_naming_start_and_the_residual(tmp_path, capsys):
    """3-D and orientation: 2 m away, or a reachable point at an orientation the wrist cannot take."""
    for start in ("[2.0, 0.0, 0.3, 1.0466, 2.4764, -1.0453]", "[0.75, 0.0, 0.52, 0.0, 0.0, 0.0]"):
        rc, cap, sc, out = simulate(tmp_path, SHORT + f"start: {start}\n", capsys, spec=SIX)
        line = one_line(cap.err)
        assert rc == 2 and line.startswith(f"error: {sc}:5: start: ") and "IK residual" in line, line


def test_a_pose_outside_the_joint_limits_exits_2(tmp_path, capsys):
    """The q = 0 pose of serial_6dof, reached with joint 4 beyond its ±3 rad limit from this guess."""
    text = SIX.read_text().replace("{lower: -3.0, upper: 3.0}}\n  - {name: j5", "{lower: -0.1, upper: 0.1}}\n  - {name: j5")
    spec = tmp_path / "tight.yaml"
    spec.write_text(text)
    rc, cap, sc, out = simulate(tmp_path, SHORT + f"start: {POSE}\n", capsys, spec=spec)
    line = one_line(cap.err)
    assert rc == 2 and line.startswith(f"error: {sc}:5: start: ") and "joint 'j4'" in line and "outside its limits" in line, line


def test_a_spec_without_contact_cannot_be_simulated(tmp_path, capsys):
    text = SPEC.read_text()
    text = text[:text.index("\ncontact:")] + text[text.index("\ncontrol:"):text.index("\nretune:")]  # (its box retunes the impedance)
    spec = tmp_path / "nocontact.yaml"
    spec.write_text(text)
    rc, cap, sc, out = simulate(tmp_path, SHORT, capsys, spec=spec)
    assert rc == 2 and "contact: the spec has no contact section" in one_line(cap.err)


def test_python_tag_under_simulate_is_the_validate_line(tmp_path, capsys):
    spec = tmp_path / "tagged.yaml"
    spec.write_text(SPEC.read_text().replace("name: hydraulic_2dof",
                                             'name: !!python/object/apply:os.system ["echo pwned"]'))
    assert cli.main(["validate", str(spec)]) == 2
    validate_line = one_line(capsys.readouterr().err)
    rc, cap, sc, out = simulate(tmp_path, SHORT, capsys, spec=spec)
    assert rc == 2 and one_line(cap.err) == validate_line
    assert "pwned" not in cap.out


def test_run_budgets(tmp_path):
    from vdcgen.sim.preflight import run_size
    spec = dataclasses.replace(load_spec(SPEC), sample_time=1e-5)
    with pytest.raises(SpecError, match="duration: 600 s at Ts = 1e-05 s is 60000000 samples"):
        run_size(spec, parse_scenario("name: t\nduration: 600\npath: [{duration: 1}]\n", "sc.yaml"))
    with pytest.raises(SpecError, match="substep: .* plant steps; expected at most 10000000"):
        run_size(load_spec(SPEC), parse_scenario("name: t\nduration: 600\npath: [{duration: 1}]\n"
                                                 "substep: 1.0e-6\n", "sc.yaml"))


def test_reference_scenarios_pass_the_preflight(tmp_path):
    from vdcgen.sim.preflight import prepare
    for name in ("collision-1s", "impedance-1-payload", "soak"):
        setup = prepare(SPEC, load_scenario(name), tmp_path)
        assert np.all(np.isfinite(setup.y0)) and setup.samples > 0


# ---------------------------------------------------------------- vdcgen check
def test_check_holds_without_rho(tmp_path, capsys):
    text = SPEC.read_text()
    text = "\n".join(ln for ln in text.splitlines() if not ln.strip().startswith("rho:"))
    text = text.replace("rho_friction: 1.0e6", "rho_friction: 0.0")
    path = tmp_path / "norho.yaml"
    path.write_text(text)
    spec = load_spec(path)
    assert set(spec.control.default.rho) == {0.0}
    assert cli.main(["check", str(path), "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    item = next(i for i in js["items"] if i["name"] == "projection")
    assert item["holds"] and "vacuous" in item["value_at_spec"]
    assert js["ok"]


URDF = """<robot name="two">
  <link name="world"/>
  <link name="a"><inertial><mass value="2"/><origin xyz="0.5 0 0"/>
    <inertia ixx="0.01" iyy="0.2" izz="0.2" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><origin xyz="0.4 0 0"/>
    <inertia ixx="0.01" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="world"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
</robot>
"""


def test_check_of_an_unedited_urdf_skeleton_holds_what_it_evaluates_and_fails_the_rest(tmp_path, capsys):
    """The skeleton has no contact or impedance: its graph and projection hold, the impedance layer
    and the closed loop are "not checked", and check fails (a required item not evaluated)."""
    urdf = tmp_path / "two.urdf"
    urdf.write_text(URDF)
    spec = tmp_path / "two.yaml"
    assert cli.main(["import-urdf", str(urdf), "-o", str(spec)]) == 0
    capsys.readouterr()
    assert cli.main(["check", str(spec), "--json"]) == 1
    js = json.loads(capsys.readouterr().out)
    assert not js["ok"] and js["not_checked"] == ["impedance_layer", "closed_loop"]
    assert {i["name"]: (i["holds"], i["evaluated"]) for i in js["items"]} == {
        "impedance_layer": (False, False), "virtual_stability": (True, True), "projection": (True, True),
        "closed_loop": (False, False)}


# ---------------------------------------------------------------- derived quantities
def test_model_rejects_overflowing_dynamics():
    """Every parsed number is within ±1e15; a Spec built in Python can still overflow: Model names
    the largest body entry, at its line."""
    spec = load_spec(SPEC)
    heavy = dataclasses.replace(spec, bodies=(dataclasses.replace(spec.bodies[0], mass=1e307),) + spec.bodies[1:])
    with pytest.raises(SpecError) as err:
        Model(heavy)
    mass_line = next(k for k, ln in enumerate(open(SPEC, encoding="utf-8"), 1) if ln.strip().startswith("mass:"))
    assert err.value.path == "bodies[0].mass" and err.value.line == mass_line and "beyond ±1e+100" in str(err.value)


def test_long_urdf_names_become_valid_spec_names():
    from vdcgen.urdf import import_urdf
    long = "x" * 300
    res = import_urdf(URDF.replace('"a"', f'"{long}"').replace('"j1"', f'"{long}-j"'), "two.urdf")
    spec = parse_spec(res.yaml, "two.yaml")
    assert all(len(b.name) <= 64 for b in spec.bodies) and all(len(a.name) <= 64 for a in spec.actuators)
