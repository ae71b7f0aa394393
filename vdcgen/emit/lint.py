"""Static analysis of the C vdcgen writes by hand (issue 25): cppcheck with its MISRA C 2012 addon,
and gcc's -fanalyzer, over the typed API, the example, the FMU's wrapper, the Cortex-M4F start-up
and the simulator's closed loop; never over CasADi's generated numeric code.

Every file is analysed as a copy, at its own lines, by its part's name (NAME: the spec's name):

  NAME.c, NAME_diagnostics.c   the section from `/* ---- typed API (vdcgen) ---- */` (TYPED_API) on;
                               every line before it is blank but CasADi's `#include <...>` lines
                               (the declarations the section takes from CasADi's part of the unit,
                               such as INFINITY)
  NAME.h                       as the units include it: its banner and guard, and from the
                               workspace's comment (WORKSPACE) on; of CasADi's prototypes between
                               them only the preprocessor lines and the entry points the typed API
                               calls are kept, and no finding there counts (`Report.outside`)
  example_main.c, fmu_wrapper.c, startup.c, closed_loop.c      the whole file

A finding is either a deviation of `deviations.toml` (a rule, the parts it is allowed in, the
reason) or new. Neither tool says when it checked nothing (cppcheck runs its addon silently, and a
failed addon reports no finding): so every C copy ends in a canary, a function with a goto and a
double free, and a file whose canary either tool does not report fails the run ("not checked")
instead of passing. The canary's own findings are dropped.

`python -m vdcgen.emit.lint` (`make analyse`) emits every shipped spec in double and float into
build/analyse/ and analyses each, with its FMU's wrapper, and startup.c and closed_loop.c: exit 1 on
a new finding (docs/c-api.md, Static analysis).
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
from dataclasses import dataclass, field
from fnmatch import fnmatch
from functools import cache
from pathlib import Path

from ..errors import InternalError

TYPED_API = "/* ---- typed API (vdcgen) ---- */"                        # NAME.c, NAME_diagnostics.c
WORKSPACE = "/* Workspace large enough for every function in this file. */"   # NAME.h's typed part
DEVIATIONS = Path(__file__).with_name("deviations.toml")
PACKAGE = Path(__file__).resolve().parent.parent
STARTUP = PACKAGE / "emit" / "boards" / "mps2_an386" / "startup.c"
CLOSED_LOOP = PACKAGE / "sim" / "closed_loop.c"      # the simulator's loop (read as a file, not imported)

CPPCHECK = ("--std=c99", "--enable=all", "--inconclusive",
            # cppcheck reads no system header by design (its std.cfg knows libc): not a finding
            "--suppress=missingIncludeSystem",
            # the FMU's binary is linux64: the wrapper's _WIN32 branch (__declspec) is not checked
            "-U_WIN32",
            # the addon in this interpreter (a pyenv shim of python3 doubles the time)
            f"--addon-python={sys.executable}",
            "--template={file}\x1f{line}\x1f{id}\x1f{severity}\x1f{message}")
ANALYZER = ("-std=c99", "-fanalyzer", "-Wall", "-Wextra", "-pedantic", "-fdiagnostics-plain-output")
# the Cortex-M4F start-up as targets.py builds it (its inline assembly is not assembled: -S)
M4F = ("-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb")

# the canary, appended to every C copy: each tool must report it in each file
_CANARY = """
#include <stdlib.h>
int vdcgen_lint_canary_{0}(int n);
int vdcgen_lint_canary_{0}(int n) {{
  char* p = (char*)malloc(4u);
  if (p == NULL) {{ goto done; }}
  free(p);
  if (n > 0) {{ free(p); }}
done:
  return n;
}}
"""
_CANARY_CPPCHECK = "misra-c2012-15.1"          # the goto: the addon ran on the file
_CANARY_GCC = "-Wanalyzer-double-free"         # the analyzer ran on it


@dataclass(frozen=True)
class Finding:
    tool: str         # "cppcheck" or "<compiler> -fanalyzer"
    part: str         # the part's name (NAME.c, NAME.h, example_main.c, ...): see the module's doc
    line: int
    rule: str         # cppcheck's id (misra-c2012-15.5, ctuuninitvar) or gcc's warning option
    message: str
    path: str = ""    # the file as the tool named it (a copy's)

    def __str__(self) -> str:
        return f"{Path(self.path).name or self.part}:{self.line}: {self.tool} {self.rule}: {self.message}"


@dataclass(frozen=True)
class Deviation:
    rule: str
    parts: tuple[str, ...]     # part names
    category: str              # MISRA's (required, advisory), or the tool's own check ("cppcheck")
    reason: str

    def covers(self, f: Finding) -> bool:
        return f.rule == self.rule and any(fnmatch(f.part, p) for p in self.parts)


def deviations(path: Path = DEVIATIONS) -> list[Deviation]:
    """The documented deviations: every entry a rule, the parts it applies to and the reason."""
    doc = tomllib.loads(Path(path).read_text())
    out = []
    for i, d in enumerate(doc.get("deviation", [])):
        missing_keys = [k for k in ("rule", "parts", "category", "reason") if not d.get(k)]
        if missing_keys:
            raise InternalError(f"{path}: deviation {i + 1} ({d.get('rule', '?')}) has no {', '.join(missing_keys)}")
        if d["category"] == "mandatory":
            raise InternalError(f"{path}: {d['rule']} is a mandatory rule: MISRA allows no deviation from it")
        out.append(Deviation(d["rule"], tuple(d["parts"]), d["category"], " ".join(d["reason"].split())))
    return out


@dataclass
class Part:
    """One file a tool reads: `name` its part's name, `path` the copy, `lines` its hand-written
    lines (1-based, as in the original), `canary` the canary's lines (C files), `compiler` and
    `flags` the analyzer's."""
    name: str
    path: Path
    lines: list[range]
    canary: range | None = None
    compiler: str = "gcc"
    flags: tuple[str, ...] = ()


