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
    assert kinds.get(("hydraulic_2dof", "impedance"), 0) >= 6          # impedance-1/2/3, x and y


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
    diffs = tables.differences(block["table"], rendered, key=tables.row_key(block["kind"]))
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


def test_differences_does_not_skip_a_cell_or_a_table():
    """A row with a cell missing or added, an exponent's last digit, an empty table: each is a
    difference (zip stopped at the shorter row, '3.5e-05' allowed ±0.1, an empty table raised)."""
    head = ["| scenario | a | b |", "|---|---|---|"]
    code = head + ["| r | 1.0 | 2.0 |"]
    assert any("2 cells" in d for d in tables.differences(head + ["| r | 1.0 |"], code))
    assert any("4 cells" in d for d in tables.differences(head + ["| r | 1.0 | 2.0 | 3.0 |"], code))
    exp = head + ["| r | 3.5e-05 | 1.1e+04 |"]
    assert tables.differences(exp, head + ["| r | 3.6e-05 | 1.2e+04 |"]) == []       # one unit of the last digit
    found = tables.differences(exp, head + ["| r | 9.0e-02 | 1.1e+04 |"])
    assert any("quotes 3.5e-05, the code gives 0.09" in d for d in found)
    assert tables.differences([], code) == ["the docs quote no table"]
    assert tables.differences(code, []) == ["the code renders no table"]
    assert tables.differences(head, head) == ["the docs quote the heading and no row"]


def _block_doc(tmp_path, rows):
    doc = tmp_path / "page.md"
    doc.write_text("text\n<!-- demo-table: hydraulic_2dof results -->\n" + "\n".join(rows) + "\n<!-- /demo-table -->\n")
    return doc


def test_updating_from_a_missing_report_keeps_the_docs_rows(tmp_path):
    """`python -m vdcgen.sim.tables DOC REPORT` with no REPORT, or a REPORT without a quoted row's
    summary, names what is missing in one line, exits 2 and leaves the page as it was (it used to
    rewrite every block to its bare heading and exit 0)."""
    import subprocess
    import sys
    quoted = next(b for b in BLOCKS if b["kind"] == "results")["table"][:3]
    doc = _block_doc(tmp_path, quoted)
    before = doc.read_text()
    for report in (tmp_path / "no-such-report", tmp_path):          # missing; present, no summaries
        p = subprocess.run([sys.executable, "-m", "vdcgen.sim.tables", str(doc), str(report)],
                           capture_output=True, text=True, cwd=ROOT)
        assert p.returncode == 2, p.stderr
        assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
        assert str(report) in p.stderr
        assert doc.read_text() == before
    name = tables._cells(quoted[2])[0]
    assert name in p.stderr and "summary.json" in p.stderr


def test_updating_from_the_demos_layout_writes_the_codes_tables(summaries, tmp_path):
    """The other way round: with every quoted scenario's summary.json where `make demo` writes it
    (the rig's at the top, another spec's under <spec>/), the page is rewritten to exactly the
    tables the code renders, row for row."""
    from vdcgen.sim.summary import json_text
    report = tmp_path / "report"
    for (spec, name), s in summaries.items():
        d = report / name if spec == "hydraulic_2dof" else report / spec / name
        d.mkdir(parents=True)
        (d / "summary.json").write_text(json_text(s))
    doc = tmp_path / "simulation.md"
    doc.write_text(DOC.read_text())
    assert tables.update(doc, report) == len(BLOCKS)
    for b in tables.blocks(doc.read_text()):
        by_name = {n: s for (spec, n), s in summaries.items() if spec == b["spec"]}
        assert b["table"] == tables.render(b, by_name)
