"""Faults injected into a run: sensor faults and runtime-parameter changes (scenario keys
`sensor_faults` and `retune`), parsed with the scenario, bound to the controller's spec before
anything is compiled, and applied by the loop (vdcgen.sim.loop) to the step's inputs.

    sensor_faults:              # what the controller reads, after the sensor models (encoder
      - {at: 4.5, samples: 1, signal: f_contact, index: 1, value: -1.0e+6}   # quantisation,
      - {at: 4.5, samples: 5, signal: pa, index: 0, value: .nan}             # pressure noise)
      - {at: 4.5, samples: 1, signal: q, index: 0, add: 0.02}                # and before the step
    retune:                     # the step's `params` input from `at` on (vdcgen.controller.params)
      - {at: 4.5, params: {K_d: {scale: [1, 10]}, D_d: [1.0e+4, 1.0e+4], filter_cutoff: 100}}

A fault starts at the first sample t_k = k Ts at or after `at` and lasts `samples` samples; on
each, the reading is replaced by `value` (any number, .nan or .inf) or has `add` added. Signals
are the step's sensor inputs, indexed as the step reads them: `q`, `dq` (per joint, as the step
gets them: with `control.joint_sensors: pistons` a cylinder joint's entries carry the piston's x
and ẋ), `pa`, `pb` (per cylinder), `f_contact` (per task axis), and `x_p`, the piston position
of cylinder i, which is the q entry of its joint and exists only with joint_sensors: pistons.
The command's computation delay (`delay`) acts after the step, so it does not delay a fault.

A retune sets, scales or replaces parameter blocks of the step's `params` input (the blocks of
`vdcgen.controller.params.param_layout`, the manifest's params_layout): a number (every entry),
a list (one per entry) or {scale: s} (a number or a list), applied in order to the parameters in
force at that time, from that sample to the end of the run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import shown
from ..plant.actuators import hydraulic, kind

SIGNALS = ("q", "dq", "pa", "pb", "f_contact", "x_p")
FAULT_KEYS = ["at", "samples", "signal", "index", "value", "add"]
RETUNE_KEYS = ["at", "params"]
MAX_EVENTS = 1000            # entries of sensor_faults and of retune, each
MAX_FAULT_SAMPLES = 200_000  # one fault's samples (the run's own budget, vdcgen.sim.preflight)


@dataclass(frozen=True)
class SensorFault:
    """One injected sensor fault as written (`key`: its scenario key path)."""
    at: float
    samples: int
    signal: str
    index: int
    value: float | None
    add: float | None
    key: str


@dataclass(frozen=True)
class Retune:
    """One runtime-parameter change as written: block → ("set" | "scale", number or tuple)."""
    at: float
    params: tuple
    key: str


@dataclass(frozen=True)
class Event:
    """An injection bound to the controller: the step's input `port`, its `entry` (faults), the
    first sample and how many (0 for a retune), and what it does."""
    kind: str                      # "fault" | "retune"
    label: str                     # e.g. "pa[0] = nan × 5" or "retune K_d×[1, 10]"
    key: str
    at: float
    first: int
    samples: int
    port: str = "params"
    entry: int = 0
    value: float | None = None
    add: float | None = None
    edits: tuple = ()              # retune: (slice, "set" | "scale", values)

    def record(self) -> dict:
        out = {"kind": self.kind, "label": self.label, "key": self.key, "at_s": self.at,
               "first_sample": self.first, "samples": self.samples}
        if self.kind == "fault":
            out.update(port=self.port, entry=self.entry, value=_json_number(self.value), add=self.add)
        return out


def _json_number(v):
    """A value as strict JSON allows: a NaN or infinity as its text."""
    return v if v is None or math.isfinite(v) else str(v)


# ---------------------------------------------------------------------- parsing
def _entries(node, keys, duration: float):
    """(entry, its `at`) of a list of events, each a mapping of `keys`, at most MAX_EVENTS."""
    items = node.items()
    if len(items) > MAX_EVENTS:
        raise node.error(f"has {len(items)} entries", f"at most {MAX_EVENTS}")
    return [(it.mapping(keys), it.get("at").number(nonnegative=True, hi=duration, unit="s")) for it in items]


def parse_sensor_faults(node, duration: float) -> tuple[SensorFault, ...]:
    out = []
    for it, at in _entries(node, FAULT_KEYS, duration):
        samples = it.get("samples", 1).number(lo=1, hi=MAX_FAULT_SAMPLES, unit="samples")
        if samples != int(samples):
            raise it.get("samples").error(f"is {samples:g}", f"a whole number from 1 to {MAX_FAULT_SAMPLES}")
        signal = it.get("signal").string(SIGNALS)
        index = it.get("index", 0).number(lo=0, hi=1000)
        if index != int(index):
            raise it.get("index").error(f"is {index:g}", "a whole number from 0: the entry of the signal")
        if it.has("value") == it.has("add"):
            raise it.error("has both 'value' and 'add'" if it.has("value") else "has neither 'value' nor 'add'",
                           "exactly one of value (the reading replaced: a number, .nan or .inf) and add (a number)")
        value = _any_number(it.get("value")) if it.has("value") else None
        add = it.get("add").number() if it.has("add") else None
        out.append(SensorFault(at, int(samples), signal, int(index), value, add, it.path))
    return tuple(out)


def parse_retunes(node, duration: float) -> tuple[Retune, ...]:
    out = []
    for it, at in _entries(node, RETUNE_KEYS, duration):
        pn = it.get("params").mapping()
        if not pn.value:
            raise pn.error("is empty", "at least one parameter block: {K_d: {scale: [1, 10]}}")
        blocks = []
        for name, b in pn.entries():
            if isinstance(b.value, dict):
                b.mapping(["scale"])
                s = b.get("scale")
                blocks.append((name, "scale", s.vector() if isinstance(s.value, list) else s.number()))
            elif isinstance(b.value, list):
                blocks.append((name, "set", b.vector()))
            else:
                blocks.append((name, "set", b.number()))
        out.append(Retune(at, tuple(blocks), it.path))
    return tuple(out)


def _any_number(n) -> float:
    """A number, or .nan / .inf / -.inf (a fault may inject them)."""
    v = n.value
    if isinstance(v, float) and not math.isfinite(v):
        return v
    return n.number()


# ---------------------------------------------------------------------- binding
def first_sample(at: float, Ts: float) -> int:
    """The first sample t_k = k Ts at or after `at` (a rounding error of 1e-9 Ts forgiven)."""
    return int(math.ceil(at / Ts - 1e-9))


def bind(scenario, spec, model, Ts: float, samples: int) -> tuple[Event, ...]:
    """The scenario's faults and retunes on the controller of `spec` (its Model `model`, built
    only when there is a retune: None otherwise), sorted by their first sample. Errors (SpecError
    at the scenario key) for a signal or entry the step does not have, a parameter block it does
    not have or a list of the wrong length, and an event past the run's last sample."""
    events = [_bind_fault(scenario, f, spec, Ts, samples) for f in scenario.sensor_faults]
    if scenario.retunes:
        from ..controller.params import param_layout
        lay = param_layout(model)
        events += [_bind_retune(scenario, r, lay, Ts, samples) for r in scenario.retunes]
    return tuple(sorted(events, key=lambda e: (e.first, e.kind)))


