"""The fault contract of the generated controller step, by fault injection into the compiled C under
AddressSanitizer and UndefinedBehaviorSanitizer.

A C driver replays a valid input sequence through `<name>_step`, once as it is and once per fault
case with one input entry replaced at one step. The replay's `hold_samples` is 0, so that one bad
sensor sample is a fault (tests/controller/test_supervision.py tests the holding), and its recovery
ramp is 10 samples. Python then checks, for every case:
- the step returns the expected fault bit (and 0 on every valid step);
- on the faulted step every command is exactly 0 and `state_next` is the kept state of docs/c-api.md
  (the initial state with its ramp at 0 when the state itself was bad);
- every output and every state is finite, at every step;
- from the next step on the code is 0 again, and the run carries on: it ends close to the run
  without the fault.
"""
import subprocess

import numpy as np
import pytest

from vdcgen.emit.manifest import c_sources
from vdcgen.emit.writer import write_directory
from vdcgen.controller import fault
from vdcgen.controller.step import Controller, initial_state, state_layout
from vdcgen.dynamics.cylinder import Linkage, lever, piston_position

from vdcgen.controller.params import param_layout

from ..controller.fault_state import kept_state, reset_state
from ..controller.variants import variant
from .conftest import PEDANTIC, SANITIZE, cc as _cc

STEPS = 40
FAULT_AT = 15
SENSOR_FIELDS = ("q", "dq", "pa", "pb", "f_contact")
REFERENCE_FIELDS = ("chi_d", "dchi_d", "ddchi_d", "f_d")
BAD_VALUES = (np.nan, np.inf, -np.inf)


def _driver(name: str, ins: list[tuple[str, int]], outs: list[tuple[str, int]],
            diagnostics: list[tuple[str, int]]) -> str:
    """replay inputs.bin [STEPS x inputs], cases.bin [n x (field, entry, value)] -> results.bin: per
    step the code, whether every output and the state are finite, u, state_next, and whether
    every <name>_diagnostics output is finite, whether all are 0, and the diagnostics' code. The
    files hold doubles; the step's casadi_real (double or float) is converted entry by entry."""
    n_in = sum(n for f, n in ins if f != "state")
    cases = "\n".join(f"    case {i}: return in->{f};" for i, (f, _) in enumerate(ins))
    fill, off = [], 0
    for f, n in ins:
        if f != "state":
            fill.append(f"      load(in.{f}, seq + j * {n_in} + {off}, {n});")
            off += n
    finite = " && ".join(f"all_finite(out.{f}, {n})" for f, n in outs)
    d_finite = " && ".join(f"all_finite(dout.{f}, {n})" for f, n in diagnostics)
    d_zero = " && ".join(f"all_zero(dout.{f}, {n})" for f, n in diagnostics)
    nu = dict(outs)["u"]
    ns = dict(ins)["state"]
    return f"""#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "{name}.h"
static casadi_real* field({name}_controller_step_in* in, int id) {{
  switch (id) {{
{cases}
  }}
  return 0;
}}
static void load(casadi_real* to, const double* from, int n) {{
  int i;
  for (i = 0; i < n; ++i) to[i] = (casadi_real)from[i];
}}
static void store(double* to, const casadi_real* from, int n) {{
  int i;
  for (i = 0; i < n; ++i) to[i] = (double)from[i];
}}
static int all_finite(const casadi_real* v, int n) {{
  int i;
  for (i = 0; i < n; ++i) if (!isfinite(v[i])) return 0;
  return 1;
}}
static int all_zero(const casadi_real* v, int n) {{
  int i;
  for (i = 0; i < n; ++i) if (v[i] != 0) return 0;
  return 1;
}}
static double* slurp(const char* path, long* n) {{
  FILE* f = fopen(path, "rb");
  double* d;
  if (!f) exit(3);
  fseek(f, 0, SEEK_END); *n = ftell(f) / (long)sizeof(double); fseek(f, 0, SEEK_SET);
  d = (double*)malloc(sizeof(double) * (size_t)(*n + 1));
  if (fread(d, sizeof(double), (size_t)*n, f) != (size_t)*n) exit(4);
  fclose(f);
  return d;
}}
#ifdef VDCGEN_STACK_PAINT
static unsigned long high_water;      /* bytes below the caller's sp the step wrote */
#endif
int main(int argc, char** argv) {{
  long n_seq, n_cases, c;
  double* seq; double* cs;
  FILE* res;
  {name}_workspace ws;
  {name}_controller_step_in in;
  {name}_controller_step_out out;
  {name}_diagnostics_out dout;
  if (argc != 4) return 2;
  seq = slurp(argv[1], &n_seq);
  cs = slurp(argv[2], &n_cases);
  res = fopen(argv[3], "wb");
  if (!res || setvbuf(res, 0, _IOFBF, 1 << 16) != 0) return 6;    /* one write a 64 KB: semihosting traps are slow */
  for (c = 0; c < n_cases / 4; ++c) {{
    int j, k = (int)cs[4 * c], fid = (int)cs[4 * c + 1], entry = (int)cs[4 * c + 2];
    {name}_init(in.state);
    for (j = 0; j < {STEPS}; ++j) {{
      double rec[6 + {nu} + {ns}];
{chr(10).join(fill)}
      if (j == k) field(&in, fid)[entry] = (casadi_real)cs[4 * c + 3];
#ifdef VDCGEN_STACK_PAINT           /* the step's stack high-water mark, painted below sp (Cortex-M) */
      {{
        volatile unsigned* sp;
        volatile unsigned* p;
        __asm__ volatile ("mov %0, sp" : "=r"(sp));
        for (p = sp - VDCGEN_STACK_PAINT; p < sp; ++p) *p = 0xA5A5A5A5u;
        rec[0] = (double){name}_step(&in, &out, &ws);
        for (p = sp - VDCGEN_STACK_PAINT; p < sp && *p == 0xA5A5A5A5u; ++p) {{}}
        if ((unsigned long)(sp - p) * 4u > high_water) high_water = (unsigned long)(sp - p) * 4u;
      }}
#else
      rec[0] = (double){name}_step(&in, &out, &ws);
#endif
      rec[1] = (double)({finite});
      rec[2] = (double)all_finite(out.state_next, {ns});
      store(rec + 3, out.u, {nu});
      store(rec + 3 + {nu}, out.state_next, {ns});
      rec[5 + {nu} + {ns}] = (double){name}_diagnostics_eval(&in, &dout, &ws);
      rec[3 + {nu} + {ns}] = (double)({d_finite});
      rec[4 + {nu} + {ns}] = (double)({d_zero});
      fwrite(rec, sizeof(double), 6 + {nu} + {ns}, res);
      memcpy(in.state, out.state_next, sizeof in.state);
    }}
  }}
  fclose(res);
  free(seq); free(cs);
#ifdef VDCGEN_STACK_PAINT
  printf("stack high water %lu\\n", high_water);
#endif
  return 0;
}}
"""