@dataclass
class Report:
    findings: list[Finding] = field(default_factory=list)     # every finding in a hand-written line
    outside: int = 0                                           # those in CasADi's part, dropped

    def split(self, devs: list[Deviation]) -> tuple[list[Finding], list[Finding]]:
        """(deviated, new) findings."""
        dev = [f for f in self.findings if any(d.covers(f) for d in devs)]
        return dev, [f for f in self.findings if f not in dev]

    def by_rule(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for f in self.findings:
            out[f.rule] = out.get(f.rule, 0) + 1
        return dict(sorted(out.items(), key=lambda kv: _rule_key(kv[0])))

    def extend(self, other: "Report") -> None:
        self.findings += [f for f in other.findings if f not in self.findings]
        self.outside += other.outside


def _rule_key(rule: str):
    m = re.fullmatch(r"misra-c2012-(\d+)\.(\d+)", rule)
    return (0, int(m.group(1)), int(m.group(2)), "") if m else (1, 0, 0, rule)


def missing() -> str | None:
    """Why the analysis cannot run here (None: it can)."""
    if shutil.which("cppcheck") is None:
        return "cppcheck not found (Debian: apt-get install cppcheck; tools/install-targets)"
    if shutil.which("gcc") is None:
        return "gcc not found"
    r = subprocess.run(["gcc", "-fanalyzer", "-x", "c", "-c", "-", "-o", "/dev/null"], input="", text=True,
                       capture_output=True)
    if r.returncode != 0:
        return f"gcc has no -fanalyzer (gcc 10 or later): {r.stderr.strip()[:200]}"
    return None


@cache
def versions() -> dict[str, str]:
    """The analysers' versions."""
    def version(cmd: str) -> str:
        return subprocess.run([cmd, "-dumpfullversion"], capture_output=True, text=True).stdout.strip()
    out = {"cppcheck": subprocess.run(["cppcheck", "--version"], capture_output=True, text=True).stdout.strip(),
           "gcc": f"gcc {version('gcc')}"}
    if shutil.which("arm-none-eabi-gcc"):
        out["arm-none-eabi-gcc"] = f"arm-none-eabi-gcc {version('arm-none-eabi-gcc')}"
    return out


# ---- the parts ----

def _marker_line(lines: list[str], marker: str, path: Path) -> int:
    """The 1-based line of `marker` in `lines`; a file without it is not analysed: an error."""
    try:
        return lines.index(marker) + 1
    except ValueError:
        raise InternalError(f"{path}: no line {marker!r}: its hand-written part is unknown, not checked") from None


def _c_copy(name: str, text: str, tmp: Path, filename: str, lines: list[range] | None = None, **tool) -> Part:
    """The C `text` written as tmp/filename with a canary after its last line."""
    n = len(text.splitlines())
    canary = _CANARY.format(re.sub(r"\W", "_", filename))
    (tmp / filename).write_text(text.rstrip("\n") + "\n" + canary)
    return Part(name, tmp / filename, lines or [range(1, n + 1)], range(n + 1, n + 1 + len(canary.splitlines())),
                **tool)


def _typed_section(src: Path, tmp: Path, name: str) -> Part:
    """The copy of `src` that holds only its typed API and CasADi's #include <...> lines."""
    lines = src.read_text().splitlines()
    start = _marker_line(lines, TYPED_API, src)
    keep = [ln if (i + 1 >= start or ln.startswith("#include <")) else "" for i, ln in enumerate(lines)]
    return _c_copy(name, "\n".join(keep), tmp, src.name, [range(start, len(lines) + 1)])


_ENTRY = re.compile(r"^int \w+\(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, casadi_real\* w, int mem\);$")


def _header(h: Path, tmp: Path) -> Part:
    """The copy of NAME.h: its hand-written lines (the banner and guard, and from WORKSPACE on) as
    they are; of CasADi's part between them the preprocessor lines and the entry points (what the
    typed API calls), the rest blank (its declarations are CasADi's, and cppcheck's addon takes a
    fifth less time without them)."""
    lines = h.read_text().splitlines()
    guard = next((i + 1 for i, ln in enumerate(lines) if ln.startswith("#define ") and ln.endswith("_H")), None)
    if guard is None:
        raise InternalError(f"{h}: no include guard: its hand-written part is unknown, not checked")
    typed = _marker_line(lines, WORKSPACE, h)
    keep = [ln if not guard <= i + 1 < typed or (ln.startswith("#") and "_SZ_" not in ln) or _ENTRY.match(ln) else ""
            for i, ln in enumerate(lines)]
    (tmp / h.name).write_text("\n".join(keep) + "\n")
    return Part("NAME.h", tmp / h.name, [range(1, guard + 1), range(typed, len(lines) + 1)])


def directory_parts(d: Path, tmp: Path, fmu_wrapper: str | None = None) -> list[Part]:
    """The hand-written parts of the emitted directory `d`, their copies written in `tmp`; with
    `fmu_wrapper`, the FMU's wrapper too (its source: `fmu_wrapper_source`)."""
    from .manifest import c_sources
    name = json.loads((d / "manifest.json").read_text())["spec"]["name"]
    typed = {f"{name}.c": "NAME.c", f"{name}_diagnostics.c": "NAME_diagnostics.c"}
    parts = [_typed_section(src, tmp, typed[src.name]) for src in c_sources(d) if src.name in typed]
    parts.append(_header(d / f"{name}.h", tmp))
    parts.append(_c_copy("example_main.c", (d / "example_main.c").read_text(), tmp, "example_main.c"))
    if fmu_wrapper is not None:
        parts.append(_c_copy("fmu_wrapper.c", fmu_wrapper, tmp, "fmu_wrapper.c"))
    return parts


def shipped_parts(tmp: Path) -> list[Part]:
    """The hand-written C vdcgen ships itself: the M4F start-up (analysed by arm-none-eabi-gcc
    where it is installed) and the closed loop; their copies written in `tmp`."""
    arm = shutil.which("arm-none-eabi-gcc") is not None
    return [_c_copy("startup.c", STARTUP.read_text(), tmp, "startup.c", compiler="arm-none-eabi-gcc" if arm else "gcc",
                    flags=M4F if arm else ()),
            _c_copy("closed_loop.c", CLOSED_LOOP.read_text(), tmp, "closed_loop.c")]


def fmu_wrapper_source(model, real: str = "double") -> str:
    """fmu_wrapper.c of `vdcgen export-fmu` for `model` (its step in `real`), as export_fmu writes
    it, without building the FMU."""
    from .fmu import fmu_wrapper
    return fmu_wrapper(model, real)[1]


# ---- the tools ----

def _sort(parts: list[Part], tool: str, path: str, line: int, rule: str, msg: str, report: Report,
          canaries: set[str]) -> None:
    """Files one tool's finding: the canary's, a hand-written line's, or CasADi's (outside)."""
    part = next((p for p in parts if Path(path).resolve() == p.path.resolve()), None)
    if part is None:
        raise InternalError(f"{tool}: a finding in {path}, no part of the analysis: {rule} {msg}")
    if part.canary is not None and line in part.canary:
        if rule in (_CANARY_CPPCHECK, _CANARY_GCC):
            canaries.add(str(part.path))
        return
    if not any(line in r for r in part.lines):
        report.outside += 1
        return
    f = Finding(tool, part.name, line, rule, msg, path)
    if f not in report.findings:
        report.findings.append(f)


def _unchecked(tool: str, parts: list[Part], canaries: set[str], detail: str) -> None:
    silent = [p.name for p in parts if p.canary is not None and str(p.path) not in canaries]
    if silent:
        raise InternalError(f"{tool} did not report the canary in {', '.join(silent)}: not checked\n{detail[-2000:]}")


def _misra_addon(tmp: Path) -> Path:
    """The addon's configuration: MISRA's addon with a text per rule ("MISRA C 2012 rule N.M"; the
    standard's texts are not free to ship). Without texts every finding has the same message, and
    cppcheck shows one finding per line and message: a second rule on the same line was lost."""
    texts = ["Appendix A Summary of guidelines"]
    texts += [ln for a in range(1, 23) for b in range(1, 26) for ln in (f"Rule {a}.{b}", f"MISRA C 2012 rule {a}.{b}")]
    (tmp / "misra-rules.txt").write_text("\n".join(texts) + "\n")
    (tmp / "misra.json").write_text(json.dumps({"script": "misra.py", "args": [f"--rule-texts={tmp / 'misra-rules.txt'}"]}))
    return tmp / "misra.json"


def run_cppcheck(parts: list[Part], tmp: Path) -> Report:
    """cppcheck with the MISRA addon over the C files of `parts` at once (a header's findings come
    with the units that include it)."""
    cmd = ["cppcheck", *CPPCHECK, f"--addon={_misra_addon(tmp)}", f"-I{tmp}",
           *(str(p.path) for p in parts if p.path.suffix == ".c")]
    r = subprocess.run(cmd, capture_output=True, text=True)
    report, canaries = Report(), set()
    for ln in r.stderr.splitlines():
        fields = ln.split("\x1f")
        if len(fields) != 5:
            if ln.strip():
                raise InternalError(f"cppcheck: unexpected output {ln!r}: not checked")
            continue
        path, line, rule, _, msg = fields
        if rule != "unmatchedSuppression":
            _sort(parts, "cppcheck", path, int(line or 0), rule, msg, report, canaries)
    if r.returncode != 0 or "Bailing out" in r.stdout:
        raise InternalError(f"cppcheck failed (exit {r.returncode}): not checked\n{r.stdout[-2000:]}")
    _unchecked("cppcheck's MISRA addon", parts, canaries, r.stdout)
    return report


_GCC_LINE = re.compile(r"^(?P<path>[^:\n]+):(?P<line>\d+):(?:\d+:)? (?P<kind>warning|error): (?P<msg>.*?)"
                       r"(?: \[(?P<opt>-W[\w=+-]+)\])?$")


def run_analyzer(parts: list[Part], tmp: Path) -> Report:
    """gcc -fanalyzer over each C file of `parts` (a unit of its own), with -Wall -Wextra
    -pedantic: every warning a finding; a file that does not compile is an error."""
    report, canaries = Report(), set()
    for p in parts:
        if p.path.suffix != ".c":
            continue
        r = subprocess.run([p.compiler, *ANALYZER, *p.flags, f"-I{tmp}", "-S", str(p.path), "-o", "/dev/null"],
                           capture_output=True, text=True)
        tool = f"{p.compiler} -fanalyzer"
        for ln in r.stderr.splitlines():
            m = _GCC_LINE.match(ln)
            if m is None:
                continue
            if m["kind"] == "error":
                raise InternalError(f"{tool}: {p.name} does not compile: {ln}: not checked")
            _sort(parts, tool, m["path"], int(m["line"]), m["opt"] or "warning", m["msg"], report, canaries)
        if r.returncode != 0:
            raise InternalError(f"{tool} failed on {p.name} (exit {r.returncode}): not checked\n{r.stderr[-2000:]}")
        _unchecked(tool, [p], canaries, r.stderr)
    return report


def analyse(parts: list[Part], tmp: Path) -> Report:
    """Both analysers over `parts` (copies in `tmp`): every finding in a hand-written line."""
    report = run_cppcheck(parts, tmp)
    report.extend(run_analyzer(parts, tmp))
    return report


def analyse_directory(d: Path, fmu_wrapper: str | None = None) -> Report:
    """Both analysers over the hand-written parts of the emitted directory `d` (and over the FMU's
    wrapper, the source text `fmu_wrapper`, against `d`'s header)."""
    with tempfile.TemporaryDirectory(prefix="vdcgen-lint-") as tmp:
        return analyse(directory_parts(Path(d), Path(tmp), fmu_wrapper), Path(tmp))


def analyse_shipped() -> Report:
    """Both analysers over startup.c and closed_loop.c."""
    with tempfile.TemporaryDirectory(prefix="vdcgen-lint-") as tmp:
        return analyse(shipped_parts(Path(tmp)), Path(tmp))


# ---- the command ----

def main(argv: list[str] | None = None) -> int:
    """`make analyse`: 0 when every finding is a deviation, 1 on a new one or a file not checked,
    2 on bad input (one line)."""
    from ..errors import VdcgenError
    try:
        return _main(argv)
    except VdcgenError as e:
        print(f"analyse: {e}", file=sys.stderr)
        return e.exit_code


def _main(argv: list[str] | None) -> int:
    import argparse
    ap = argparse.ArgumentParser(prog="python -m vdcgen.emit.lint", description=__doc__.split("\n\n")[0])
    ap.add_argument("specs", nargs="*", help="specs to emit and analyse (default: every shipped spec)")
    ap.add_argument("--out", type=Path, default=Path("build/analyse"), help="where the emitted directories go")
    ap.add_argument("--dir", type=Path, action="append", default=[], help="an emitted directory to analyse as it is")
    a = ap.parse_args(argv)
    why = missing()
    if why:
        print(f"analyse: {why}", file=sys.stderr)
        return 2
    from .. import load
    from ..errors import SpecError
    from ..resources import SPECS_DIR, shipped_names, spec_file
    from .config import EmitConfig
    from .writer import write_directory
    for d in a.dir:
        if not (d / "manifest.json").is_file():
            raise SpecError(str(d), "--dir", "no manifest.json here", "a directory `vdcgen compile` wrote")
    specs = [spec_file(s) for s in a.specs] if a.specs or a.dir else [SPECS_DIR / f"{n}.yaml" for n in shipped_names()]
    devs = deviations()
    print("; ".join(versions().values()))
    total, new = Report(), []

    def one(label: str, report: Report) -> None:
        dev, n = report.split(devs)
        counts = ", ".join(f"{r} {k}" for r, k in report.by_rule().items()) or "none"
        print(f"{label}: {len(report.findings)} findings ({counts}): {len(dev)} deviations, {len(n)} new"
              + (f"; {report.outside} in CasADi's part of the header, not counted" if report.outside else ""))
        for f in n:
            print(f"  new: {f}")
        total.extend(report)
        new.extend(n)

    one("startup.c, closed_loop.c", analyse_shipped())
    for d in a.dir:
        one(str(d), analyse_directory(d))
    for spec in specs:
        model = load(spec)
        for real in ("double", "float"):
            d = a.out / f"{model.name}-{real}"
            write_directory(model, d, progress=lambda *_: None, config=EmitConfig(real=real), force=True)
            one(str(d), analyse_directory(d, fmu_wrapper_source(model, real)))
    used = [d for d in devs if any(d.covers(f) for f in total.findings)]
    print(f"in all: {len(total.findings)} findings, {len(new)} new; the deviations used: "
          + ", ".join(f"{d.rule} ({', '.join(d.parts)})" for d in used))
    return 1 if new else 0


if __name__ == "__main__":
    raise SystemExit(main())
