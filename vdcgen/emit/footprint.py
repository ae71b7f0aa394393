"""The step's resources on its target (issue 25): stack, code and data, measured when the output is
written (`vdcgen compile`), stated in manifest.json `footprint` and as #defines in `<name>.h`.

The emitted C units are compiled with the target's compiler and flags at -O2, with gcc's
`-fstack-usage -fcallgraph-info=su`:
- the stack of an entry point (`<name>_step`, ...) is the largest sum of frames along a path of
  its call tree (the .ci files: every function's frame, every call); a recursion or a frame gcc
  calls dynamic is an error, since no bound would hold;
- the functions the tree calls that have no frame in the units are the external calls: each
  must be one of libm's (`ALLOWED`, in the target's type); anything else (malloc, printf) is an
  error;
- code and data per function from the target's `nm -S`, per unit from `size`.

libm's own frames are bounded from its archive on a bare-metal target (newlib's, on the
Cortex-M4F): `arm-none-eabi-objdump -dr` of libm.a and libc.a, every function's pushes, vpushes and
`sub sp, #n` summed, along its calls: relocated, or resolved by the assembler within a member
(`libm_stack`, `archive_frames`). The bound is the generated code's path plus the
deepest libm path, i.e. the sum; a hosted target's (glibc's, whose error paths use alloca) is
not bounded, and the manifest says so.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import InternalError
from .targets import Target

OPT = "-O2"
# libm's functions the emitted C may call (CasADi's math and vdcgen's guards): double's names;
# float's add the f suffix
ALLOWED = ("sqrt", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "log", "tanh", "sinh", "cosh",
           "pow", "fabs", "floor", "ceil", "fmin", "fmax", "erf", "expm1", "log1p", "copysign",
           "sincos")                # gcc joins a sin and a cos of one argument
# the memory functions gcc may call for any copy or clearing, even freestanding (its documentation:
# "GCC requires the freestanding environment provide memcpy, memmove, memset and memcmp")
MEMORY = ("memcpy", "memmove", "memset", "memcmp")
ENTRY_POINTS = ("step", "init", "params_check", "params_default", "diagnostics")


def tools(t: Target) -> tuple[str, str, str] | None:
    """(nm, size, objdump) of target t's binutils, None if one is missing."""
    prefix = t.cc[:-3] if t.cc.endswith("gcc") else ""
    names = tuple(prefix + tool for tool in ("nm", "size", "objdump"))
    return names if all(shutil.which(n) for n in names) and shutil.which(t.cc) else None


def compiler_id(t: Target) -> str:
    """The first line of `cc --version` (the footprint is this compiler's); the command's name
    where it is not installed (the footprint is then not measured)."""
    try:
        r = subprocess.run([t.cc, "--version"], capture_output=True, text=True)
    except OSError:
        return t.cc
    return r.stdout.splitlines()[0].strip() if r.returncode == 0 and r.stdout else t.cc


def measure(src: Path, name: str, units: list[str], t: Target, real: str) -> dict:
    """The footprint of the emitted directory `src` (its C `units`) on target t."""
    binutils = tools(t)
    if binutils is None:
        return {"measured": False, "why": t.missing() or f"{t.cc}'s binutils (nm, size, objdump) not found"}
    nm, size, objdump = binutils
    flags = [t.cc, "-std=c99", OPT, *t.flags, f"-I{src}"]
    with tempfile.TemporaryDirectory(prefix="vdcgen-footprint-") as tmp:
        objects = []
        for u in units:
            o = Path(tmp) / f"{Path(u).stem}.o"
            r = subprocess.run([*flags, "-fstack-usage", "-fcallgraph-info=su", "-c", str(src / u), "-o", str(o)],
                               capture_output=True, text=True)
            if r.returncode != 0:
                raise InternalError(f"{t.cc} could not compile {u} for the footprint: {r.stderr.strip()[-400:]}")
            objects.append(o)
        frames, edges = call_graph(sorted(Path(tmp).glob("*.ci")))
        symbols = _symbols(nm, objects)
        sections = _sections(size, objects)
    allowed = {f + ("f" if real == "float" else "") for f in ALLOWED} | set(MEMORY)
    entries = {}
    for short in ENTRY_POINTS:
        root = f"{name}_{short}"
        if root not in frames:
            continue
        stack, tree, external = call_tree(frames, edges, root)
        bad = sorted(set(external) - allowed)
        if bad:
            raise InternalError(f"{root} calls {', '.join(bad)}: not one of libm's"
                                " and the memory functions (the emitted C depends on libm only)")
        entries[root] = {"stack_bytes": stack, "functions": len(tree), "code_bytes": sum(symbols.get(f, 0) for f in tree),
                         "calls": external}
    libm = libm_stack(t, objdump, sorted({c for e in entries.values() for c in e["calls"]}))
    for e in entries.values():
        e["stack_bound_bytes"] = (e["stack_bytes"] + max([libm[c] for c in e["calls"]] or [0])
                                  if libm is not None else None)
    return {"measured": True, "compiler": compiler_id(t), "flags": [OPT, *t.flags],
            "library_frames": ({c: libm[c] for c in sorted(libm)} if libm is not None else
                            "not bounded: a hosted target's C library (glibc: its error paths allocate on the stack)"),
            "entry_points": entries, "units": sections,
            "recursion": False, "heap": False}