def task_pose(ctl, q) -> np.ndarray:
    """χ of the task axes at q: positions, and for rotational axes the rotation vector log(R) (E-35)."""
    import pinocchio as pin
    p, R = (np.array(v) for v in ctl.fk(q))
    phi = pin.log3(R)
    return np.array([p.ravel()["xyz".index(a)] if a in "xyz" else phi["xyz".index(a[1])]
                     for a in ctl.model.spec.contact.axes])


def _replay_params(model) -> np.ndarray:
    """The spec's parameters with no holding (one bad sample faults) and a 10-sample recovery."""
    lay, P = param_layout(model), Controller(model).default_params()
    P[lay["hold_samples"]], P[lay["recovery_time"]] = 0.0, 10 * model.spec.sample_time
    return P


def _sequence(model) -> dict[str, np.ndarray]:
    """A valid replay: a small joint motion about mid-range, held pressures, the desired path
    on the measured one (so the loop is near its operating point), no contact force."""
    ctl = Controller(model)
    n, m, Ts = model.n_dof, ctl.m, model.spec.sample_time
    lo = np.array([j.lower for j in model.joints])
    hi = np.array([j.upper for j in model.joints])
    q0 = 0.5 * (lo + hi)
    t = np.arange(STEPS) * Ts
    q = q0 + 0.02 * np.sin(2 * np.pi * t)[:, None] * (hi - lo)
    dq = 0.02 * 2 * np.pi * np.cos(2 * np.pi * t)[:, None] * (hi - lo)
    ncyl = len(ctl.pressured)
    seq = {"chi_d": np.zeros((STEPS, m)), "dchi_d": np.zeros((STEPS, m)), "ddchi_d": np.zeros((STEPS, m)),
           "f_d": np.zeros((STEPS, m)), "q": q.copy(), "dq": dq.copy(),
           "pa": np.full((STEPS, ncyl), 8e6), "pb": np.full((STEPS, ncyl), 4e6), "f_contact": np.zeros((STEPS, m)),
           "params": np.tile(_replay_params(model), (STEPS, 1))}
    for k in range(STEPS):
        seq["chi_d"][k] = task_pose(ctl, q[k])
        seq["dchi_d"][k] = np.array(ctl.task_jacobian(q[k]) @ dq[k]).ravel()
    if model.spec.control.joint_sensors == "pistons":
        for j in model.joints:
            k = Linkage.from_geometry(j.actuator.geometry)
            seq["q"][:, j.index] = piston_position(k, q[:, j.index])
            seq["dq"][:, j.index] = lever(k, q[:, j.index]) * dq[:, j.index]
    return seq


