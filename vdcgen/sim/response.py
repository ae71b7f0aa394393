"""The controller's response to each injected fault and retune (summary.json `injections`), and
the faults nothing injected explains (`unexplained_faults`; `vdcgen simulate` exits 1 on them).

Per event, with k0 its first sample, n its samples (0 for a retune) and k1 = k0 + n the first
sample after it (a retune: k1 = k0, the first sample with the new parameters):

- Δu_k = u_k − u_{k−1}, the change of the computed command between consecutive samples, as a
  fraction of full command (a valve's u; an ideal actuator's torque over its effort limit);
  `du_during` the largest |Δu| over the fault's own samples k0 … k1 − 1 (null for a retune),
  `du_sample_after` |Δu_k1|, `du_second_after` the largest over k1 … k1 + 1 s; each
  {"each": per actuator, "max": the largest};
- `max_cartesian_error_m`: the largest ‖χ_d − χ‖ on the linear task axes over k0 … k1 + 1 s
  (in contact it holds the impedance's intended offset, as max_cartesian_error_m does);
- `faulted_samples` and `fault_bits` (bit name → samples with it) over k0 … k1 + 1 s;
  `faulted_after`: the faulted samples that follow k1 − 1 without a break (a fault the step keeps
  or latches after the injection ended).

A faulted sample (fault code ≠ 0) is explained by an injected fault when it lies in the fault's
samples or in the unbroken run of faulted samples continuing them, and by a retune when its code
is PARAMS_INVALID alone, from the retune on (the step refusing the injected parameters). Every
other faulted sample is unexplained: `unexplained_faults` {"samples", "bits": name → samples,
"first_s"}.
"""
from __future__ import annotations

import numpy as np

from ..controller.fault import BIT, FAULTS
from ..controller.step import STATUS

SECOND = 1.0          # s: the window after an event


HELD_BITS = sum(b for k, b in STATUS.items() if k.endswith("_held"))   # a sensor held (docs/c-api.md, `status`)

def bit_counts(codes) -> dict[str, int]:
    """bit name → how many of `codes` carry it (a bit FAULTS does not name: 'bit <value>')."""
    codes = np.asarray(codes, np.int64)
    out, known = {}, 0
    for f in FAULTS:
        c = int(np.count_nonzero(codes & f.bit))
        known |= f.bit
        if c:
            out[f.name] = c
    rest = np.bitwise_or.reduce(codes & ~known) if codes.size else 0
    for b in range(63):
        if rest >> b & 1:
            out[f"bit {1 << b}"] = int(np.count_nonzero(codes & (1 << b)))
    return out


def _du(du, sl) -> dict | None:
    part = du[sl]
    if part.size == 0:
        return None
    each = part.max(axis=0)
    return {"each": [float(v) for v in each], "max": float(each.max()) if each.size else 0.0}


def _run_after(faulted, k1: int) -> int:
    """How many faulted samples follow k1 − 1 without a break (0 if k1 − 1 was not faulted)."""
    if k1 == 0 or k1 > len(faulted) or not faulted[k1 - 1]:
        return 0
    rest = faulted[k1:]
    clear = np.flatnonzero(~rest)
    return int(clear[0]) if clear.size else int(rest.size)


def injection_keys(rec: dict, info: dict, commands, cartesian) -> dict:
    """`injections` (one record per event) and `unexplained_faults` (module docstring).
    `commands`: u as fractions of full command, per sample; `cartesian`: ‖χ_d − χ‖ (linear axes)."""
    Ts, events = info["Ts"], info.get("injections", [])
    codes = np.asarray(rec["fault"]).astype(np.int64)
    K = len(codes) - 1
    faulted = codes != 0
    # the step's status bits of a sensor held at its last good value (vdcgen.controller.step.STATUS)
    status = np.asarray(rec.get("status", np.zeros(len(codes)))).astype(np.int64)
    held = (status & HELD_BITS) != 0
    du = np.abs(np.diff(commands, axis=0, prepend=commands[:1]))
    second = int(round(SECOND / Ts))
    explained = np.zeros(len(codes), bool)
    out = []
    for e in events:
        k0, k1 = e.first, e.first + e.samples
        window = slice(k0, min(k1 + second, K) + 1)
        r = e.record()
        r.update(t_s=float(k0 * Ts), du_during=_du(du, slice(k0, k1)) if e.samples else None,
                 du_sample_after=_du(du, slice(k1, k1 + 1)), du_second_after=_du(du, slice(k1, window.stop)),
                 max_cartesian_error_m=float(np.max(cartesian[window])) if cartesian is not None else None,
                 faulted_samples=int(np.count_nonzero(faulted[window])), fault_bits=bit_counts(codes[window][faulted[window]]),
                 held_samples=int(np.count_nonzero(held[window])))
        if e.kind == "fault":
            after = _run_after(faulted, k1)
            r["faulted_after"] = after
            explained[k0:k1 + after] = True
        else:
            explained[k0:] |= codes[k0:] == BIT["PARAMS_INVALID"]
        out.append(r)
    alone = faulted & ~explained
    idx = np.flatnonzero(alone)
    unexplained = {"samples": int(idx.size), "bits": bit_counts(codes[alone]),
                   "first_s": float(idx[0] * Ts) if idx.size else None}
    return {"injections": out, "unexplained_faults": unexplained, "unexplained_fault_samples": int(idx.size),
            "max_injection_du": max([_worst(r) for r in out], default=None)}


def _worst(r: dict) -> float:
    """The largest |Δu| of an event's own samples and the sample after it."""
    return max((r[k]["max"] for k in ("du_during", "du_sample_after") if r.get(k)), default=0.0)


def unexplained_message(s: dict, out) -> str | None:
    """The one line of `vdcgen simulate` for faults nothing injected explains (None: there are none)."""
    u = s.get("unexplained_faults") or {}
    if not u.get("samples"):
        return None
    bits = ", ".join(f"{b} ({n})" for b, n in u["bits"].items())
    injected = " where no fault was injected" if s.get("injections") else ""
    return (f"error: {s['scenario']}: the controller faulted on {u['samples']} samples{injected}, first at "
            f"t = {u['first_s']:.4g} s (bits: {bits}); {out}/summary.json has \"unexplained_faults\"")
