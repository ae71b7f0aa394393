"""docs/equations.md holds every equation the code cites, with one tag style, and the map in
docs/architecture.md names code that carries each tag."""
import re
import subprocess

from ..conftest import ROOT

TAG = re.compile(r"\((?:P|E)-\d+\)")
EQUATIONS = ROOT / "docs" / "equations.md"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
MAP_HEADING = "## Where the equations live"


def _sources():
    return sorted((ROOT / "vdcgen").rglob("*.py"))


def _defined() -> set[str]:
    return set(TAG.findall(EQUATIONS.read_text(encoding="utf-8")))


def test_every_cited_tag_is_defined():
    defined = _defined()
    missing = {}
    for p in _sources():
        for tag in set(TAG.findall(p.read_text(encoding="utf-8"))) - defined:
            missing.setdefault(tag, []).append(str(p.relative_to(ROOT)))
    assert not missing, f"tags cited in vdcgen/ but not in docs/equations.md: {missing}"
    assert len(defined) >= 50


def test_one_tag_style():
    """(P-n) for the paper, (E-n) for docs/equations.md; no section references, no bare P-n."""
    bad = []
    for p in _sources():
        for k, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            if "equations.md §" in line or re.search(r"(?<![(\w])P-\d+", line):
                bad.append(f"{p.relative_to(ROOT)}:{k}: {line.strip()}")
    assert not bad, "\n".join(bad)


def _map_rows() -> list[tuple[list[str], list[str]]]:
    text = ARCHITECTURE.read_text(encoding="utf-8")
    assert MAP_HEADING in text, f"docs/architecture.md has no '{MAP_HEADING}' section"
    section = text.split(MAP_HEADING, 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2 or not TAG.search(cells[0]):
            continue
        files = re.findall(r"`([\w/]+\.py)", cells[1])
        rows.append((TAG.findall(cells[0]), files))
    return rows


def test_map_names_code_that_carries_the_tag():
    rows = _map_rows()
    assert len(rows) >= 20
    problems = []
    for tags, files in rows:
        if not files:
            problems.append(f"{tags}: the row names no file")
        for f in files:
            path = ROOT / "vdcgen" / f
            if not path.is_file():
                problems.append(f"{tags}: vdcgen/{f} does not exist")
                continue
            text = path.read_text(encoding="utf-8")
            if not any(t in text for t in tags):
                problems.append(f"{tags}: vdcgen/{f} cites none of them")
    assert not problems, "\n".join(problems)
    mapped = {t for tags, _ in rows for t in tags}
    cited = {t for p in _sources() for t in TAG.findall(p.read_text(encoding="utf-8"))}
    assert not cited - mapped, f"tags the code cites that the map does not place: {sorted(cited - mapped)}"


def test_nothing_points_outside_the_repository():
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True).stdout.split()
    outside = re.compile(r"\.\./shared|design/(equations|reference-rig)\.md")
    hits = [f for f in files if not f.startswith("generated/") and (ROOT / f).is_file()
            and outside.search((ROOT / f).read_text(encoding="utf-8", errors="replace"))]
    hits = [f for f in hits if f != "tests/docs/test_equations.py"]
    assert not hits, hits