def step_signals(spec) -> dict[str, tuple[str, list[str]]]:
    """signal → (the step's input port, the name of every entry): what a fault can address."""
    joints = [j for j in spec.joints if j.type != "fixed"]
    acts = [spec.actuator_of(j.name) for j in joints]
    out = {"q": ("q", [j.name for j in joints]), "dq": ("dq", [j.name for j in joints]),
           "f_contact": ("f_contact", list(spec.contact.axes))}
    if any(hydraulic(a) for a in acts):               # the pressures of every cylinder and motor
        names = [a.name for a in acts if hydraulic(a)]
        out["pa"], out["pb"] = ("pa", names), ("pb", names)
    if spec.control.joint_sensors == "pistons" and any(kind(a).PISTON for a in acts):
        out["x_p"] = ("q", [a.name for a in acts if kind(a).PISTON])
    return out


def _bind_fault(scenario, f: SensorFault, spec, Ts: float, samples: int) -> Event:
    signals = step_signals(spec)
    has = ", ".join(f"{s}[0..{len(n) - 1}]" for s, (_, n) in signals.items())
    if f.signal not in signals:
        why = ("it has no hydraulic cylinders or motors" if f.signal in ("pa", "pb") else
               "it has no hydraulic cylinders" if not any(kind(spec.actuator_of(j.name)).PISTON
                                                          for j in spec.joints if j.type != "fixed")
               else "it reads joint angles (control.joint_sensors: angles), not piston positions")
        raise scenario.error(f"{f.key}.signal", f"{f.signal}: the controller of {spec.name} has no such input, "
                             f"as {why}", f"a signal the step reads: {has}")
    port, names = signals[f.signal]
    if f.index >= len(names):
        raise scenario.error(f"{f.key}.index", f"{f.index} is out of range for {f.signal} of {spec.name} "
                             f"({len(names)} entries: {', '.join(names)})", f"an index from 0 to {len(names) - 1}")
    entry = f.index
    if f.signal == "x_p":              # the q entry of the cylinder's joint (joint_sensors: pistons)
        joints = [j for j in spec.joints if j.type != "fixed"]
        entry = [i for i, j in enumerate(joints) if kind(spec.actuator_of(j.name)).PISTON][f.index]
    k0 = first_sample(f.at, Ts)
    if k0 + f.samples - 1 > samples:
        raise scenario.error(f"{f.key}.samples", f"{f.samples} samples from t = {k0 * Ts:g} s (sample {k0}) "
                             f"run past the run's last sample {samples} (duration {scenario.duration:g} s, "
                             f"Ts = {Ts:g} s)", f"at most {samples - k0 + 1} samples from there")
    what = f"= {f.value:g}" if f.value is not None else f"+ {f.add:g}"
    label = f"{f.signal}[{f.index}] {what} × {f.samples}"
    return Event("fault", label, f.key, f.at, k0, f.samples, port, entry, f.value, f.add)


