"""Static analysis of the C vdcgen writes by hand (issue 25): cppcheck with its MISRA C 2012 addon and
gcc -fanalyzer (vdcgen/emit/lint.py) find nothing in the typed API, the example, the FMU's wrapper,
the Cortex-M4F start-up and the closed loop beyond the documented deviations
(vdcgen/emit/deviations.toml), and every deviation is still needed.

Analysed: the double build of every shipped spec, the float build and the FMU's wrapper of the rig
(cppcheck's addon takes about 1 s a file: the float text differs from the double one in its
literals and its type, the wrapper across specs in its variables only); `make analyse` runs all of
them (every spec in double and float, each with its FMU's wrapper)."""
from __future__ import annotations

import shutil

import pytest

from vdcgen.emit import lint

from .conftest import FLOAT_SPECS

WHY = lint.missing()
pytestmark = pytest.mark.skipif(WHY is not None, reason=f"static analysis: {WHY}")

FMU_SPEC = FLOAT_SPEC = FLOAT_SPECS[0]          # the rig


@pytest.fixture(scope="module")
def reports(emitted, float_emitted):
    """{build: lint.Report}: every shipped spec's double build (the rig's with its FMU's wrapper),
    the rig's float build with its float FMU's wrapper, and vdcgen's own start-up and closed loop."""
    out = {"startup.c, closed_loop.c": lint.analyse_shipped()}
    for name, (model, d) in emitted.items():
        out[name] = lint.analyse_directory(d, lint.fmu_wrapper_source(model) if name == FMU_SPEC else None)
    model, d = float_emitted[FLOAT_SPEC]
    out[f"{FLOAT_SPEC} (float)"] = lint.analyse_directory(d, lint.fmu_wrapper_source(model, "float"))
    return out


def test_no_finding_beyond_the_deviations(reports):
    devs = lint.deviations()
    new = [f"{build}: {f}" for build, r in reports.items() for f in r.split(devs)[1]]
    assert not new, "new findings (fix them, or deviate in vdcgen/emit/deviations.toml with a reason):\n" + \
        "\n".join(new)


def test_every_deviation_and_pending_fix_matches_a_finding(reports):
    """Each (rule, part) a deviation allows, and each pending fix, is still found somewhere: an
    entry that matches nothing is too wide, or done."""
    findings = [f for r in reports.values() for f in r.findings]
    unused = [f"deviation {d.rule} in {p}" for d in lint.deviations() for p in d.parts
              if not any(f.rule == d.rule and f.part == p for f in findings)]
    assert not unused, "\n".join(unused)


def test_no_mandatory_rule_is_deviated_and_each_has_a_reason():
    for d in lint.deviations():
        assert d.category in ("advisory", "required", "cppcheck", "gcc") and len(d.reason) > 40, d


def test_a_finding_in_the_typed_api_is_reported_at_its_line_and_none_in_casadis_part(emitted, tmp_path):
    """Seeded: a function with a goto (MISRA 15.1) and a null dereference (gcc's analyzer) in the
    typed API of NAME.c is reported at its lines; the same function at the end of CasADi's part of
    NAME.c, and an unused macro among CasADi's prototypes in NAME.h, are not analysed."""
    name = FMU_SPEC
    d = tmp_path / name
    shutil.copytree(emitted[name][1], d)
    c, h = d / f"{name}.c", d / f"{name}.h"

    def seeded(fn: str) -> list[str]:
        return [f"int {fn}(int n);", f"int {fn}(int n) {{", "  int* p = (int*)0;", "  if (n > 0) { goto done; }",
                "  n = *p;", "done:", "  return n;", "}"]
    lines = c.read_text().splitlines()
    start = lines.index(lint.TYPED_API)
    casadi = seeded("vdcgen_seeded_in_casadi")
    c.write_text("\n".join(lines[:start] + casadi + [lint.TYPED_API] + seeded("vdcgen_seeded") + lines[start + 1:]) + "\n")
    marker = start + len(casadi) + 1                        # the 1-based line of the typed API's marker
    hl = h.read_text().splitlines()
    k = next(i for i, ln in enumerate(hl) if ln.startswith("int ") and ln.endswith("int mem);"))
    h.write_text("\n".join(hl[:k] + ["#define VDCGEN_SEEDED_UNUSED 1"] + hl[k:]) + "\n")
    found = {(f.part, f.rule, f.line) for f in lint.analyse_directory(d).findings}
    assert ("NAME.c", "misra-c2012-15.1", marker + 4) in found, sorted(found)
    assert ("NAME.c", "-Wanalyzer-null-dereference", marker + 5) in found, sorted(found)
    assert not any(p == "NAME.c" and ln < marker for p, _, ln in found), sorted(found)
    assert not any(p == "NAME.h" and ln == k + 1 for p, _, ln in found), sorted(found)
