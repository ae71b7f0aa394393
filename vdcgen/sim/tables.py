"""The report's tables, rendered from summaries: one renderer per table, used by `vdcgen demo` for
report/README.md and quoted verbatim in docs/simulation.md between markers

    <!-- demo-table: <spec> <kind> -->
    | ... |
    <!-- /demo-table -->

so that the docs' figures are the code's (`tests/docs/test_quoted_numbers.py` simulates each quoted
row again and compares every number; `python -m vdcgen.sim.tables docs/simulation.md report`
rewrites the blocks from a demo's output). Kinds: `results` (the rig's scenarios), `paper` (each of
the paper's experiments with every sensing variant beside the paper's figure), `spec` (another
spec's scenarios), `impedance` (the impedance its scenarios rendered, (E-64)).
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

# the paper's experiments and their figures (Figs. 5, 7-9)
EXPERIMENTS = {
    "impedance-1": "136 N (the estimate's), X < 4 mm",
    "impedance-2": "170 N (the estimate's), X < 4 mm",
    "impedance-3": "146 N (the estimate's), X < 4 mm",
    "collision-1s": "−0.52 m/s, ≈ −2.8 kN",
    "collision-3s": "−0.26 m/s, ≈ −2.8 kN",
    "collision-5s": "−0.18 m/s, ≈ −2.8 kN",
}
# the sensing variants of an experiment: (column heading, scenario-name suffix)
VARIANTS = (
    ("measured force", ""),
    ("estimated (E-26), the paper's", "-estimated"),
    ("estimated (E-31)", "-estimated-dynamic"),
    ("estimated_friction (E-63)", "-estimated-friction"),
)
TIMING = ("RT factor",)          # columns that are wall-clock figures: not compared


def fmt(v, scale=1.0, nd=1) -> str:
    return "—" if v is None else f"{v * scale:.{nd}f}"


def oscillation_cell(s: dict) -> str:
    """'no (0.005 / 7)' or '**yes, 29.1 Hz** (0.240 / 43)': vdcgen.sim.oscillation."""
    figures = f"({fmt(s.get('valve_hf_rms'), 1, 3)} / {fmt(s.get('force_hf_rms_N'), 1, 0)})"
    if s.get("oscillating"):
        return f"**yes, {s['oscillation_hz']:.1f} Hz** {figures}"
    return f"no {figures}"


def checks_cell(name: str, s: dict) -> str:
    from .api import target_checks
    return ", ".join(f"{lbl} {'✓' if ok else '✗'}" for lbl, ok in target_checks(name, s)) or "—"


def results_table(runs: list[tuple[str, dict]]) -> list[str]:
    """The rig's table: one row per scenario (name, summary)."""
    from .api import PAPER
    lines = ["| scenario | force | max X err [mm] | max Cart. err [mm] | collision speed [m/s] | peak Gf_y [N] "
             "| steady Gf_y [N] | overshoot / settle vs K_d·δ_d | max / rms dev. (P-40) [N] | the controller's force: "
             "max / rms dev. [N] | sat. frac | oscillating (HF rms valve / force [N]) | p range [MPa] | RT factor "
             "| targets | paper |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in runs:
        pr = s["pressure_range_Pa"]
        os_ = (f"{s['overshoot_frac'] * 100:+.0f} % / {s['settle_error_frac'] * 100:+.1f} %"
               if "settle_error_frac" in s else "—")
        lines.append(f"| {name} | {s['controller_force']} | {fmt(s['max_x_error_m'], 1e3)} | "
                     f"{fmt(s['max_cartesian_error_m'], 1e3)} | "
                     f"{fmt(s['collision_speed_mps'], 1, 2)} | {fmt(s['peak_contact_force_N'], 1, 0)} | "
                     f"{fmt(s['steady_contact_force_N'], 1, 0)} | {os_} | "
                     f"{fmt(s['max_force_deviation_N'], 1, 0)} / {fmt(s.get('rms_force_deviation_N'), 1, 0)} | "
                     f"{fmt(s.get('max_force_deviation_sensed_N'), 1, 0)} / "
                     f"{fmt(s.get('rms_force_deviation_sensed_N'), 1, 0)} | "
                     f"{s['valve_saturated_fraction']:.2f} | {oscillation_cell(s)} | "
                     f"{pr[0] / 1e6:.1f}–{pr[1] / 1e6:.1f} | {s['realtime_factor']:.1f} | {checks_cell(name, s)} | "
                     f"{PAPER.get(name, '')} |")
    return lines


def _variant_cell(experiment: str, s: dict | None) -> str:
    """An impedance case: 'the paper's metric / true force (P-40) max [N], X err [mm]'; a collision:
    'speed, overshoot / settle against the (P-30) equilibrium'; and whether it oscillates."""
    if s is None:
        return "—"
    if experiment.startswith("impedance"):
        cell = (f"{fmt(s.get('max_force_deviation_sensed_N'), 1, 0)} / {fmt(s.get('max_force_deviation_N'), 1, 0)} N, "
                f"{fmt(s['max_x_error_m'], 1e3)} mm")
    else:
        cell = (f"{fmt(s['collision_speed_mps'], 1, 2)} m/s, {s['overshoot_frac'] * 100:+.0f} % / "
                f"{s['settle_error_frac'] * 100:+.1f} %")
    return cell + (f", **oscillating {s['oscillation_hz']:.1f} Hz**" if s.get("oscillating") else "")


def paper_scenarios(available) -> list[str]:
    """The scenarios the paper table reads, of those `available`."""
    return [e + suffix for e in EXPERIMENTS for _, suffix in VARIANTS if e + suffix in available]


def paper_table(by_name: dict[str, dict]) -> list[str]:
    """Each of the paper's experiments: the paper's figure beside every sensing variant simulated
    (a variant no scenario is shipped for is left out). Impedance cells: the paper's metric (the
    force the controller used) / the true force's max (P-40) deviation, and the max X error;
    collision cells: the collision speed, the overshoot / settle error of the steady force."""
    variants = [(head, suffix) for head, suffix in VARIANTS if any(e + suffix in by_name for e in EXPERIMENTS)]
    lines = ["| experiment | paper | " + " | ".join(head for head, _ in variants) + " |",
             "|---|---|" + "---|" * len(variants)]
    for e, paper in EXPERIMENTS.items():
        if not any(e + suffix in by_name for _, suffix in variants):
            continue
        lines.append(f"| {e} | {paper} | " + " | ".join(_variant_cell(e, by_name.get(e + suffix))
                                                      for _, suffix in variants) + " |")
    return lines


PAPER_TABLE_NOTE = ("Impedance: the paper's metric (the force the controller used: the sensor's, or the estimate "
                    "from pressures, against (P-40)) / the true contact force's max deviation [N], and the max X "
                    "error. Collision: the speed at contact, the overshoot / settle error of the contact force "
                    "against the (P-30) equilibrium. Targets (issue 23): the paper's metric ≤ 136 / 170 / 146 N, "
                    "X < 4 mm, not oscillating; collisions within 10 %, peak < +50 %.")


def spec_table(runs: list[tuple[str, dict]]) -> list[str]:
    """Another spec's table: one row per scenario (name, summary)."""
    lines = ["| scenario | max pos. err [mm] | max orient. err [mrad] | max tangential err [mm] | steady Gf_n [N] "
             "| max / rms dev. (P-40) [N] | the controller's force: max / rms dev. [N] | dev. / steady | sat. frac "
             "| limit violations | oscillating (HF rms command / force [N]) | RT factor | targets |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in runs:
        steady = s.get("steady_contact_force_N")
        dev = s.get("max_force_deviation_N")
        pct = "—" if dev is None or not steady else f"{100 * dev / abs(steady):.2f} %"
        sat = s.get("effort_saturated_fraction") if s.get("effort_saturated_fraction") is not None \
            else s.get("valve_saturated_fraction")
        limits = ", ".join(f"{j} +{v['excursion'] * 1e3:.1f} mrad" for j, v in
                           (s.get("limit_violations") or {}).items()) or "none"
        lines.append(
            f"| {name} | {fmt(s['max_cartesian_error_m'], 1e3, 3)} | "
            f"{fmt(s.get('max_orientation_error_rad'), 1e3, 2)} | {fmt(s.get('max_tangential_error_m'), 1e3, 2)} | "
            f"{fmt(steady, 1, 1)} | {fmt(dev, 1, 2)} / {fmt(s.get('rms_force_deviation_N'), 1, 2)} | "
            f"{fmt(s.get('max_force_deviation_sensed_N'), 1, 2)} / {fmt(s.get('rms_force_deviation_sensed_N'), 1, 2)} | "
            f"{pct} | {fmt(sat, 1, 2)} | {limits} | {oscillation_cell(s)} | {fmt(s['realtime_factor'], 1, 1)} | "
            f"{checks_cell(name, s)} |")
    return lines


def rendered_impedance_table(summaries) -> list[str]:
    """The report's table of the impedance each run rendered in contact (summary.json
    `rendered_impedance`, (E-64)): one row per task axis of every run with a contact window."""
    def cell(v, ref=None):
        if v is None:
            return "—"
        return f"{v:.3g}" + (f" ({100 * (v / ref - 1):+.0f} %)" if ref else "")
    rows = []
    for s in summaries:
        for axis, r in (s.get("rendered_impedance") or {}).items():
            if r.get("reason") == "no contact window":
                continue
            why = r.get("reason") or " ".join(w for w in (r.get("note"), r.get("reason_M")) if w)
            rows.append(f"| {s['scenario']} | {axis} | {cell(r['K'], r['K_d'])} | {r['K_d']:.3g} | "
                        f"{cell(r['D'], r['D_expected'])} | {r['D_expected']:.3g} | {cell(r['M'])} | "
                        f"{r['M_expected']:.3g} | {cell(r['fit_rms_N'])} | {r['samples']} | {why} |")
    if not rows:
        return []
    return ["Rendered impedance in contact (summary.json `rendered_impedance`, (E-64)): K, D, M fitted by least "
            "squares to Gf − Gf_d = K e + D ė + M ë over the (P-40) window, against the design (D and M as the "
            "force filter renders them at low frequency); a fit more than 20 % off says why "
            "(docs/simulation.md, Rendered impedance).", "",
            "| scenario | axis | K fitted | K_d | D fitted | D expected | M fitted | M expected | fit rms | samples "
            "| why not |", "|---|---|---|---|---|---|---|---|---|---|---|", *rows, ""]


# ---- the docs' quoted blocks ----------------------------------------------------------------

BLOCK = re.compile(r"^<!-- demo-table: (\S+) (results|paper|spec|impedance) -->$")
END = "<!-- /demo-table -->"
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def blocks(text: str) -> list[dict]:
    """Every quoted block of a docs page: its spec, kind, first line number (1-based), table lines."""
    out, lines = [], text.splitlines()
    i = 0
    while i < len(lines):
        m = BLOCK.match(lines[i].strip())
        if m:
            j = next((k for k in range(i + 1, len(lines)) if lines[k].strip() == END), None)
            if j is None:
                raise ValueError(f"line {i + 1}: '{lines[i].strip()}' has no '{END}'")
            out.append({"spec": m.group(1), "kind": m.group(2), "line": i + 2, "end": j,
                        "table": [ln for ln in lines[i + 1:j] if ln.startswith("|")]})
            i = j
        i += 1
    return out


def _cells(row: str) -> list[str]:
    return [c.strip() for c in row.strip().strip("|").split("|")]


def block_scenarios(block: dict) -> list[str]:
    """The scenarios a block quotes: its rows' first cells (for `paper`, every variant of its experiments)."""
    names = [_cells(r)[0] for r in block["table"][2:]]
    if block["kind"] == "paper":
        return [e + suffix for e in names for _, suffix in VARIANTS]
    return list(dict.fromkeys(names))


def render(block: dict, by_name: dict[str, dict], names=None) -> list[str]:
    """The block's table as the code renders it from the summaries `by_name` (its rows' scenarios,
    or `names`; the missing ones left out)."""
    names = [n for n in (names or block_scenarios(block)) if n in by_name]
    if block["kind"] == "paper":
        return paper_table(by_name)
    if block["kind"] == "impedance":
        return [ln for ln in rendered_impedance_table(by_name[n] for n in names) if ln.startswith("|")]
    rows = [(n, by_name[n]) for n in names]
    return results_table(rows) if block["kind"] == "results" else spec_table(rows)


def _numbers(cell: str) -> tuple[list[float], list[float], str]:
    """A cell's numbers, one unit of the last digit each is shown with ('3.5e-05': 1e-06), and its
    text with the numbers taken out."""
    cell = cell.replace("−", "-").replace("×", "")
    nums = NUMBER.findall(cell)
    units = []
    for n in nums:
        mantissa, _, exponent = n.lower().partition("e")
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        units.append(10.0 ** (int(exponent or 0) - decimals))
    return [float(n) for n in nums], units, NUMBER.sub("#", cell)


def row_key(kind: str) -> int:
    """How many leading cells name a row of a block of `kind` (the impedance table: scenario, axis)."""
    return 2 if kind == "impedance" else 1


def differences(quoted: list[str], rendered: list[str], rel: float = 0.05, key: int = 1) -> list[str]:
    """What differs between a quoted table and the code's: a number by more than `rel` (or one unit
    of its last shown digit, whichever is larger), any text, a missing row, cell or column, a table
    without rows. Rows are matched by their first `key` cells; timing columns (`TIMING`) are not
    compared."""
    if not quoted:
        return ["the docs quote no table"]
    if not rendered:
        return ["the code renders no table"]
    head_q, head_r = _cells(quoted[0]), _cells(rendered[0])
    if head_q != head_r:
        return [f"the heading is not the code's: '{quoted[0]}' (the code: '{rendered[0]}')"]
    if len(quoted) <= 2:
        return ["the docs quote the heading and no row"]
    out = []
    skip = {k for k, h in enumerate(head_q) if any(t in h for t in TIMING)}
    rows_r = {" ".join(_cells(r)[:key]): _cells(r) for r in rendered[2:]}
    for row in quoted[2:]:
        q = _cells(row)
        name = " ".join(q[:key])
        r = rows_r.get(name)
        if r is None:
            out.append(f"{name}: the code renders no such row")
            continue
        if len(q) != len(head_q) or len(r) != len(head_q):
            out.append(f"{name}: the docs' row has {len(q)} cells, the code's {len(r)}, the heading {len(head_q)}")
            continue
        for k, (a, b) in enumerate(zip(q, r)):
            if k in skip:
                continue
            na, ua, ta = _numbers(a)
            nb, _, tb = _numbers(b)
            if ta != tb or len(na) != len(nb):
                out.append(f"{name}, '{head_q[k]}': quotes '{a}', the code gives '{b}'")
                continue
            for x, u, y in zip(na, ua, nb):
                if abs(x - y) > max(rel * abs(y), u) * (1 + 1e-9):
                    out.append(f"{name}, '{head_q[k]}': quotes {x:g}, the code gives {y:g} ('{b}')")
    missing = set(rows_r) - {" ".join(_cells(r)[:key]) for r in quoted[2:]}
    out += [f"{n}: the code renders this row, the docs do not quote it" for n in sorted(missing)]
    return out


def summaries(report: Path, spec: str, names) -> dict[str, dict]:
    """The summaries a demo wrote for `spec` (the rig's at the top level, another's under <spec>/)."""
    out = {}
    for n in names:
        for p in (report / n / "summary.json", report / spec / n / "summary.json"):
            if p.is_file():
                out[n] = json.loads(p.read_text())
                break
    return out


def _report_scenarios(report: Path, spec: str, rig: str) -> list[str]:
    base = report if spec == rig else report / spec
    return sorted(p.parent.name for p in base.glob("*/summary.json"))


class MissingSummaries(ValueError):
    """A block's quoted rows (or, for `paper`, sensing variants) have no summary in the report."""


def _lost(block: dict, table: list[str]) -> list[str]:
    """What `table` would drop of what the block quotes: its rows, and a paper block's variant columns."""
    key = row_key(block["kind"])
    have = {" ".join(_cells(r)[:key]) for r in table[2:]}
    lost = [n for n in dict.fromkeys(" ".join(_cells(r)[:key]) for r in block["table"][2:]) if n not in have]
    if block["kind"] == "paper" and block["table"]:
        head = set(_cells(table[0])) if table else set()
        lost += [f"the column '{h}'" for h in _cells(block["table"][0]) if h not in head]
    return lost


def update(doc: Path, report: Path, rig: str = "hydraulic_2dof") -> int:
    """Rewrite every quoted block of `doc` from the demo output in `report`; returns how many.
    Raises MissingSummaries, writing nothing, when `report` is not a directory or lacks the summary
    of a quoted row: a missing summary never deletes the docs' rows (a row the demo no longer makes
    is removed from the page by hand)."""
    from ..output_paths import atomic_write
    if not report.is_dir():
        raise MissingSummaries(f"{report}: no such directory (make demo writes it); {doc} left as it was")
    lines = doc.read_text().splitlines()
    found = blocks("\n".join(lines))
    for b in reversed(found):
        names = block_scenarios(b) or _report_scenarios(report, b["spec"], rig)   # an empty block: all
        by_name = summaries(report, "" if b["spec"] == rig else b["spec"], names)
        table = render(b, by_name, names)
        lost = _lost(b, table) if table else ["every row"]
        if lost:
            raise MissingSummaries(f"{doc}:{b['line']} ({b['spec']} {b['kind']}): {report} has no summary.json for "
                                   f"{', '.join(lost)}; {doc} left as it was")
        lines[b["line"] - 1:b["end"]] = table
    atomic_write(doc, "\n".join(lines) + "\n")
    return len(found)


if __name__ == "__main__":                   # python -m vdcgen.sim.tables DOC REPORT
    if len(sys.argv) != 3:
        sys.exit("usage: python -m vdcgen.sim.tables docs/simulation.md report")
    try:
        n = update(Path(sys.argv[1]), Path(sys.argv[2]))
    except (MissingSummaries, ValueError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    print(f"rewrote {n} blocks of {sys.argv[1]}")