def _bind_retune(scenario, r: Retune, lay, Ts: float, samples: int) -> Event:
    names = [b.name for b in lay.blocks]
    edits, parts = [], []
    for name, op, v in r.params:
        if name not in names:
            raise scenario.error(f"{r.key}.params.{name}", f"{shown(name)} is not a parameter block of the "
                                 "controller's step", "one of: " + ", ".join(names))
        size = lay.size_of(name)
        if isinstance(v, tuple) and len(v) != size:
            raise scenario.error(f"{r.key}.params.{name}" + (".scale" if op == "scale" else ""),
                                 f"has {len(v)} entries, but the block {name} has {size}",
                                 f"a number (every entry) or {size} numbers")
        edits.append((lay[name], op, np.asarray(v, float)))
        parts.append(f"{name}{'×' if op == 'scale' else '='}{shown(list(v) if isinstance(v, tuple) else v)}")
    k0 = first_sample(r.at, Ts)
    if k0 > samples:
        raise scenario.error(f"{r.key}.at", f"{r.at:g} s is sample {k0}, after the run's last sample {samples}",
                             f"a time up to {samples * Ts:g} s")
    return Event("retune", "retune " + ", ".join(parts), r.key, r.at, k0, 0, edits=tuple(edits))


# ---------------------------------------------------------------------- applying
def retuned(events, base) -> list[np.ndarray]:
    """The params vector from each retune on (in order), starting from `base`."""
    out, P = [], np.array(base, float)
    for e in events:
        if e.kind != "retune":
            continue
        P = P.copy()
        for sl, op, v in e.edits:
            P[sl] = P[sl] * v if op == "scale" else v
        out.append(P)
    return out


def actions(events, arg: dict, base) -> dict:
    """sample → the call that applies every injection of that sample to the step's input arrays
    `arg` (after the sensors are read, before the step): a fault on each of its samples, a
    retune (the params input, kept from then on) on its first."""
    per: dict[int, list] = {}
    for e, P in zip([e for e in events if e.kind == "retune"], retuned(events, base)):
        per.setdefault(e.first, []).append(_set_all(arg["params"], P))
    for e in events:
        if e.kind == "fault":
            act = _set(arg[e.port], e.entry, e.value) if e.value is not None else _add(arg[e.port], e.entry, e.add)
            for k in range(e.first, e.first + e.samples):
                per.setdefault(k, []).append(act)
    return {k: _all(fs) for k, fs in per.items()}


def _set_all(a, P):
    def act():
        a[:] = P
    return act


def _set(a, i, v):
    def act():
        a[i] = v
    return act


def _add(a, i, v):
    def act():
        a[i] += v
    return act


def _all(fs):
    if len(fs) == 1:
        return fs[0]

    def act():
        for f in fs:
            f()
    return act
