"""The state a faulted step leaves, as docs/c-api.md states it (the fault contract), written from
the documented block names: the test's own statement of the contract, not the step's code."""
import numpy as np

from vdcgen.controller.step import initial_state, state_layout

# what bridges time from one sample to the next (docs/c-api.md): re-initialised on a fault
BRIDGING = {"f_pr_prev", "df_pr_filtered", "dq_r_prev", "ddq_r_filt", "q_prev", "dq_filt", "f_filt",
            "f_filt_rate", "dq_prev", "ddq_filt"}


def kept_state(model, x, samples: dict | None = None, bad: tuple | None = None) -> np.ndarray:
    """x after a fault on a sample whose sensors are `samples` (name → values), every one of them
    plausible (held := sample, age := 0) but `bad` = (name, entry), whose hold stays and whose age
    counts on; None: the holds and ages as they were in x."""
    lay, x0 = state_layout(model), initial_state(model)
    out = np.array(x, float).copy()
    for b in lay.blocks:
        leaf = b.name.split(".")[-1]
        if leaf in BRIDGING:
            out[b.slice] = x0[b.slice]
        elif b.name in ("started", "recovery", "u_prev"):
            out[b.slice] = 0.0
    for name, value in (samples or {}).items():
        if lay.has(f"held.{name}"):
            held, age = lay[f"held.{name}"], lay[f"age.{name}"]
            keep = out[held.start + bad[1]] if bad and bad[0] == name else None
            out[held], out[age] = value, 0.0
            if keep is not None:
                out[held.start + bad[1]] = keep
                a = x[age.start + bad[1]]
                out[age.start + bad[1]] = a + 1 if a >= 0 else -1.0
    return out


def reset_state(model) -> np.ndarray:
    """The initial state with the command's ramp at 0: what a reset leaves."""
    x0 = initial_state(model)
    x0[state_layout(model)["recovery"]] = 0.0
    return x0


def without_rate_bounds(model) -> np.ndarray:
    """The spec's runtime parameters with every rate bound of the screening (E-44) made vacuous:
    for tests that drive the step with unrelated samples one after the other."""
    from vdcgen.controller.params import default_params, param_layout
    lay, P = param_layout(model), default_params(model)
    for b in ("plausible.rate", "plausible.p_rate", "plausible.f_stiffness"):
        if lay.has(b):
            P[lay[b]] *= 1e9
    return P