def call_graph(ci_files: list[Path]) -> tuple[dict, dict]:
    """({function: frame bytes, or None for one without a frame here}, {function: [callees]}) of
    gcc's .ci files; a static function's title is `file:name`: keyed by its name, the largest
    frame where units share one."""
    frame, edges = {}, {}
    for f in ci_files:
        text = f.read_text()
        for title, label in re.findall(r'node: \{ title: "([^"]+)" label: "([^"]*)"', text):
            m = re.search(r"\\n(\d+) bytes \(([\w,]+)", label)
            if m and m.group(2) not in ("static", "dynamic,bounded"):
                raise InternalError(f"{title}: a {m.group(2)} stack frame (no bound holds)")
            node = title.split(":")[-1]
            if m:
                frame[node] = max(frame.get(node) or 0, int(m.group(1)))
            else:
                frame.setdefault(node, None)
        for a, b in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
            edges.setdefault(a.split(":")[-1], []).append(b.split(":")[-1])
    return frame, edges


def call_tree(frame: dict, edges: dict, root: str) -> tuple[int, list[str], list[str]]:
    """(stack bytes along the deepest path from `root`, the functions of its tree, the functions it
    calls that have no frame here: libm's)."""
    tree, external, deepest = [], set(), {}

    def depth(node: str, path: tuple) -> int:
        if node in path:
            raise InternalError(f"recursion through {node}: no stack bound holds")
        if frame.get(node) is None:
            external.add(node)
            return 0
        if node not in deepest:
            tree.append(node)
            deepest[node] = frame[node] + max([depth(c, path + (node,)) for c in edges.get(node, [])] or [0])
        return deepest[node]
    return depth(root, ()), tree, sorted(external)


def _symbols(nm: str, objects: list[Path]) -> dict[str, int]:
    """Every function's code bytes (nm -S: its size)."""
    out = subprocess.run([nm, "-S", *map(str, objects)], capture_output=True, text=True, check=True).stdout
    sizes = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tT":
            sizes[parts[3]] = sizes.get(parts[3], 0) + int(parts[1], 16)
    return sizes


def _sections(size: str, objects: list[Path]) -> dict[str, dict]:
    """{unit: {text, data, bss}} in bytes (size's Berkeley format)."""
    out = subprocess.run([size, *map(str, objects)], capture_output=True, text=True, check=True).stdout
    units = {}
    for line in out.splitlines()[1:]:
        parts = line.split()
        units[Path(parts[5]).stem + ".c"] = {"text": int(parts[0]), "data": int(parts[1]), "bss": int(parts[2])}
    return units


_PUSH = re.compile(r"\b(?:push(?:\.w)?|stmdb(?:\.w)?\s+sp!,|vpush)\s*\{([^}]*)\}")
_SUB_SP = re.compile(r"\bsub(?:\.w|w)?\s+sp,\s*(?:sp,\s*)?#(\d+)")
# objdump names r10-r12 and r14 sl, fp, ip, lr
_DYNAMIC_SP = re.compile(r"\b(?:sub|add|mov)(?:\.w|s)?\s+sp,\s*(?:sp,\s*)?(?:r\d+|sl|fp|ip|lr)\b")
_STORE_PRE = re.compile(r"\bstrd?(?:\.w)?\s+(?:\w+,\s*)+\[sp,\s*#-(\d+)\]!")      # str and strd
_CALL = re.compile(r"R_ARM_(?:THM_CALL|THM_JUMP24|CALL|JUMP24|PC24)\s+(\S+)")
# a branch the assembler resolved within its object (no relocation: a static function of the same
# section, such as newlib's with_errnof behind __math_oflowf): its target is a function's start
_BRANCH = re.compile(r"\t(?:bl|blx|b)(?:eq|ne|cs|cc|hs|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)?(?:\.n|\.w)?\t"
                     r"[0-9a-f]+ <([^>+]+)>\s*$")
_INDIRECT = re.compile(r"\t(?:blx|bx)\w*\t(?:r\d+|sl|fp|ip)\b")     # through a register: no call tree


