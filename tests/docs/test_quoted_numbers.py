"""The tables docs/simulation.md quotes from `make demo` are what the code produces now (issue 23,
item 7): every quoted row's scenario is simulated again, as the demo does, its table rendered by
the demo's renderer (vdcgen.sim.tables) and each number compared, within 5 % or one unit of its
last shown digit. A failure names the line, the row, the column and both figures; fix it with
`make demo && python -m vdcgen.sim.tables docs/simulation.md report`."""
from pathlib import Path

import pytest

from tests.conftest import ROOT, SPECS
from vdcgen.sim import tables
from vdcgen.sim.scenario import list_scenarios

DOC = ROOT / "docs" / "simulation.md"
BLOCKS = tables.blocks(DOC.read_text())


def test_the_page_quotes_the_demo_tables():
    """The rig's results and the paper's experiments, and the torque arms, are quoted blocks with
    rows, so the comparison below cannot pass on an empty page."""
    kinds = {(b["spec"], b["kind"]): len(b["table"]) - 2 for b in BLOCKS}
    assert kinds.get(("hydraulic_2dof", "results"), 0) >= 11
    assert kinds.get(("hydraulic_2dof", "paper"), 0) == 6
    assert kinds.get(("serial_6dof", "spec"), 0) >= 2 and kinds.get(("panda", "spec"), 0) >= 2


@pytest.fixture(scope="module")
def summaries(tmp_path_factory):
    """Every scenario the blocks quote, simulated once as the demo does (no figures)."""
    from vdcgen.sim.api import _simulate
    out, done = tmp_path_factory.mktemp("quoted"), {}
    for b in BLOCKS:
        spec = SPECS / f"{b['spec']}.yaml"
        shipped = set(list_scenarios(spec))
        for name in tables.block_scenarios(b):
            if name in shipped and (b["spec"], name) not in done:
                s = _simulate(spec, name, out / b["spec"] / name, lambda *_: None, plots=False)[1]
                done[(b["spec"], name)] = s
    return done


@pytest.mark.parametrize("block", BLOCKS, ids=[f"{b['spec']}-{b['kind']}-line{b['line']}" for b in BLOCKS])
def test_quoted_numbers_are_the_codes(block, summaries):
    by_name = {n: s for (spec, n), s in summaries.items() if spec == block["spec"]}
    rendered = tables.render(block, by_name)
    diffs = tables.differences(block["table"], rendered, key=2 if block["kind"] == "impedance" else 1)
    assert not diffs, (f"docs/simulation.md:{block['line']} ({block['spec']} {block['kind']}) drifted from the "
                       f"code; rerun make demo and python -m vdcgen.sim.tables docs/simulation.md report:\n  "
                       + "\n  ".join(diffs))


def test_differences_finds_what_drifted():
    """The comparison itself, on tables of known content: 4 % passes, 6 % fails, one unit of the last
    digit passes, a changed word or a missing row fails, the RT factor is ignored."""
    head = ["| scenario | err [mm] | state | RT factor |", "|---|---|---|---|"]
    code = head + ["| a | 100.0 / 2 | no (0.004) | 80.1 |", "| b | 0.3 | no (0.010) | 70.0 |"]
    assert tables.differences(head + ["| a | 104.0 / 2 | no (0.004) | 3.0 |", "| b | 0.4 | no (0.011) | 1 |"],
                              code) == []
    found = tables.differences(head + ["| a | 106.0 / 2 | yes (0.004) | 80.1 |"], code)
    assert any("'err [mm]': quotes 106, the code gives 100" in d for d in found)
    assert any("'state'" in d for d in found)
    assert any(d.startswith("b: the code renders this row") for d in found)
    assert tables.differences(["| scenario | other |", "|---|---|"], code)[0].startswith("the heading")
