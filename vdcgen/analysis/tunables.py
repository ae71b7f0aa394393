"""The controller's tunables: every runtime gain the analysis can blame, as a spec key and the
entries of the params vector it sets (vdcgen.controller.params), so that one build of the loop
(vdcgen.analysis.loop.bind_params) evaluates any value of it, and a chosen value is written back
as the spec key it came from (docs/tune.md).

A tunable is one positive scalar s, a factor on its entries of the spec's params vector P₀:
P[entries] = s · P₀[entries]. Its spec key and value (`spec_value(s)`):

    <object>.K                 control.objects.<object>.bandwidth   K_A = bandwidth · M_A (P-22)
                               (or .K, the spec's K_A times s, when the spec gives K)
    <joint>.k_x, .k_f          actuators.<actuator>.control.k_x, k_f          the force loop (E-20)
    <joint>.force_rate_cutoff  actuators.<actuator>.control.force_rate_cutoff the ḟ_pr filter (E-25)
    filter_cutoff              control.filter_cutoff       the joint-rate and q̈_r low-passes (E-24), (E-25)
    force_filter_cutoff        contact.force_filter        the contact force's low-pass (E-25)

Not tunables: the target impedance D_d, K_d (what the user asks the machine to render; Λ_f, Λ_χ
follow from it by Condition 1 (P-32), (P-33)), ρ (the linearisation holds θ̂), the plausibility
and supervision parameters (they never act at rest), a gain whose spec value is 0 (a factor cannot
move it: give it a value to tune).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..controller import actuators as kinds
from ..controller.params import default_params, param_layout


@dataclass(frozen=True)
class Tunable:
    name: str                    # the params block: "lift.k_f", "object_1.K", "filter_cutoff"
    key: tuple[str, ...]         # the spec key it is written to (a spec_overrides path)
    entries: tuple[int, ...]     # of the params vector
    base: tuple[float, ...]      # the spec's value of the key: a scalar (1-tuple), or K_A's entries
    unit: str

    @property
    def path(self) -> str:
        return ".".join(self.key)

    def spec_value(self, s: float):
        """The key's value at factor s: a scalar rounded to 4 significant digits, or K_A's list."""
        v = [_round(b * s) for b in self.base]
        return v[0] if len(v) == 1 else v

    def factor_of(self, s: float) -> float:
        """The factor the written (rounded) value realises: what the written spec runs."""
        b, v = self.base[0], np.atleast_1d(self.spec_value(s))[0]
        return float(v / b)


def _round(x: float) -> float:
    return float(f"{x:.4g}")


def tunables(model) -> tuple[Tunable, ...]:
    """The tunables of `model`'s controller (the module docstring), in params order."""
    lay, spec = param_layout(model), model.spec
    P = default_params(model)

    def entries(block: str) -> tuple[int, ...]:
        s = lay[block]
        return tuple(range(s.start, s.stop))

    out = []
    for o in model.objects:
        c = spec.control.for_object(o.name)
        if c.bandwidth is not None:
            out.append(Tunable(f"{o.name}.K", ("control", "objects", o.name, "bandwidth"), entries(f"{o.name}.K"),
                               (float(c.bandwidth),), "1/s"))
        else:
            K = np.asarray(c.K, float)
            base = tuple(np.diag(K)) if lay.size_of(f"{o.name}.K") == 6 else tuple(K.flatten())
            out.append(Tunable(f"{o.name}.K", ("control", "objects", o.name, "K"), entries(f"{o.name}.K"),
                               tuple(float(b) for b in base), "N/m, N m/rad"))
    for j in model.joints:
        kind = kinds.of(j)
        for g in kind.GAINS:
            out.append(Tunable(f"{j.name}.{g}", ("actuators", j.actuator.name, "control", g), entries(f"{j.name}.{g}"),
                               (float(P[lay[f"{j.name}.{g}"]][0]),), _UNITS.get(g, "")))
    out.append(Tunable("filter_cutoff", ("control", "filter_cutoff"), entries("filter_cutoff"),
                       (float(spec.control.filter_cutoff),), "Hz"))
    if lay.has("force_filter_cutoff"):
        out.append(Tunable("force_filter_cutoff", ("contact", "force_filter", "cutoff"), entries("force_filter_cutoff"),
                           (float(spec.contact.force_filter.cutoff),), "Hz"))
    return tuple(t for t in out if all(b > 0 for b in t.base))


_UNITS = {"k_x": "m (force loop)", "k_f": "m²/(N s)", "force_rate_cutoff": "Hz"}


