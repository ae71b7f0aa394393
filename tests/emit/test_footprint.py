"""The step's footprint (vdcgen/emit/footprint.py): the call-tree sum over gcc's .ci files, the
refusals (recursion, an unbounded frame, a call outside libm), the ARM register lists, and the
footprint `vdcgen compile` states on the host. The bound against the stack a step really uses is
tests/emit/test_targets.py's (painted, on the emulated Cortex-M4F)."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from vdcgen.emit import footprint
from vdcgen.emit.targets import TARGETS, Target
from vdcgen.errors import InternalError

from .conftest import need_cc

GENERATED = Path(__file__).resolve().parents[2] / "generated"


def _ci(tmp_path, nodes, edges):
    """A .ci file in gcc's format: nodes {name: bytes or None (no frame)}, edges [(caller, callee)]."""
    lines = ['graph: { title: "u.c"']
    for n, b in nodes.items():
        label = f"{n}\\nu.c:1:1\\n{b} bytes (static)" if b is not None else f"{n}\\n<built-in>"
        lines.append(f'node: {{ title: "u.c:{n}" label: "{label}" }}' if b is not None else
                     f'node: {{ title: "{n}" label: "{label}" shape : ellipse }}')
    lines += [f'edge: {{ sourcename: "u.c:{a}" targetname: "{b}" }}' for a, b in edges]
    p = tmp_path / "u.ci"
    p.write_text("\n".join(lines + ["}"]) + "\n")
    return p


def test_the_stack_is_the_deepest_sum_of_frames_and_the_leaves_are_listed(tmp_path):
    ci = _ci(tmp_path, {"root": 16, "a": 100, "b": 50, "c": 200, "sqrt": None},
             [("root", "a"), ("a", "b"), ("root", "c"), ("b", "sqrt"), ("c", "b")])
    frames, edges = footprint.call_graph([ci])
    stack, tree, external = footprint.call_tree(frames, edges, "root")
    assert stack == 16 + 200 + 50                  # root → c → b is deeper than root → a → b
    assert sorted(tree) == ["a", "b", "c", "root"] and external == ["sqrt"]


def test_recursion_and_an_unbounded_frame_are_refused(tmp_path):
    frames, edges = footprint.call_graph([_ci(tmp_path, {"root": 8, "a": 8}, [("root", "a"), ("a", "root")])])
    with pytest.raises(InternalError, match="recursion through"):
        footprint.call_tree(frames, edges, "root")
    p = tmp_path / "d.ci"
    p.write_text('node: { title: "u.c:f" label: "f\\nu.c:1:1\\n64 bytes (dynamic)" }\n')
    with pytest.raises(InternalError, match="dynamic stack frame"):
        footprint.call_graph([p])


@pytest.mark.parametrize("regs, nbytes", [("r4, r5, r6, lr", 16), ("lr", 4), ("r4-r11, lr", 36),
                                          ("d8-d11", 32), ("s16-s31", 64), ("d8", 8)])
def test_an_arm_register_list_takes_four_bytes_a_core_or_single_register_and_eight_a_double(regs, nbytes):
    assert footprint._register_bytes(regs) == nbytes


def _unit(tmp_path, body: str):
    d = tmp_path / "src"
    d.mkdir()
    (d / "m.c").write_text(body)
    return d


def test_a_unit_that_calls_outside_libm_or_recurses_is_refused(tmp_path):
    need_cc()
    d = _unit(tmp_path, "#include <stdlib.h>\nint m_step(int n) { void* p = malloc((size_t)n); free(p); return p != 0; }\n")
    with pytest.raises(InternalError, match="m_step calls free, malloc"):
        footprint.measure(d, "m", ["m.c"], TARGETS["host"], "double")
    d2 = tmp_path / "r"
    d2.mkdir()
    (d2 / "m.c").write_text("int m_step(int n);\nint m_step(int n) { return n > 0 ? 1 + m_step(n - 1) : 0; }\n")
    try:       # gcc may turn the self-call into a loop at -O2: then there is nothing to refuse
        fp = footprint.measure(d2, "m", ["m.c"], TARGETS["host"], "double")
        assert fp["entry_points"]["m_step"]["functions"] == 1
    except InternalError as e:
        assert "recursion" in str(e)


def test_a_target_without_its_compiler_is_not_measured_and_says_why(tmp_path):
    t = Target("nowhere", "no-such-vdcgen-gcc", (), "double", "Generic", "cortex-m4", packages=("gcc-nowhere",))
    fp = footprint.measure(tmp_path, "m", ["m.c"], t, "double")
    assert fp["measured"] is False and "no-such-vdcgen-gcc not found" in fp["why"]
    assert footprint.header_text("m", fp, "nowhere") == ""
    assert footprint.compiler_id(t) == "no-such-vdcgen-gcc"      # the cache key's part, without a traceback


