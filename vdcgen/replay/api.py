"""`vdcgen replay SPEC LOG -o DIR` (docs/identify.md, Replay): the generated step, compiled as
`simulate` compiles it (vdcgen.sim.loop), run sample by sample on a log's sensors and references
(vdcgen.logs), its state carried from NAME_init (the first q as the rate estimate's last reading,
as the loop starts it), the spec's runtime parameters; its commands, fault codes and power flows
(`<name>_diagnostics`: p_G (P-10), the actuators' VPFs) beside the logged ones in DIR/replay.csv,
the differences and fault episodes in DIR/report.md, the commands in DIR/commands.png.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..controller.params import default_params
from ..controller.step import initial_state, state_layout
from ..logs import read_log
from ..model import Model
from ..output_paths import atomic_write, replace_dir, write_marker
from ..sim.loop import load_controller
from ..sim.replay import StepInputs, full_scale, replay
from ..spec import load_spec
from .report import report_lines, table_text

MARKER = "outputs.json"
OUTPUTS = ("generated", "replay.csv", "report.md", "commands.png")


def controller_spec(spec_path, scenario, work_dir: Path):
    """The spec the step is compiled from: the spec, or with a scenario its merge as `simulate`
    compiles it (its spec_overrides and force choice: vdcgen.sim.preflight.controller_spec)."""
    if scenario is None:
        return load_spec(spec_path)
    from ..sim.preflight import bind, controller_spec as merged
    sc = bind(scenario, load_spec(spec_path))
    return merged(spec_path, sc, work_dir)[0]


def replay_log(spec_path, log_path, out_dir, scenario=None, progress=print, force: bool = False,
               plots: bool = True, real: str = "double") -> dict:
    """Replay `log_path` with the step of `spec_path` (and `scenario`'s overrides) into `out_dir`;
    returns the report's numbers. A bad log is a SpecError before anything is compiled. `real`:
    the type the step computes in (a `simulate --real float` log replays with the float step)."""
    out = Path(out_dir)
    done: dict = {}

    def build(tmp: Path) -> None:
        write_marker(tmp, MARKER, OUTPUTS)
        spec = controller_spec(spec_path, scenario, tmp / "generated" / "specs")
        log = read_log(log_path, Model(spec))                  # exit 2 before compiling
        progress(f"replaying {log.samples} samples of {log_path} with {spec.name}'s step")
        model, h = load_controller(spec, tmp / "generated", lambda msg: progress(msg.replace(str(tmp), str(out))),
                                   real=real, diagnostics=True)
        step, diag = h[f"{model.name}_controller_step"], h[f"{model.name}_diagnostics"]
        state0 = initial_state(model)
        lay = state_layout(model)
        if lay.has("q_prev"):                  # the rate estimate's last reading, as vdcgen.sim.loop starts it
            state0[lay["q_prev"]] = log.series["q"][0]
        series = {k: v for k, v in log.series.items() if k not in ("t", "u", "fault")}
        series["params"] = np.repeat(np.asarray(default_params(model), float).reshape(1, -1), log.samples, axis=0)
        inputs = StepInputs(series, state0)
        rp = replay(step, inputs)
        dg = replay(diag, inputs, states=rp.state).outputs        # the step's state at each sample
        result = _result(model, log, rp, dg)
        atomic_write(tmp / "replay.csv", table_text(model, log, rp, dg))
        if plots:
            from .plots import plot_commands
            plot_commands(model, log, rp, tmp / "commands.png")
        atomic_write(tmp / "report.md", "\n".join(report_lines(model, log, result, spec_path, scenario)) + "\n")
        done.update(result)

    replace_dir(out, build, MARKER, force)
    progress(f"  wrote {out}/report.md")
    return done


def _result(model, log, rp, dg) -> dict:
    """The numbers of the report: per command max |Δu| over full scale and its time, whether every
    command is the logged one to the last bit, the fault codes' agreement."""
    t, full = log.series["t"][:, 0], full_scale(model)
    out = {"samples": log.samples, "log_meta": log.meta, "spec_sha256": model.spec.source_sha256,
           "fault": rp.fault, "p_G": dg["p_G"][:, 0], "t": t}
    if log.has("u"):
        u_log = log.series["u"]
        d = np.abs(rp.u - u_log) / full
        k = np.argmax(d, axis=0)
        out["commands"] = [{"joint": j.name, "max_du_full_scale": float(d[k[i], i]), "at_s": float(t[k[i]]),
                            "differ": int(np.count_nonzero(rp.u[:, i] != u_log[:, i]))}
                           for i, j in enumerate(model.joints)]
        out["bit_for_bit"] = bool(np.array_equal(rp.u, u_log))
    if log.series["fault"] is not None:
        out["fault_differ"] = int(np.count_nonzero(rp.fault != log.series["fault"]))
        out["fault_logged"] = log.series["fault"]
    return out