def params_at(P0: np.ndarray, chosen: tuple[Tunable, ...], factors) -> np.ndarray:
    """P₀ with each tunable's entries times its factor."""
    P = np.array(P0, float)
    for t, s in zip(chosen, factors):
        P[list(t.entries)] = P0[list(t.entries)] * s
    return P


def overlay(chosen: tuple[Tunable, ...], factors) -> dict:
    """The spec_overrides mapping that sets each tunable whose factor is not 1 (actuators by name)."""
    out: dict = {}
    for t, s in zip(chosen, factors):
        if math.isclose(s, 1.0, rel_tol=1e-12):
            continue
        node = out
        for k in t.key[:-1]:
            node = node.setdefault(k, {})
        node[t.key[-1]] = t.spec_value(s)
    return out


def tuned_spec_text(all_tunables, spec_path, factors: dict, margin: float | None = None, ks=(), scenarios=(),
                    extra: dict | None = None) -> tuple[list, str]:
    """(changes [(key, old, new)], the tuned spec's text): the spec's YAML tree with the overlay of
    `factors` {tunable name: factor} merged in as a scenario's spec_overrides would be, written by
    the spec writer with a header naming the changes (the original's comments are not kept); `extra`
    a spec_overrides mapping merged in first (vdcgen tune's force filter)."""
    from pathlib import Path
    from ..sim import overrides
    from ..sim.preflight import _spec_tree
    from ..spec.writer import spec_text
    from ..guards import read_text
    spec_path = Path(spec_path)
    tun = [t for t in all_tunables if t.name in factors]
    ov = overlay(tuple(tun), [factors[t.name] for t in tun])
    changes = [(t.path, value_text(t.spec_value(1.0)), value_text(t.spec_value(factors[t.name]))) for t in tun]
    text, _ = read_text(spec_path, "a YAML spec")
    tree = _spec_tree(text, str(spec_path))
    if extra:
        tree = overrides.merge(tree, extra, _NoScenario(), {})
        spec_tree = _spec_tree(text, str(spec_path))
        changes += [(".".join(path), _shown_any(_get(spec_tree, path)), _shown_any(v)) for path, v in _leaves(extra)]
    tree = overrides.plain(overrides.merge(tree, ov, _NoScenario(), {}))
    dropped = _absolute_ranges(tree, tun)
    changes += [(f"retune.{n}", "an absolute range", "removed: it did not hold the tuned value") for n in dropped]
    header = [f"Tuned by vdcgen tune from {spec_path.name} for {', '.join(scenarios)}"
              + (f" at k = {', '.join(f'{k:.3g}' for k in ks)} N/m" if ks else "") + ".",
              *([f"The least damping margin (E-60) at the spec's values: {margin:.3f}."] if margin is not None else []),
              *([f"{k}: {a} -> {b}" for k, a, b in changes] or ["No key changed."])]
    return changes, spec_text(tree, header=header)


def _absolute_ranges(tree: dict, tun) -> list[str]:
    """Remove from `tree` the retune entries of changed tunables given as absolute [lo, hi] (the
    parser refuses a range that does not hold the spec's value; a {scale: …} range moves with it)."""
    box = tree.get("retune") or {}
    out = [t.name for t in tun if t.name in box and not isinstance(box[t.name], dict)]
    for n in out:
        del box[n]
    if "retune" in tree and not box:
        del tree["retune"]
    return out


class _NoScenario:
    """The merge's error sink: the overlay's keys come from the spec's own tunables, so a key it
    cannot place is a bug of this module, not bad input."""

    def error(self, path, problem, *rest, **kw):
        raise RuntimeError(f"the tuned spec's overlay: {path} {problem}")


def value_text(v) -> str:
    """A tunable's spec value (a number, or K_A's list) as the changes and the remedy show it."""
    return f"{v:g}" if isinstance(v, float) else "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _leaves(d: dict, path=()) -> list:
    """(key path, value) of every non-mapping value of a nested mapping."""
    out = []
    for k, v in d.items():
        out += _leaves(v, path + (k,)) if isinstance(v, dict) else [(path + (k,), v)]
    return out


def _get(tree, path):
    """The value at a key path of the spec's tree, entries of a named list by their name."""
    for k in path:
        if isinstance(tree, list):
            tree = next((e for e in tree if isinstance(e, dict) and e.get("name") == k), None)
        else:
            tree = tree.get(k) if isinstance(tree, dict) else None
    return tree


def _shown_any(v) -> str:
    if v is None:
        return "none"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {x}" for k, x in v.items()) + "}"
    return str(v)
