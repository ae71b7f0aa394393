"""contact.force_filter: a cutoff in Hz, or none (also null or 0) for no low-pass (issue 11, item 5)."""
from __future__ import annotations

from pathlib import Path

import pytest

from vdcgen.errors import SpecError
from vdcgen.spec import parse_spec

SPECS = Path(__file__).resolve().parents[2] / "specs"
GOOD = (SPECS / "hydraulic_2dof.yaml").read_text()
OLD = "force_filter: 0.4"


def with_filter(value: str) -> str:
    assert GOOD.count(OLD) == 1
    return GOOD.replace(OLD, f"force_filter: {value}")


@pytest.mark.parametrize("value", ["none", "null", "~", "0", "0.0", "'none'"])
def test_none_null_or_zero_is_no_filter(value):
    assert parse_spec(with_filter(value), "x.yaml").contact.force_filter is None


def test_a_cutoff_and_the_default():
    assert parse_spec(with_filter("2.5"), "x.yaml").contact.force_filter.cutoff == 2.5
    assert parse_spec(with_filter("1e3"), "x.yaml").contact.force_filter.cutoff == 1000.0
    absent = GOOD.replace("  " + OLD, "  # no filter")
    assert parse_spec(absent, "x.yaml").contact.force_filter is None      # schema default: none


@pytest.mark.parametrize("value, says", [
    ("-1", "must be > 0, got -1"),
    ("nonee", "did you mean 'none'?"),
    ("off", "YAML reads off / no / false as a boolean: write none"),
    ("true", "True is not allowed"),
    ("[0.4]", "is not allowed"),
    (".nan", "is nan"),
])
def test_bad_force_filter_names_the_key(value, says):
    with pytest.raises(SpecError) as e:
        parse_spec(with_filter(value), "x.yaml")
    assert e.value.path == "contact.force_filter" and e.value.file == "x.yaml"
    assert says in str(e.value)
    if "nan" not in value:
        assert "or none (also null or 0) for no filter" in str(e.value)
