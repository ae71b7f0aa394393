"""The controller step on its own hardware (issue 25): per shipped spec, the float build for the
Cortex-M4F (vdcgen.emit.targets), compiled with the target's flags at -O2:

1. Stack and code: the footprint `vdcgen compile --target cortex-m4f` measures and states in the
   manifest (vdcgen.emit.footprint): gcc's frames along the deepest path of the call tree from
   `<name>_step`, and with newlib's libm frames, the bound; the bytes of that tree's functions,
   and `.text` + `.data` + `.bss` of the two units the step links.
3. Instructions per step: the step run N_STEPS times on QEMU's mps2-an386 with `-icount shift=0`
   (one instruction per virtual nanosecond), timed with SysTick, whose ticks per instruction are
   calibrated on a loop of known length in the same run; the machine at rest at its mid-range
   pose, the desired pose there, chambers at half supply pressure (no fault: checked). With it,
   the implied time at 168 MHz (one instruction a cycle: a lower bound on a real M4F, which
   takes more cycles for loads, divisions and square roots) against the spec's Ts.

`python -m bench --only embedded`; `embedded` in bench/results.json.
"""
from __future__ import annotations

import json
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SPECS = ("hydraulic_2dof", "crane_3dof", "timber_crane_4dof", "serial_6dof", "panda")
N_STEPS = 200
CALIBRATION = 1_000_000          # iterations of a two-instruction loop
CLOCK_HZ = 168e6


def missing() -> str | None:
    from vdcgen.emit.targets import TARGETS
    return TARGETS["cortex-m4f"].missing()


def _inputs(model):
    """(q0, chi0, p_hold) of the machine at rest at mid-range (the redundancy's posture if any)."""
    import pinocchio as pin
    from vdcgen.controller.step import Controller
    ctl = Controller(model)
    lo, hi = (np.array([getattr(j, k) for j in model.joints]) for k in ("lower", "upper"))
    q0 = 0.5 * (lo + hi) if model.spec.control.redundancy is None else np.array(model.spec.control.redundancy.posture)
    p, R = (np.array(v) for v in ctl.fk(q0))
    phi = pin.log3(R)
    chi0 = [p.ravel()["xyz".index(a)] if a in "xyz" else phi["xyz".index(a[1])] for a in model.spec.contact.axes]
    sensed = q0.copy()
    if model.spec.control.joint_sensors == "pistons":
        from vdcgen.dynamics.cylinder import Linkage, piston_position
        for j in model.joints:
            sensed[j.index] = piston_position(Linkage.from_geometry(j.actuator.geometry), q0[j.index])
    p_hold = [0.5 * j.actuator.hydraulics.p_supply for j in model.joints if j.actuator.pressures]
    return sensed, chi0, p_hold


def _main(name: str, q, chi, p_hold) -> str:
    def arr(v):
        return "{" + ", ".join(repr(float(np.float32(x))) + "f" for x in v) + "}"
    pressures = (f"  {{ static const float p[] = {arr(p_hold)}; for (i = 0; i < {len(p_hold)}; ++i) "
                 f"{{ in.pa[i] = p[i]; in.pb[i] = p[i]; }} }}\n" if p_hold else "")
    return f"""#include <stdio.h>
#include <string.h>
#include "{name}.h"
#define SYST_CSR (*(volatile unsigned long*)0xE000E010)
#define SYST_RVR (*(volatile unsigned long*)0xE000E014)
#define SYST_CVR (*(volatile unsigned long*)0xE000E018)
static unsigned long elapsed(unsigned long t0, unsigned long t1) {{ return (t0 - t1) & 0xFFFFFFUL; }}
static void spin(unsigned long n) {{ __asm volatile ("1: subs %0, %0, #1\\n bne 1b" : "+r"(n)); }}
int main(int argc, char** argv) {{
  static {name}_workspace ws;
  static {name}_controller_step_in in;
  static {name}_controller_step_out out;
  static {name}_params par;
  static const float q[] = {arr(q)}, chi[] = {arr(chi)};
  unsigned long t0, t1, total = 0, worst = 0, calib;
  int i, k, faults = 0;
  (void)argc; (void)argv;
  SYST_RVR = 0xFFFFFFUL; SYST_CVR = 0; SYST_CSR = 5;          /* the processor clock, no interrupt */
  t0 = SYST_CVR; spin({CALIBRATION}UL); t1 = SYST_CVR; calib = elapsed(t0, t1);
  memset(&in, 0, sizeof in);
  {name}_init(in.state);
  {name}_params_default(&par);
  memcpy(in.params, &par, sizeof in.params);
  for (i = 0; i < (int)(sizeof q / sizeof q[0]); ++i) in.q[i] = q[i];
  for (i = 0; i < (int)(sizeof chi / sizeof chi[0]); ++i) in.chi_d[i] = chi[i];
{pressures}  for (k = 0; k < {N_STEPS}; ++k) {{
    unsigned long d;
    t0 = SYST_CVR;
    if ({name}_step(&in, &out, &ws) != 0) ++faults;
    t1 = SYST_CVR;
    d = elapsed(t0, t1);
    total += d;
    if (d > worst) worst = d;
    memcpy(in.state, out.state_next, sizeof in.state);
  }}
  printf("calibration %lu total %lu worst %lu faults %d\\n", calib, total, worst, faults);
  return faults != 0;
}}
"""


