"""`vdcgen import-urdf`: shipped URDFs and a hand-written one round-trip to pinocchio.rnea; bad URDFs exit 2."""
import importlib.metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from vdcgen import cli
from vdcgen.errors import SpecError
from vdcgen.model import Model
from vdcgen.spec import load_spec
from vdcgen.urdf import import_urdf, import_urdf_file, pinocchio_model, urdf_configuration

ROBOTS = "cmeel.prefix/share/example-robot-data/robots"
SHIPPED = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",              # 6-DOF arm, fixed tool frames
    "panda": "panda_description/urdf/panda.urdf",             # 7-DOF arm + 2 prismatic fingers (mimic)
    "kinova": "kinova_description/robots/kinova.urdf",        # continuous joints
}


def shipped(rel: str) -> Path:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    p = Path(dist.locate_file(f"{ROBOTS}/{rel}"))
    if not p.is_file():
        pytest.skip(f"example-robot-data has no {rel}")
    return p


def rel_err(a, b):
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


def compare_to_rnea(model: Model, pm, joint_names, n=50, seed=7):
    data = pm.createData()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n):
        q, dq, ddq = rng.uniform(-2, 2, size=(3, model.n_dof))
        q_pin, idx = urdf_configuration(pm, model.joint_names, q, joint_names)
        worst = max(worst, rel_err(model.inverse_dynamics(q, dq, ddq)[idx],
                                   pin.rnea(pm, data, q_pin, dq[idx], ddq[idx])))
    return worst


@pytest.mark.parametrize("robot", sorted(SHIPPED))
def test_shipped_urdf_round_trips(robot, tmp_path, capsys):
    urdf = shipped(SHIPPED[robot])
    out = tmp_path / f"{robot}.yaml"
    assert cli.main(["import-urdf", str(urdf), "-o", str(out)]) == 0
    assert "checked: inverse dynamics equal pinocchio.rnea" in capsys.readouterr().out
    assert cli.main(["validate", str(out)]) == 0
    model = Model(load_spec(out))
    pm = pin.buildModelFromUrdf(str(urdf))                   # Pinocchio's own model of the file
    assert model.n_dof == pm.nv
    res = import_urdf_file(urdf, check=False)
    assert compare_to_rnea(model, pm, res.joint_names) <= 1e-9
    assert all(a.type == "ideal" for a in model.spec.actuators)
    assert len(model.spec.actuators) == model.n_dof


def test_seven_dof_arm_is_seven_revolute_plus_fingers():
    res = import_urdf_file(shipped(SHIPPED["panda"]))
    model = Model(load_spec_text(res.yaml))
    kinds = [j.type for j in model.joints]
    assert kinds == ["revolute"] * 7 + ["prismatic"] * 2
    assert any("mimics" in n for n in res.notes)


def test_shipped_urdf_compiles_to_c_that_matches_rnea(tmp_path):
    from vdcgen.emit.manifest import c_sources
    from vdcgen.emit.writer import write_directory
    from vdcgen.harness import Harness
    urdf = shipped(SHIPPED["ur5"])
    res = import_urdf_file(urdf, tmp_path / "ur5.yaml")
    model = Model(load_spec(tmp_path / "ur5.yaml"))
    write_directory(model, tmp_path / "gen", progress=lambda *a: None)
    h = Harness.from_sources(c_sources(tmp_path / "gen", diagnostics=False), cache_dir=tmp_path / "cache")
    f = h[f"{model.name}_inverse_dynamics"]
    pm = pin.buildModelFromUrdf(str(urdf))
    data = pm.createData()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, dq, ddq = rng.uniform(-2, 2, size=(3, 6))
        q_pin, idx = urdf_configuration(pm, model.joint_names, q, res.joint_names)
        (tau,) = f(q, dq, ddq)
        assert rel_err(np.ravel(tau)[idx], pin.rnea(pm, data, q_pin, dq[idx], ddq[idx])) <= 1e-9


def load_spec_text(text):
    from vdcgen.spec import parse_spec
    return parse_spec(text, "<test>")


