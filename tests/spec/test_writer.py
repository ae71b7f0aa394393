"""vdcgen.spec.writer: the text reads back to the same data and the same Spec, deterministically."""
import dataclasses

import numpy as np
import pytest
import yaml

from tests.conftest import REFERENCE_SPECS
from vdcgen.spec import parse_spec
from vdcgen.spec.writer import spec_text
from vdcgen.spec.yaml_loader import load_yaml


def plain(spec):
    return dataclasses.replace(spec, file=None, lines={}, source_sha256="")


@pytest.mark.parametrize("path", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_reference_specs_survive_a_rewrite(path):
    text = path.read_text()
    data = yaml.safe_load(text)                    # merge keys resolved, plain data
    again = spec_text(data, header=["rewritten"])
    assert plain(parse_spec(again, "<rewritten>")) == plain(parse_spec(text, str(path)))
    assert spec_text(data, header=["rewritten"]) == again          # deterministic


def test_floats_read_back_exactly_and_names_stay_strings():
    rng = np.random.default_rng(0)
    values = list(rng.normal(size=20) * 10.0 ** rng.integers(-12, 12, size=20)) + [1e-300, 5e-324, 0.1, -0.0]
    data = {"name": "yes", "other": ["null", "1.5", "on", "~", "x"], "v": values,
            "part": {"vec": np.array(values[:3]), "n": 3}}
    back = load_yaml(spec_text(data), "<t>")
    assert back["name"] == "yes" and back["other"] == ["null", "1.5", "on", "~", "x"]
    assert [float(v) for v in back["v"]] == [float(v) for v in values]
    assert back["part"] == {"vec": [float(v) for v in values[:3]], "n": 3}


def test_layout_vectors_flow_parts_block_comments_kept():
    text = spec_text({"name": "r", "gravity": [0.0, 0.0, -9.81],
                      "bodies": [{"name": "b", "mass": 1.0, "inertia": {"ixx": 1.0, "iyy": 1.0, "izz": 1.0}}],
                      "actuators": [{"name": "a", "joint": "j", "type": "ideal"}]},
                     header=["head"], comments={"actuators": "one per joint"}, footer=["notes:", "  one"])
    assert text == ("# head\nname: r\ngravity: [0.0, 0.0, -9.81]\n\nbodies:\n  - name: b\n    mass: 1.0\n"
                    "    inertia: {ixx: 1.0, iyy: 1.0, izz: 1.0}\n\n# one per joint\nactuators:\n"
                    "  - {name: a, joint: j, type: ideal}\n\n# notes:\n#   one\n")
