"""A run's step inputs, recorded, and a controller step replayed on them (issue 25: the float step
against the double step over closed-loop trajectories).

`vdcgen.sim.loop.run` records every input the step read at every sample: the reference (χ_d,
χ̇_d, χ̈_d, f_d: rec's series), the sensors after any injection (rec's `sensed_*`), the params
(rec's `retune_params`, one row without a retune) and the first state (info's `state0`). The
state of later samples is the step's own `state_next`, so replaying the same step carrying its own
state reproduces the run (`replay(step, inputs)`; tests/sim/test_float_loop.py checks u, the
fault codes and θ̂ bit for bit), and that replay's states are the recorded state inputs.

Two ways of replaying another build of the step (the float build) on those inputs:

- **open loop per sample** (`states=` the reference replay's states): each sample is given the
  recorded state input, so a difference is one step's own (its arithmetic, and rounding the
  inputs and the state to its type);
- **carrying its own state** (`states=None`): state_next fed back from `state0`, so what one step
  leaves in its state (filters, differences over Ts, θ̂) carries into the next; the sensors stay
  the recorded ones (no loop closes through the plant: `simulate --real float` closes it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..controller.step import command_limit

REFERENCE = ("chi_d", "dchi_d", "ddchi_d", "f_d")        # rec's series of the same names
SENSED = ("q", "dq", "pa", "pb", "f_contact")            # rec's sensed_<port>


@dataclass(frozen=True)
class StepInputs:
    """Every input of the step at samples 0 … N but the state: `series[port]` is (N + 1, size);
    `state0` the first state input."""
    series: dict
    state0: np.ndarray

    @property
    def samples(self) -> int:
        return len(next(iter(self.series.values())))


@dataclass(frozen=True)
class Replay:
    """A step evaluated at every sample: `state` its state input, and its outputs by name (u,
    state_next, fault, ...; (N + 1, size) each)."""
    state: np.ndarray
    outputs: dict

    @property
    def u(self) -> np.ndarray:
        return self.outputs["u"]

    @property
    def fault(self) -> np.ndarray:
        return self.outputs["fault"][:, 0].astype(np.int64)


class KeptBuilder:
    """A `loop.run` builder (vdcgen.sim.loop.build_controller with `real`) that keeps the (model,
    step) it built in `built`: the step a replay of the run's record calls."""

    def __init__(self, real: str = "double"):
        self.real, self.built = real, None

    def __call__(self, spec, gen_dir, progress):
        from .loop import build_controller
        self.built = build_controller(spec, gen_dir, progress, real=self.real)
        return self.built


def recorded(rec: dict, info: dict) -> StepInputs:
    """The step inputs of a run of vdcgen.sim.loop.run. A run with a retune is refused: its params
    change at samples the record does not keep."""
    params = np.asarray(rec["retune_params"], float)
    if len(params) != 1:
        raise ValueError("a run with a retune is not replayed: the record keeps its params, not the samples they changed at")
    N = len(rec["t"])
    series = {nm: np.asarray(rec[nm], float) for nm in REFERENCE}
    series.update({nm: np.asarray(rec[f"sensed_{nm}"], float) for nm in SENSED if rec[f"sensed_{nm}"].shape[1]})
    series["params"] = np.repeat(params, N, axis=0)
    return StepInputs(series, np.asarray(info["state0"], float))


def replay(step, inputs: StepInputs, states: np.ndarray | None = None, carried=None) -> Replay:
    """`step` (a harness CFunction, any casadi_real: its inputs are rounded to it, its outputs
    returned as float64) at every sample of `inputs`: given `states[k]` as sample k's state (open
    loop), or, with states None, its own state_next fed back from inputs.state0. With `states` and
    `carried` (indices into the state), those entries are its own instead (fed back). A function
    with the step's inputs but no state_next (`<name>_diagnostics`) takes `states`."""
    names, N = step.input_names, inputs.samples
    missing = [nm for nm in names[1:] if nm not in inputs.series]
    if names[0] != "state" or missing:
        raise ValueError(f"{step.name}: its inputs {', '.join(missing) or names[0]} are not in the record")
    columns = [inputs.series[nm] for nm in names[1:]]
    outs = {nm: np.zeros((N,) + shape if shape else (N, 1)) for nm, shape in zip(step.output_names, step.output_shapes)}
    x_in = np.zeros((N, len(inputs.state0)))
    x = inputs.state0
    for k in range(N):
        x_in[k] = x if states is None else states[k]
        if states is not None and carried is not None:
            x_in[k, carried] = x[carried]
        got = step(x_in[k], *[c[k] for c in columns])
        for nm, v in zip(step.output_names, got):
            outs[nm][k] = v.reshape(outs[nm][k].shape)
        if states is None or carried is not None:
            x = outs["state_next"][k]
    return Replay(x_in, outs)


def full_scale(model) -> np.ndarray:
    """Each command's full scale (the controller's joints): a valve's 1, an ideal actuator's effort
    limit (1 where it has none)."""
    return np.array([command_limit(j) or 1.0 for j in model.joints], float)


def command_difference(u, u_ref, full) -> dict:
    """max and rms over samples and commands of |u − u_ref| / full scale; `worst` (sample, command)."""
    d = np.abs(np.asarray(u) - np.asarray(u_ref)) / full
    k, i = np.unravel_index(int(np.argmax(d)), d.shape)
    return {"max": float(d.max()), "rms": float(np.sqrt(np.mean(d ** 2))), "worst": (int(k), int(i))}


def fault_agreement(a: Replay, b: Replay) -> dict:
    """Samples where the fault codes differ, and where each faulted."""
    return {"differ": int(np.count_nonzero(a.fault != b.fault)), "faulted": int(np.count_nonzero(a.fault)),
            "faulted_reference": int(np.count_nonzero(b.fault))}