def _orientation_cases(model) -> list:
    """χ_d turned so far that the orientation error log(R_d Rᵀ) (E-35) exceeds 1 rad."""
    import pinocchio as pin
    axes = model.spec.contact.axes
    if "rx" not in axes:
        return []
    k = axes.index("rx")
    chi = _sequence(model)["chi_d"][FAULT_AT]
    phi = np.array([chi[axes.index(a)] for a in ("rx", "ry", "rz")])
    for turn in (1.5, -1.5, 2.5, -2.5):
        turned = phi.copy()
        turned[0] += turn
        if np.linalg.norm(pin.log3(pin.exp3(turned) @ pin.exp3(phi).T)) > 1.2:
            return [(f"chi_d[{k}] turned {turn} rad", "chi_d", k, chi[k] + turn, fault.BIT["REFERENCE_RANGE"])]
    raise AssertionError("no turn of rx gives an orientation error beyond 1.2 rad")


def _cases(model, ins):
    """(label, field, entry, value, expected bit) for every fault this spec can meet."""
    sizes = dict(ins)
    out = []
    out += [(f"params[{e}]={v}", "params", e, v, fault.BIT["PARAMS_INVALID"])
            for e in range(0, sizes["params"], max(1, sizes["params"] // 7)) for v in BAD_VALUES]
    for f in SENSOR_FIELDS + REFERENCE_FIELDS:
        bit = fault.BIT["SENSOR_NONFINITE" if f in SENSOR_FIELDS else "REFERENCE_NONFINITE"]
        for e in range(sizes.get(f, 0)):   # an ideal-actuator step has no pa, pb
            out += [(f"{f}[{e}]={v}", f, e, v, bit) for v in BAD_VALUES]
    out += [(f"state[{e}]=nan", "state", e, np.nan, fault.BIT["STATE_NONFINITE"]) for e in range(sizes["state"])]
    cyl = [j for j in model.joints if j.actuator.type == "hydraulic_cylinder"]
    for k, j in enumerate(cyl):
        h = j.actuator.hydraulics
        out += [(f"pa[{k}]<0", "pa", k, -0.05 * h.p_supply, fault.BIT["PRESSURE_RANGE"]),
                (f"pb[{k}]>>pS", "pb", k, 3 * h.p_supply, fault.BIT["PRESSURE_RANGE"])]
        g = j.actuator.geometry
        # a piston reading out of reach is refused by the screening first when it also jumps from the
        # last good one (SENSOR_RATE) or leaves the plausible range (SENSOR_RANGE); else PISTON_RANGE
        piston = fault.BIT["PISTON_RANGE"] | fault.BIT["SENSOR_RATE"] | fault.BIT["SENSOR_RANGE"]
        if model.spec.control.joint_sensors == "pistons" and j.type == "revolute":
            reach = g.L1 + g.L11 - g.x0
            out += [(f"x[{j.index}] beyond the triangle", "q", j.index, reach + 1e-3, piston),
                    (f"x[{j.index}] below the stroke", "q", j.index, -0.1 * h.stroke, piston)]
        elif j.type == "revolute":   # angle sensors: q = offset + sign θ = 0 or π closes the lever
            lay, P = param_layout(model), _replay_params(model)
            lo, hi = P[lay["plausible.q_lo"]][j.index], P[lay["plausible.q_hi"]][j.index]
            for q_sing in (0.0, np.pi):
                theta = (q_sing - g.offset) / g.sign
                # outside the joint's plausible range the reading is refused before the lever is
                # evaluated (SENSOR_RANGE); inside it the lever's own fault
                bit = fault.BIT["LEVER_SINGULAR"] if lo <= theta <= hi else fault.BIT["SENSOR_RANGE"]
                out.append((f"theta[{j.index}]={theta:.3f} (lever)", "q", j.index, theta, bit))
        else:
            out.append((f"x[{j.index}] beyond the stroke", "q", j.index, 1.5 * h.stroke, piston))
    lay, P = param_layout(model), _replay_params(model)
    q_lo, q_hi, f_max = P[lay["plausible.q_lo"]], P[lay["plausible.q_hi"]], P[lay["plausible.f_max"]]
    out += [("q[0] beyond its plausible range", "q", 0, q_hi[0] + 1e-3, fault.BIT["SENSOR_RANGE"]),
            ("q[0] a jump of 40 % of its range", "q", 0, 0.5 * (q_lo[0] + q_hi[0]) + 0.4 * (q_hi[0] - q_lo[0]),
             fault.BIT["SENSOR_RATE"]),
            *([("f_contact[0] a jump to 0.9 f_max", "f_contact", 0, 0.9 * f_max[0], fault.BIT["SENSOR_RATE"])]
              if cyl else []),   # a torque arm's force bound is within one sample's rate bound (E-43)
            ("dq[0]=1e100", "dq", 0, 1e100, fault.BIT["SENSOR_RANGE"]),
            ("f_contact[0]=1e8 N", "f_contact", 0, 1e8, fault.BIT["SENSOR_RANGE"]),
            ("chi_d[0] 2 m off", "chi_d", 0, 1e3, fault.BIT["REFERENCE_RANGE"]),
            ("dchi_d[0]=100 m/s", "dchi_d", 0, 100.0, fault.BIT["REFERENCE_RANGE"]),
            ("ddchi_d[0]=1e4", "ddchi_d", 0, 1e4, fault.BIT["REFERENCE_RANGE"]),
            ("f_d[0]=1e8 N", "f_d", 0, 1e8, fault.BIT["REFERENCE_RANGE"]),
            *_orientation_cases(model),
            ("the tip object's mass 1e149 (overflow inside)", "state",
             state_layout(model)[f"{model.objects[-1].name}.theta_hat"].start, 1e149, fault.BIT["INTERNAL_NONFINITE"])]
    return out


def write_replay(model, d, config=None, state_every: int = 1):
    """The replay of `model` in directory d: the generated C in d/gen (with `config`, an EmitConfig),
    d/driver.c, d/inputs.bin (the valid sequence) and d/cases.bin (the valid run, then every fault
    case at FAULT_AT; of the state's entries only every `state_every`-th). → (the generated
    directory, [the driver, the C files], the number of runs, the cases)."""
    gen = d / "gen"
    write_directory(model, gen, progress=lambda *a: None, **({"config": config} if config else {}))
    ctl = Controller(model)
    step, diag = ctl.step_function(), ctl.diagnostics_function()
    ins = [(step.name_in(i), step.nnz_in(i)) for i in range(step.n_in())]
    outs = [(step.name_out(i), step.nnz_out(i)) for i in range(step.n_out())]
    (d / "driver.c").write_text(_driver(model.name, ins, outs, [
        (diag.name_out(i), diag.nnz_out(i)) for i in range(diag.n_out()) if diag.name_out(i) != "fault"]))
    seq = _sequence(model)
    np.concatenate([seq[f] for f, _ in ins if f != "state"], axis=1).astype(float).tofile(d / "inputs.bin")
    cases = [c for c in _cases(model, ins) if c[1] != "state" or c[2] % state_every == 0]
    fid = {f: i for i, (f, _) in enumerate(ins)}
    np.array([(-1, 0, 0, 0.0)] + [(FAULT_AT, fid[f], e, v) for _, f, e, v, _ in cases], float).tofile(d / "cases.bin")
    return gen, [d / "driver.c", *c_sources(gen)], len(cases) + 1, cases


@pytest.fixture(scope="module", params=["hydraulic_2dof", "hydraulic_2dof_pistons", "crane_3dof", "serial_6dof", "panda"])
def replay(request, tmp_path_factory, sanitized_object):
    name = request.param
    model = (variant("hydraulic_2dof", {"control.joint_sensors": "pistons"}) if name.endswith("_pistons")
             else variant(name, {}))
    d = tmp_path_factory.mktemp(name)
    gen, sources, runs, cases = write_replay(model, d)
    exe = d / "driver"
    r = subprocess.run([_cc(), *SANITIZE, *PEDANTIC, f"-I{gen}", str(sources[0]),
                        *map(str, sanitized_object(gen, model.name)), "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    run = subprocess.run([str(exe), str(d / "inputs.bin"), str(d / "cases.bin"), str(d / "results.bin")],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, \
        run.stderr[-3000:]
    nu = model.n_dof
    res = np.fromfile(d / "results.bin").reshape(runs, STEPS, -1)
    return model, cases, res, nu


def test_valid_replay_has_no_fault(replay):
    model, _, res, nu = replay
    base = res[0]
    assert np.all(base[:, 0] == 0), base[:, 0]
    assert np.all(base[:, 1] == 1) and np.all(base[:, 2] == 1)
    assert np.max(np.abs(base[:, 3:3 + nu])) > 0, "the replay never commands anything: the test is vacuous"
    assert np.all(base[:, -3] == 1) and not np.all(base[:, -2] == 1), "the diagnostics: non-finite, or all 0"
    assert np.all(base[:, -1] == 0), "the diagnostics' code on a valid replay"


def test_every_fault_case(replay):
    model, cases, res, nu = replay
    base = res[0]
    x0 = initial_state(model)
    failures = []
    seq = _sequence(model)
    for (label, f, e, _, bit), run in zip(cases, res[1:]):
        code = int(run[FAULT_AT, 0])
        u, x_next = run[:, 3:3 + nu], run[:, 3 + nu:-3]
        reset = f == "state" or bit == fault.BIT["INTERNAL_NONFINITE"]
        sample = {s: seq[s][FAULT_AT] for s in SENSOR_FIELDS if s in seq}
        kept = reset_state(model) if reset else kept_state(model, base[FAULT_AT - 1, 3 + nu:-3], sample,
                                                          (f, e) if f in SENSOR_FIELDS else None)
        problems = []
        if not code & bit:
            problems.append(f"code {code} lacks bit {bit}")
        if np.any(u[FAULT_AT] != 0.0):
            problems.append(f"u = {u[FAULT_AT]} on the fault")
        if f == "params":      # the screening's holds and ages follow the very bounds that are bad
            lay = state_layout(model)
            for b in lay.blocks:
                if b.name.startswith(("held.", "age.")):
                    kept[b.slice] = x_next[FAULT_AT][b.slice]
        if not np.array_equal(x_next[FAULT_AT], kept):
            problems.append("state_next is not the kept state")
        if not (np.all(run[:, 1] == 1) and np.all(run[:, 2] == 1)):
            problems.append("a non-finite output or state")
        if not (np.all(run[:, -3] == 1) and run[FAULT_AT, -2] == 1):
            problems.append("the diagnostics are non-finite, or not 0 on the fault")
        if not np.array_equal(run[:, -1], run[:, 0]):
            problems.append(f"the diagnostics' codes {run[:, -1]} are not the step's")
        if np.any(run[:FAULT_AT, 0] != 0) or np.any(run[FAULT_AT + 1:, 0] != 0):
            problems.append(f"codes around the fault {run[:, 0]}")
        # carries on: the last command is near the unfaulted run's (one skipped or restarted step)
        gap = float(np.max(np.abs(u[-1] - base[-1, 3:3 + nu])))
        if f != "state" and gap > 0.05 * max(1.0, float(np.max(np.abs(base[-1, 3:3 + nu])))):
            problems.append(f"does not recover: |u - u_base| = {gap:.3g} at the end")
        if problems:
            failures.append(f"{label}: " + "; ".join(problems))
    assert not failures, "\n".join(failures)
    assert len(cases) >= 3 * (model.n_dof * 2) + len(x0)
    if "pa" not in [f for _, f, _, _, _ in cases]:          # an ideal-actuator step has no pressure ports
        assert not any(j.actuator.type == "hydraulic_cylinder" for j in model.joints)


def test_casadi_function_carries_the_same_contract(emitted):
    """The .casadi file (the CasADi interface of the same expression graph) fails safe too."""
    import casadi as ca
    model, d = emitted["hydraulic_2dof"]
    f = ca.Function.load(str(d / "hydraulic_2dof_controller_step.casadi"))
    seq = _sequence(model)
    x0 = initial_state(model)
    args = {"state": x0, **{k: v[0] for k, v in seq.items()}}
    ok = f(**args)
    assert float(ok["fault"]) == 0 and np.all(np.isfinite(np.array(ok["state_next"])))
    bad = f(**{**args, "q": np.array([np.nan, seq["q"][0, 1]])})      # before any good sample: a fault
    assert int(float(bad["fault"])) & fault.BIT["SENSOR_NONFINITE"]
    sample = {s: seq[s][0] for s in SENSOR_FIELDS}
    assert np.all(np.array(bad["u"]) == 0)
    np.testing.assert_array_equal(np.array(bad["state_next"]).ravel(), kept_state(model, x0, sample, ("q", 0)))
    x_bad = x0.copy()
    x_bad[3] = np.inf
    reset = f(**{**args, "state": x_bad})
    assert float(reset["fault"]) == fault.BIT["STATE_NONFINITE"]
    assert np.array_equal(np.array(reset["state_next"]).ravel(), reset_state(model))
    for k, v in bad.items():
        assert np.all(np.isfinite(np.array(v))), k