def _register_bytes(regs: str) -> int:
    """Bytes a push or vpush of the list `regs` takes: r/s registers 4, d registers 8."""
    total = 0
    for part in regs.replace(" ", "").split(","):
        lo, _, hi = part.partition("-")
        n = int(re.sub(r"\D", "", hi)) - int(re.sub(r"\D", "", lo)) + 1 if hi and re.sub(r"\D", "", lo) else 1
        total += n * (8 if part.startswith("d") else 4)
    return total


def libm_stack(t: Target, objdump: str, calls: list[str]) -> dict[str, int] | None:
    """{libm function: the bytes of its deepest path through libm and libc} from the target's
    static archives (a bare-metal target's newlib), None on a hosted target (glibc, whose error
    paths move the stack pointer by a register). Each function's frame is
    every push, vpush and `sub sp, #n` of its body, summed (an upper bound over its paths); a call
    that leaves the archives, a call through a register or a stack pointer moved by one is an error."""
    if t.system != "Generic":
        return None
    if not calls:
        return {}
    frames, edges, alias = {}, {}, {}
    nm = objdump.replace("objdump", "nm")
    for lib in ("libm.a", "libc.a"):
        path = subprocess.run([t.cc, *t.flags, f"-print-file-name={lib}"], capture_output=True, text=True).stdout.strip()
        out = subprocess.run([objdump, "-dr", path], capture_output=True, text=True).stdout
        at = {}                                       # one address of a member: its names (exp, __exp)
        for line in subprocess.run([nm, "-A", "--defined-only", path], capture_output=True, text=True).stdout.splitlines():
            m = re.match(r"^(.*):([0-9a-f]+) [TtWw] (\S+)$", line)
            if m:
                at.setdefault(m.group(1, 2), []).append(m.group(3))
        for names in at.values():
            for n in names:
                alias.setdefault(n, names)
        archive_frames(out, frames, edges)

    def named(f: str) -> str:                         # an alias (exp) by the name with the frame (__exp)
        return f if f in frames else next((a for a in alias.get(f, ()) if a in frames), f)
    graph = {f: [named(c) for c in cs] for f, cs in edges.items()}
    out = {}
    for c in calls:
        stack, _, outside = call_tree(frames, graph, named(c))    # outside: unbounded or not in the archives
        if outside:
            f = outside[0]
            raise InternalError(f"{t.name}'s libm: {f} " + ("moves the stack pointer by a register, or calls"
                                                           " through one" if f in frames
                                                           else "is not in libm.a or libc.a"))
        out[c] = stack
    return out


def archive_frames(disassembly: str, frames: dict, edges: dict) -> None:
    """Add each function of `disassembly` (`objdump -dr` of an archive) to `frames` {name: the
    bytes its pushes, vpushes, `sub sp, #n` and pre-indexed stores below sp take, summed; None
    where it moves sp by a register or calls through one} and `edges` {name: the functions it
    calls or branches to, by relocation or resolved by the assembler}. A name met twice (a static
    function of two members, a member of both archives) sums its frames: still a bound."""
    current = None
    for line in disassembly.splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            current = m.group(1)
            frames.setdefault(current, 0)
            edges.setdefault(current, set())
            continue
        if current is None:
            continue
        if _DYNAMIC_SP.search(line) or _INDIRECT.search(line):
            frames[current] = None                     # alloca-like, or a callee not known: unbounded
        elif frames[current] is not None:
            for regs in _PUSH.findall(line):
                frames[current] += _register_bytes(regs)
            for n in _SUB_SP.findall(line) + _STORE_PRE.findall(line):
                frames[current] += int(n)
        c = _CALL.search(line) or _BRANCH.search(line)
        if c and c.group(1) != current:
            edges[current].add(c.group(1).split("+")[0])


def header_text(name: str, doc: dict, target: str) -> str:
    """The footprint as #defines of `<name>.h` (templates/footprint.h.in; empty when it was not
    measured or there is no step)."""
    step = doc["entry_points"].get(f"{name}_step") if doc.get("measured") else None
    if step is None:
        return ""
    from .render import render
    bound = step["stack_bound_bytes"]
    return render("footprint.h.in", target=target, compiler=doc["compiler"], flags=" ".join(doc["flags"]), name=name,
                  NAME=name.upper(), stack=step["stack_bytes"], bounded=bound is not None,
                  bound=bound if bound is not None else 0, code=step["code_bytes"])


def with_header_lines(header: str, name: str, doc: dict, target: str) -> str:
    """`header` with the footprint's #defines before its include guard's end."""
    end = f"#endif /* {name.upper()}_H */"
    if end not in header:
        raise InternalError(f"{name}.h has no '{end}' to put the footprint before")
    return header.replace(end, header_text(name, doc, target) + end)
