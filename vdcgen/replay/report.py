"""vdcgen replay's outputs as text: replay.csv (the logged and replayed commands, fault codes, power
flows) and report.md (the differences, the fault episodes by fault name)."""
from __future__ import annotations

import numpy as np

from ..controller.fault import FAULTS
from ..controller import actuators as kinds


def episodes(t, fault) -> list[tuple[float, float, int, list[str]]]:
    """(start, end, samples, fault names) of every run of samples with the same nonzero fault code."""
    out, k, n = [], 0, len(fault)
    while k < n:
        if fault[k] == 0:
            k += 1
            continue
        e = k
        while e + 1 < n and fault[e + 1] == fault[k]:
            e += 1
        out.append((float(t[k]), float(t[e]), e - k + 1, [f.name for f in FAULTS if int(fault[k]) & f.bit]))
        k = e + 1
    return out


def table_text(model, log, rp, dg) -> str:
    """replay.csv: t, per joint the logged u (when the log has it) and the replayed u, the fault
    codes, p_G and each hydraulic actuator's VPF (W); floats as repr (they read back exactly)."""
    has_u, has_fault = log.has("u"), log.series["fault"] is not None
    cols, head = [log.series["t"][:, 0]], ["t (s)"]
    for i, j in enumerate(model.joints):
        unit = "1" if j.actuator.pressures else kinds.of(j).command_unit(j.actuator, j)
        if has_u:
            cols.append(log.series["u"][:, i])
            head.append(f"u[{j.name}] ({unit})")
        cols.append(rp.u[:, i])
        head.append(f"u_replay[{j.name}] ({unit})")
    ints = []
    if has_fault:
        ints.append(len(cols))
        cols.append(log.series["fault"])
        head.append("fault (1)")
    ints.append(len(cols))
    cols.append(rp.fault)
    head.append("fault_replay (1)")
    cols.append(dg["p_G"][:, 0])
    head.append("p_G (W)")
    vpf = dg.get("actuator_vpf")
    for i, j in enumerate(kinds.reads_pressures(model)):
        cols.append(vpf[:, i])
        head.append(f"vpf[{j.name}] (W)")
    lines = [",".join(head)]
    data = [np.asarray(c).tolist() for c in cols]
    for row in zip(*data):
        lines.append(",".join(str(int(v)) if i in ints else repr(float(v)) for i, v in enumerate(row)))
    return "\n".join(lines) + "\n"


def report_lines(model, log, r: dict, spec_path, scenario) -> list[str]:
    """report.md: what ran on what, each command's largest difference, the fault episodes."""
    meta = log.meta
    lines = ["# vdcgen replay", "",
             f"Spec `{spec_path}`" + (f" with scenario `{scenario.name}`'s overrides" if scenario else "")
             + f" (the controller spec's sha256 {r['spec_sha256'][:12]}); log `{log.file}`, {r['samples']} samples "
             f"at Ts = {model.spec.sample_time:g} s; the spec's runtime parameters; state from NAME_init.", ""]
    logged = meta.get("controller_spec_sha256")
    if logged and logged != r["spec_sha256"]:
        lines += [f"**The log was written by another controller spec** (sha256 {logged[:12]}, "
                  f"{meta.get('generator', '?')}): differences are expected.", ""]
    if "commands" in r:
        lines += ["| command | max abs(Δu) / full scale | at t (s) | samples that differ |", "|---|---|---|---|"]
        lines += [f"| u[{c['joint']}] | {c['max_du_full_scale']:.3g} | {c['at_s']:.4g} | {c['differ']} |"
                  for c in r["commands"]]
        lines += ["", "Every replayed command equals the logged one to the last bit." if r["bit_for_bit"]
                  else "The replayed commands differ from the logged ones.", ""]
    else:
        lines += ["The log has no `u[...]` columns: the replayed commands are not compared.", ""]
    if "fault_differ" in r:
        lines += [f"Fault codes: {r['fault_differ']} samples differ from the logged ones.", ""]
    t = r["t"]
    for title, fault in (("replayed", r["fault"]), ("logged", r.get("fault_logged"))):
        if fault is None:
            continue
        ep = episodes(t, fault)
        lines += [f"## Fault episodes ({title}): {len(ep)}", ""]
        if ep:
            lines += ["| start (s) | end (s) | samples | faults |", "|---|---|---|---|"]
            lines += [f"| {a:.4g} | {b:.4g} | {n} | {', '.join(names)} |" for a, b, n, names in ep[:50]]
            if len(ep) > 50:
                lines.append(f"| … | | | {len(ep) - 50} more |")
        lines.append("")
    lines += [f"Power flows: p_G (P-10) over the run from {float(np.min(r['p_G'])):.3g} to "
              f"{float(np.max(r['p_G'])):.3g} W (replay.csv has every sample, with each hydraulic actuator's VPF)."]
    return lines