def measure(spec: str, work: Path) -> dict:
    import vdcgen
    from vdcgen.emit import footprint
    from vdcgen.emit.config import EmitConfig
    from vdcgen.emit.manifest import c_sources
    from vdcgen.emit.targets import MPS2_AN386, TARGETS
    from vdcgen.emit.writer import write_directory
    m4 = TARGETS["cortex-m4f"]
    model = vdcgen.load(ROOT / "specs" / f"{spec}.yaml")
    gen = work / spec
    write_directory(model, gen, progress=lambda *a: None, config=EmitConfig(real="float", target="cortex-m4f"))
    units = c_sources(gen, diagnostics=False)
    flags = [m4.cc, "-std=c99", footprint.OPT, *m4.flags, f"-I{gen}"]
    fp = json.loads((gen / "manifest.json").read_text())["footprint"]     # vdcgen.emit.footprint
    step = fp["entry_points"][f"{model.name}_step"]
    text, data, bss = (sum(fp["units"][u.name][k] for u in units) for k in ("text", "data", "bss"))
    (gen / "bench_main.c").write_text(_main(model.name, *_inputs(model)))
    exe = gen / "bench.elf"
    subprocess.run([*flags, *MPS2_AN386["link"], "-T", str(MPS2_AN386["linker_script"]), str(MPS2_AN386["startup"]),
                    str(gen / "bench_main.c"), *map(str, units), "-lm", "-o", str(exe)], check=True, capture_output=True)
    machine = list(MPS2_AN386["machine"])
    run = subprocess.run([*machine[:1], "-icount", "shift=0", *machine[1:], str(exe)], capture_output=True, text=True,
                         timeout=600, cwd=gen)
    m = re.search(r"calibration (\d+) total (\d+) worst (\d+) faults (\d+)", run.stdout)
    if run.returncode != 0 or m is None:
        raise RuntimeError(f"{spec}: the M4F run failed ({run.returncode}): {(run.stdout + run.stderr)[-500:]}")
    calib, total, worst, faults = (int(x) for x in m.groups())
    per_tick = 2 * CALIBRATION / calib                         # instructions per SysTick tick
    instr = total / N_STEPS * per_tick
    Ts = model.spec.sample_time
    return {"spec": spec, "target": "cortex-m4f", "real": "float", "stack_bytes": step["stack_bytes"],
            "stack_bound_bytes": step["stack_bound_bytes"], "stack_functions": step["functions"],
            "libm_calls": step["calls"], "step_code_bytes": step["code_bytes"], "text_bytes": text, "data_bytes": data, "bss_bytes": bss,
            "instructions_per_step": round(instr), "worst_instructions": round(worst * per_tick),
            "instructions_per_tick": per_tick, "faults": faults, "Ts_s": Ts,
            "implied_us_at_168MHz": instr / CLOCK_HZ * 1e6, "share_of_Ts": instr / CLOCK_HZ / Ts}


def run(progress=print) -> dict:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in SPECS:
            progress(f"  {spec}: the float build for the Cortex-M4F, its stack, code and instructions on QEMU ...")
            rows.append(measure(spec, Path(tmp)))
    return {"rows": rows, "n_steps": N_STEPS, "clock_hz": CLOCK_HZ}


def table(res: dict) -> str:
    head = ("| spec | stack B (step's tree) | with libm's (the bound) | libm calls | step code B | .text B | .data + .bss B "
            "| instructions / step | at 168 MHz | of Ts |\n|---|---|---|---|---|---|---|---|---|---|")
    rows = [f"| {r['spec']} | {r['stack_bytes']:,} | {r['stack_bound_bytes']:,} | {', '.join(r['libm_calls'])} | {r['step_code_bytes']:,} | "
            f"{r['text_bytes']:,} | {r['data_bytes'] + r['bss_bytes']:,} | {r['instructions_per_step']:,} | "
            f"{r['implied_us_at_168MHz']:.0f} µs | {100 * r['share_of_Ts']:.1f} % |" for r in res["rows"]]
    return "\n".join([head, *rows])


if __name__ == "__main__":
    res = run()
    print(table(res))