def test_compile_states_the_hosts_footprint_when_asked_and_not_otherwise(tmp_path):
    """End to end: `vdcgen compile --footprint` on the host: the step's stack in the manifest and
    as a #define equal to it, its calls libm's, the host's libm frames said to be unbounded; the
    default host output states it was not asked for and has no #define."""
    need_cc()
    out = tmp_path / "rig"
    r = subprocess.run([sys.executable, "-m", "vdcgen.cli", "compile", "hydraulic_2dof", "-o", str(out), "--footprint"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((out / "manifest.json").read_text())["footprint"]
    step = doc["entry_points"]["hydraulic_2dof_step"]
    assert doc["measured"] and doc["compiler"] == footprint.compiler_id(TARGETS["host"])
    assert set(step["calls"]) <= {*footprint.ALLOWED, *footprint.MEMORY} and "sqrt" in step["calls"]
    assert step["stack_bound_bytes"] is None and "not bounded" in doc["library_frames"]
    header = (out / "hydraulic_2dof.h").read_text()
    assert f"#define HYDRAULIC_2DOF_STEP_STACK_BYTES {step['stack_bytes']}\n" in header
    assert "#define HYDRAULIC_2DOF_STEP_STACK_BOUND" not in header
    assert all(u["data"] == 0 and u["bss"] == 0 for u in doc["units"].values()), doc["units"]   # nothing static mutable
    plain = GENERATED / "hydraulic_2dof"
    assert json.loads((plain / "manifest.json").read_text())["footprint"]["measured"] is False
    assert "STACK_BYTES" not in (plain / "hydraulic_2dof.h").read_text()


# objdump -dr's text of one archive member: with_errnof is static, so the branches to it from
# __math_oflowf are resolved by the assembler and carry no relocation (newlib's math_errf.o)
_DISASSEMBLY = """
00000000 <with_errnof>:
   0:\tb510      \tpush\t{r4, lr}
   2:\ted2d 8b02 \tvpush\t{d8}
   c:\tf7ff fffe \tbl\t0 <__errno>
\t\t\tc: R_ARM_THM_CALL\t__errno
  1a:\tbd10      \tpop\t{r4, pc}

0000001c <__math_oflowf>:
  1c:\t2022      \tmovs\tr0, #34\t@ 0x22
  32:\te7e5      \tb.n\t0 <with_errnof>

00000040 <strlen_like>:
   4:\te96d 4502 \tstrd\tr4, r5, [sp, #-8]!
   8:\tf84d 4d04 \tstr.w\tr6, [sp, #-4]!
   c:\td1f8      \tbne.n\t4 <strlen_like+0x4>

00000060 <longjmp_like>:
  10:\t46e5      \tmov\tsp, ip

00000080 <qsort_like>:
  5e:\t47b8      \tblx\tr7
"""


def test_an_archives_frames_take_the_assemblers_own_branches_pair_stores_and_named_registers():
    frames, edges = {}, {}
    footprint.archive_frames(_DISASSEMBLY, frames, edges)
    assert frames["with_errnof"] == 16 and edges["with_errnof"] == {"__errno"}
    assert edges["__math_oflowf"] == {"with_errnof"}            # a branch with no relocation
    assert frames["strlen_like"] == 12 and edges["strlen_like"] == set()   # strd and str.w below sp; a loop
    assert frames["longjmp_like"] is None                        # sp from ip: unbounded
    assert frames["qsort_like"] is None                          # a call through r7: no call tree


def test_newlibs_error_paths_use_no_more_stack_than_their_bound_on_the_m4f(tmp_path):
    """The oracle is the board: each function called where it overflows or divides by zero (its
    errno path, through static helpers of its member), the stack painted below sp before the call
    and the deepest word written found after it, on QEMU's mps2-an386: every one within
    libm_stack's bound."""
    from vdcgen.emit.targets import MPS2_AN386
    m4 = TARGETS["cortex-m4f"]
    why = m4.missing() or (None if footprint.tools(m4) else "arm-none-eabi binutils not found")
    if why:
        pytest.skip(why)
    calls = {"expm1f": ("200.0f",), "sinhf": ("200.0f",), "coshf": ("200.0f",), "tanhf": ("0.5f",),
             "log1pf": ("-1.0f",), "expf": ("200.0f",), "logf": ("0.0f",), "powf": ("0.0f", "-1.0f")}
    bound = footprint.libm_stack(m4, footprint.tools(m4)[2], sorted(calls))
    each = "\n".join(f"  {{ volatile float x = {a[0]}; volatile float y = {a[-1]}; volatile float r;"
                     f" sp = paint(); r = {f}({'x' if len(a) == 1 else 'x, y'}); (void)r; (void)y;"
                     f' printf("{f} %lu\\n", used(sp)); }}' for f, a in calls.items())
    prog = tmp_path / "paint.c"
    prog.write_text("#include <math.h>\n#include <stdio.h>\n#define WORDS 1024\n"
                    "static volatile unsigned* paint(void) {\n  volatile unsigned* sp; volatile unsigned* p;\n"
                    '  __asm__ volatile ("mov %0, sp" : "=r"(sp));\n'
                    "  for (p = sp - WORDS; p < sp; ++p) { *p = 0xA5A5A5A5u; }\n  return sp;\n}\n"
                    "static unsigned long used(volatile unsigned* sp) {\n  volatile unsigned* p = sp - WORDS;\n"
                    "  while (p < sp && *p == 0xA5A5A5A5u) { ++p; }\n  return (unsigned long)(sp - p) * 4u;\n}\n"
                    f"int main(void) {{\n  volatile unsigned* sp;\n{each}\n  return 0;\n}}\n")
    exe = tmp_path / "paint.elf"
    r = subprocess.run([m4.cc, "-std=c99", "-O2", *m4.flags, "-fno-builtin", *MPS2_AN386["link"], "-T",
                        str(MPS2_AN386["linker_script"]), str(MPS2_AN386["startup"]), str(prog), "-lm", "-o", str(exe)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    r = subprocess.run([*MPS2_AN386["machine"], str(exe)], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, (r.stdout + r.stderr)[-2000:]
    used = {w[0]: int(w[1]) for w in map(str.split, r.stdout.splitlines()) if len(w) == 2 and w[0] in calls}
    assert set(used) == set(calls), r.stdout
    print({f: (used[f], bound[f]) for f in calls})
    for f in calls:
        assert used[f] <= bound[f], f"{f}: {used[f]} B used on the board, {bound[f]} B the bound"