# --------------------------------------------------------------- a URDF written here
def _inertial(m, xyz="0 0 0", rpy="0 0 0", I=(0.01, 0.02, 0.025, 0.001, -0.002, 0.003)):
    ixx, iyy, izz, ixy, ixz, iyz = I
    return (f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{m}"/>'
            f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/></inertial>')


LIM = '<limit lower="-2.5" upper="2.5" effort="40" velocity="2"/>'

HAND_WRITTEN = f"""<?xml version="1.0"?>
<robot name="hand-written">
  <link name="world"/>
  <link name="pedestal">{_inertial(10.0, I=(1, 1, 1, 0, 0, 0))}</link>
  <link name="l1">{_inertial(3.0, "0.01 0.02 0.1", "0.3 -0.2 0.5", (0.03, 0.04, 0.05, 0.002, -0.001, 0.004))}</link>
  <link name="l1_sensor"/>
  <link name="l2">{_inertial(2.0, "0.15 0 0.01", "0 0.4 0")}</link>
  <link name="l2_cover">{_inertial(0.5, "0.02 0.01 0", I=(0.002, 0.003, 0.004, 0.0001, 0.0002, -0.0003))}</link>
  <link name="l3">{_inertial(1.2, "0 0 0.05", I=(0.01, 0.01, 0.004, 0, 0, 0.0005))}</link>
  <link name="tool-tip">{_inertial(0.2, I=(0, 0, 0, 0, 0, 0))}</link>
  <link name="l4-wrist"/>
  <link name="base">{_inertial(0.3, "0 0.03 0", I=(0.001, 0.0012, 0.0015, 0, 0, 0))}</link>
  <link name="l5">{_inertial(0.4, "0.03 0 0", I=(0.0008, 0.001, 0.0011, 0.00001, 0, 0))}</link>
  <joint name="mount" type="fixed"><parent link="world"/><child link="pedestal"/>
    <origin xyz="0 0 0.5" rpy="0 0 0.3"/></joint>
  <joint name="j1" type="revolute"><parent link="pedestal"/><child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0.1 0 0"/><axis xyz="0 0 1"/>{LIM}</joint>
  <joint name="sensor_mount" type="fixed"><parent link="l1"/><child link="l1_sensor"/>
    <origin xyz="0.05 0 0.3" rpy="0 0.2 0"/></joint>
  <joint name="j2" type="revolute"><parent link="l1_sensor"/><child link="l2"/>
    <origin xyz="0 0.1 0" rpy="1.2 0 -0.4"/><axis xyz="0.3 0.4 0.866"/>{LIM}</joint>
  <joint name="cover" type="fixed"><parent link="l2"/><child link="l2_cover"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.7"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2_cover"/><child link="l3"/>
    <origin xyz="0.05 0 0" rpy="0 1.5708 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.4" effort="300" velocity="0.5"/></joint>
  <joint name="tip" type="fixed"><parent link="l3"/><child link="tool-tip"/>
    <origin xyz="0 0 0.25"/></joint>
  <joint name="j4" type="continuous"><parent link="l3"/><child link="l4-wrist"/>
    <origin xyz="0 0 0.3" rpy="0 0 1"/><axis xyz="0 1 0"/><limit effort="10" velocity="3"/></joint>
  <joint name="wrist_cover" type="fixed"><parent link="l4-wrist"/><child link="base"/>
    <origin xyz="0.02 0 0.04" rpy="0.5 0 0"/></joint>
  <joint name="j5" type="revolute"><parent link="l4-wrist"/><child link="l5"/>
    <origin xyz="0 0 0.08"/>{LIM}</joint>
</robot>
"""


@pytest.fixture()
def hand_written(tmp_path):
    p = tmp_path / "hand_written.urdf"
    p.write_text(HAND_WRITTEN)
    return p


def test_hand_written_urdf(hand_written, tmp_path):
    out = tmp_path / "hw.yaml"
    assert cli.main(["import-urdf", str(hand_written), "-o", str(out)]) == 0
    assert cli.main(["validate", str(out)]) == 0
    spec = load_spec(out)
    model = Model(spec)
    assert spec.name == "hand_written"
    assert {b.name for b in spec.bodies} == {"l1", "l2", "l2_cover", "l3", "l4_wrist", "l5"}
    joints = {j.name: j for j in spec.joints}
    assert joints["cover"].type == "fixed" and joints["cover"].parent == "l2"
    assert joints["j3"].type == "prismatic" and joints["j3"].parent == "l2_cover"
    assert joints["j2"].parent == "l1"                      # l1_sensor is a frame on l1
    assert joints["j4"].type == "revolute" and joints["j4"].lower is None     # continuous
    assert joints["j5"].axis == (1.0, 0.0, 0.0)             # the URDF default axis
    assert np.allclose(joints["j2"].axis, np.array([0.3, 0.4, 0.866]) / np.linalg.norm([0.3, 0.4, 0.866]))
    frames = {f.name: f.body for f in spec.frames}
    assert frames == {"pedestal": "base", "l1_sensor": "l1", "tool_tip": "l3", "urdf_base": "l4_wrist"}
    # l4-wrist has no inertial: it takes the 0.3 kg link welded to it
    assert spec.body("l4_wrist").mass == pytest.approx(0.3)
    assert spec.body("l3").mass == pytest.approx(1.2 + 0.2)  # the point mass at the tip is merged
    I = np.array(spec.body("l1").inertia.matrix())
    assert abs(I[0, 1]) > 1e-4 and abs(I[1, 2]) > 1e-4     # non-diagonal, rotated by the inertial rpy
    effort = {a.joint: a.effort_limit for a in spec.actuators}
    assert effort == {"j1": 40.0, "j2": 40.0, "j3": 300.0, "j4": 10.0, "j5": 40.0}
    pm = pin.buildModelFromUrdf(str(hand_written))
    assert [pm.joints[i].shortname() for i in range(1, pm.njoints)][3] == "JointModelRUBY"
    res = import_urdf_file(hand_written, check=False)
    assert compare_to_rnea(model, pm, res.joint_names, n=100) <= 1e-9


def test_import_writes_nothing_on_error(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text(HAND_WRITTEN.replace('<mass value="2.0"/>', '<mass value="-2.0"/>'))
    out = tmp_path / "out.yaml"
    assert cli.main(["import-urdf", str(bad), "-o", str(out)]) == 2
    assert not out.exists()


# --------------------------------------------------------------- bad URDFs
OK_LINK = '<link name="a">' + _inertial(1.0, I=(0.1, 0.1, 0.1, 0, 0, 0)) + '</link>'
OK_JOINT = f'<joint name="j1" type="revolute"><parent link="world"/><child link="a"/>{LIM}</joint>'


def _robot(*parts):
    return '<robot name="t">\n<link name="world"/>\n' + "\n".join(parts) + "\n</robot>\n"


BAD = {
    "not_xml": ("this is not XML", "is not well-formed XML"),
    "truncated": ('<robot name="t"><link name="a">', "is not well-formed XML"),
    "not_robot": ('<sdf version="1.6"><model name="x"/></sdf>', "the root element is <sdf>"),
    "missing_link": (_robot(OK_LINK, OK_JOINT.replace('child link="a"', 'child link="b"')),
                     "joint[j1].child: unknown link 'b'"),
    "joint_loop": (_robot(OK_LINK, OK_LINK.replace('"a"', '"b"'),
                          OK_JOINT.replace('link="world"', 'link="b"'),
                          OK_JOINT.replace('"j1"', '"j2"').replace('link="world"', 'link="a"')
                          .replace('child link="a"', 'child link="b"')),
                   "joints form a loop"),
    "negative_mass": (_robot(OK_LINK.replace('value="1.0"', 'value="-1.0"'), OK_JOINT),
                      "link[a].inertial.mass: negative mass -1"),
    "negative_inertia": (_robot(OK_LINK.replace('ixx="0.1"', 'ixx="-0.1"'), OK_JOINT), "negative ixx"),
    "massless_moving_link": (_robot('<link name="a"/>', OK_JOINT), "has mass 0 kg"),
    "floating_joint": (_robot(OK_LINK, OK_JOINT.replace("revolute", "floating")),
                       "joint type 'floating' is not supported"),
    "duplicate_link": (_robot(OK_LINK, OK_LINK, OK_JOINT), "duplicate link name 'a'"),
    "two_roots": (_robot(OK_LINK, OK_LINK.replace('"a"', '"b"'), OK_JOINT), "2 links have no parent joint"),
    "bad_number": (_robot(OK_LINK, OK_JOINT.replace('upper="2.5"', 'upper="two"')), "is not a list of numbers"),
    "no_limit": (_robot(OK_LINK, OK_JOINT.replace(LIM, "")), "a revolute joint without <limit>"),
    "no_moving_joint": (_robot(OK_LINK, OK_JOINT.replace("revolute", "fixed")), "has no moving joint"),
    "doctype": ('<!DOCTYPE robot [<!ENTITY x "y">]>' + _robot(OK_LINK, OK_JOINT), "DOCTYPE"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_urdf_exits_2_with_one_clear_line(case, tmp_path, capfd):
    text, expected = BAD[case]
    p = tmp_path / f"{case}.urdf"
    p.write_text(text)
    out = tmp_path / "out.yaml"
    assert cli.main(["import-urdf", str(p), "-o", str(out)]) == 2
    err = capfd.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {p}"), lines[0]
    assert expected in lines[0], lines[0]
    assert not out.exists()


def test_missing_file_exits_2(tmp_path, capfd):
    assert cli.main(["import-urdf", str(tmp_path / "nope.urdf"), "-o", str(tmp_path / "x.yaml")]) == 2
    assert "file not found" in capfd.readouterr().err


def test_pinocchio_parser_errors_are_captured(capfd):
    """What only urdfdom rejects becomes one SpecError with urdfdom's own words, nothing on stderr."""
    text = _robot(OK_LINK, OK_JOINT.replace(' velocity="2"', ""))
    with pytest.raises(SpecError, match="Pinocchio's URDF parser rejected it: .*velocity"):
        pinocchio_model(text, "x.urdf")
    assert capfd.readouterr().err == ""
    with pytest.raises(SpecError, match="missing attribute 'velocity'"):   # our own check comes first
        import_urdf(text, "x.urdf")


def test_the_plan_says_what_was_merged(hand_written):
    """The pure import plan: bodies, joints, frames and merges, from which the YAML is written."""
    from vdcgen.urdf import plan_import, plan_text, read_urdf
    from vdcgen.urdf.plan import Merge
    text = hand_written.read_text()
    plan = plan_import(read_urdf(text, "hw.urdf"), "hw.urdf")
    assert plan.merges == (Merge("tool-tip", "l3", 0.2), Merge("base", "l4_wrist", 0.3))
    assert [(f.name, f.body, f.link) for f in plan.frames] == [
        ("pedestal", "base", "pedestal"), ("l1_sensor", "l1", "l1_sensor"), ("tool_tip", "l3", "tool-tip"),
        ("urdf_base", "l4_wrist", "base")]
    assert [b.name for b in plan.bodies] == ["l1", "l2", "l2_cover", "l3", "l4_wrist", "l5"]
    assert plan.joint_names == {"j1": "j1", "j2": "j2", "j3": "j3", "j4": "j4", "j5": "j5"}
    res = import_urdf(text, "hw.urdf", check=False)
    assert res.plan == plan and res.yaml == plan_text(plan, "hw.urdf")
    assert "# import notes:" in res.yaml and "#   link 'tool-tip' (0.2 kg) is merged into body 'l3'" in res.yaml


def test_the_shipped_panda_spec_is_the_urdf_panda_with_the_fingers_locked():
    """specs/panda.yaml against example-robot-data's URDF as Pinocchio reads it, the two finger joints
    locked at 0 (pinocchio.buildReducedModel): the same inverse dynamics at random states."""
    from ..conftest import SPECS
    urdf = pin.buildModelFromUrdf(str(shipped(SHIPPED["panda"])))
    fingers = [urdf.getJointId(n) for n in urdf.names if "finger" in n]
    reduced = pin.buildReducedModel(urdf, fingers, pin.neutral(urdf))
    model = Model(load_spec(SPECS / "panda.yaml"))
    assert [j.name for j in model.joints] == list(reduced.names)[1:]
    pm = model.to_pinocchio()
    rng = np.random.default_rng(11)
    for _ in range(30):
        q, dq, ddq = rng.uniform(-1.5, 1.5, size=(3, 7))
        tau_spec = pin.rnea(pm, pm.createData(), q, dq, ddq)
        tau_urdf = pin.rnea(reduced, reduced.createData(), q, dq, ddq)
        assert rel_err(tau_spec, tau_urdf) < 1e-9
