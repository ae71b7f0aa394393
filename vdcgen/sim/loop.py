"""Closed loop: the COMPILED generated C controller (`<name>_controller_step`, via vdcgen.harness)
in the loop with the plant, zero-order hold at Ts = spec.sample_time.

Per sample k (t_k = k Ts):
    sensors   θ_m = encoder_reading(θ) (piston or 20-bit joint encoders), pa_m, pb_m = pressure_reading(p)
              of every hydraulic actuator (cylinders and motors, joint order; noise if on; through
              the transmitters' first-order lag with plant.sensors.pressure_bandwidth > 0),
              θ̇_m = θ̇ (ideal; the controller ignores it when the spec says joint_velocity: estimated),
              f_m = −F_env on the task axes (ideal force sensor, no moment at the point contact;
              used only when the controller's contact.force is
              'measured', otherwise the C code estimates Gf from pa_m, pb_m, gravity removed)
    inject    the scenario's sensor faults and retunes of sample k, written into the step's inputs
              (vdcgen.sim.injection); rec["sensed_*"] is what the step read, rec["retune_params"]
              the params input before and after each retune
    control   state, u_k = controller_step(state, χ_d, χ̇_d, χ̈_d, f_d, θ_m, θ̇_m, pa_m, pb_m, f_m)
              (by port name: a machine without hydraulic actuators has no pa, pb)
    delay     the command applied over [t_k, t_k+1) is u_{k−d} (scenario `delay`, default d = 1:
              the real controller writes its output one tick after it sampled its inputs)
    plant     held for Ts; Ts / h fixed substeps (RK4, or ROS2 with the scenario's `integrator: ros2`),
              projection after each, in ONE call of the
              compiled plant (vdcgen.plant.compiled; backend="python" runs Plant.rk4 instead)

Before anything is compiled, vdcgen.sim.preflight checks the spec, the scenario, the merged
controller spec and the start pose (a bad combination is one SpecError, exit 2).
"""
from __future__ import annotations

import functools
import math
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..emit import cache as generated_cache
from ..emit.config import EmitConfig
from ..emit.manifest import c_sources
from ..emit.writer import write_directory
from ..harness import Harness
from ..model import Model
from ..plant import make_rng, quantiser
from ..plant.sensors import lag_coefficients, noisy_pressure_reading, pressure_lag, pressure_noise
from ..spec import Spec, load_spec
from ..controller.params import default_params
from ..controller.step import initial_state, state_layout
from ..plant.compiled import CompiledPlant
from ..plant.integrator import STABLE_H_LAMBDA
from .preflight import controller_spec, inverse_kinematics, prepare, start_guess, task_error  # noqa: F401 (API)
from . import compiled_loop, injection
from .scenario import Scenario


SENSED = ("q", "dq", "pa", "pb", "f_contact")   # the step's sensor inputs: rec["sensed_<port>"], as it read them
INTEGRATOR_TEXT = {"rk4": "RK4 fixed step + projection",
                   "ros2": "ROS2 (linearly implicit, L-stable) fixed step + projection"}


def build_controller(spec, gen_dir: Path, progress=print, real: str = "double"):
    """Emit the spec's C (vdcgen compile; copied from vdcgen.emit.cache when derived before),
    compile and load it. → (model, CFunction). `spec` is a Spec or the path of a spec file;
    `real` the C type the step computes in (vdcgen compile --real: "double" or "float"; the
    harness's buffers are then float32, converted at every assignment and read)."""
    model, h = load_controller(spec, gen_dir, progress, real)
    return model, h[f"{model.name}_controller_step"]


def load_controller(spec, gen_dir: Path, progress=print, real: str = "double", diagnostics: bool = False):
    """(model, Harness) of build_controller; with `diagnostics` the library also holds
    `<name>_diagnostics` (vdcgen replay's power flows)."""
    spec = spec if isinstance(spec, Spec) else load_spec(spec)
    model = Model(spec)
    out = Path(gen_dir) / spec.name
    write_directory(model, out, progress=lambda *_: None, config=EmitConfig(real=real),
                    cache_dir=generated_cache.default_dir())
    units = c_sources(out, diagnostics=diagnostics)  # the loop records no power flows (issue 24, item 6)
    h = Harness.from_sources(units)                 # its translation units compiled at once
    progress(f"  controller: {', '.join(map(str, units))} → {h.path.name}")
    return model, h


class _PlantPort:
    """The plant as buffers the loop reads and writes in place: `y` (the state, one array for the
    whole run), `u_out` / `u_sample` (the command of the outputs and of the sample), `outputs()`
    → its results in `out` (p, V's nonzeros at rows `v_rows`, F_env, R, effort), `advance()` → y
    after one sample. The compiled plant (vdcgen.plant.compiled) is called on its own buffers; the
    Python plant (`Plant.rk4`, `Plant.outputs`) copies into the same kind of arrays."""

    def __init__(self, plant, h: float, substeps: int, backend: str, integrator: str = "rk4"):
        self.plant = plant
        if backend == "c":
            cplant = CompiledPlant(plant, h, substeps, integrator=integrator)
            self.cplant = cplant
            sample, out = cplant.sample_function, cplant.outputs_function
            self.sample_function, self.outputs_function = sample, out     # for vdcgen.sim.compiled_loop
            self.y, self.u_sample, _ = sample.nz_in           # and θ_p, the compiled plant's
            y_next, = sample.nz_out
            o_y, self.u_out, _ = out.nz_in
            self.out = out.nz_out
            self.v_rows = np.asarray(out.output_sparsity[1].row, np.intp)
            y, call_sample, call_out = self.y, sample.call_raw, out.call_raw

            def advance():
                call_sample()
                y[:] = y_next

            def outputs():
                o_y[:] = y
                call_out()
        elif backend == "python":
            if integrator != "rk4":
                raise ValueError(f"the Python plant integrates with RK4 only, not {integrator!r} (backend='c' does)")
            self.y, self.u_sample, self.u_out = np.zeros(plant.size), np.zeros(plant.n), np.zeros(plant.n)
            self.out = (np.zeros(3), np.zeros(6), np.zeros(3), np.zeros(9), np.zeros(plant.n))
            self.v_rows = np.arange(6)
            y, u_s, u_o, res = self.y, self.u_sample, self.u_out, self.out

            def advance():
                y[:] = plant.rk4(y, u_s, h, substeps)

            def outputs():
                for a, v in zip(res, plant.outputs(y, u_o)):
                    a[:] = np.asarray(v, float).ravel(order="F")
        else:
            raise ValueError(f"backend must be 'c' or 'python', not {backend!r}")
        self.advance, self.outputs = advance, outputs


def _sensors(model, plant, sensors, rng, samples: int):
    """positions(q) → what the joints' q inputs read: each actuator's reading by its kind
    (`sensed`: the encoder angle, or a cylinder's piston x with control.joint_sensors: pistons),
    quantised to its step (`sensed_step`); and read(k, y, q_m, dq_m, pa_m, pb_m), which writes the
    readings at sample k into those arrays: the angles, θ̇ (pistons: ẋ), and the hydraulic
    actuators' (cylinders' and motors') noisy pressures in joint order (no pa_m, pb_m without
    them), through the transmitters' lag when `sensors.pressure_bandwidth` > 0 (`pressure_lag`,
    advanced once per sample). `y` is one array for the whole run. The noise of all `samples` + 1 samples is drawn at
    once: the same numbers, in the same order, as one `pressure_reading` per sample; the readings
    are `encoder_reading`'s and `noisy_pressure_reading`'s, written into the step's input arrays.
    Third: the same sensors as data (the noise, the encoder steps, the pressures' indices in y, the
    lag's coefficients, the readers) for vdcgen.sim.compiled_loop."""
    pistons = model.spec.control.joint_sensors == "pistons"
    n, lay, ctrl = plant.n, plant.layout, plant.controlled      # the controller reads its joints only
    drives = [plant.drives[j] for j in ctrl]
    readers = [(k, d.joint, f) for k, d in enumerate(drives) if (f := d.kind.sensed(d.params, pistons)) is not None]
    i_a, i_b = (np.array(lay.pressure_indices(side), np.intp) for side in (0, 1))
    noise = pressure_noise(sensors, (samples + 1, len(i_a), 2), rng)
    steps = np.array([d.kind.sensed_step(d.params, sensors, pistons) for d in drives], float)
    encoder = quantiser(steps)                                                           # encoder_reading
    lag = pressure_lag(sensors, model.spec.sample_time)      # the transmitters' bandwidth (None: ideal)
    parts = SimpleNamespace(noise=noise, steps=steps, i_a=i_a, i_b=i_b, readers=readers,
                            full_scale=sensors.pressure_full_scale,
                            lag_coefficients=(None if lag is None else
                                              lag_coefficients(sensors.pressure_bandwidth, model.spec.sample_time)))
    lagged = np.zeros((2, len(i_a)))

    def positions(q, out=None):
        raw = np.array(q, float)[ctrl]
        for k, j, (position, _) in readers:
            raw[k] = position(q[j])
        return encoder(raw, out)

    def reader(y, q_m, dq_m, pa_m, pb_m):
        q, dq = y[:n], y[n:2 * n]
        noise_a, noise_b = noise[:, :, 0], noise[:, :, 1]

        def read(k):
            positions(q, q_m)
            dq_m[:] = dq[ctrl]
            for i, j, (_, rate) in readers:
                dq_m[i] = rate(q[j], dq[j])
            if pa_m is not None and lag is None:
                noisy_pressure_reading(sensors, y[i_a], noise_a[k], pa_m)
                noisy_pressure_reading(sensors, y[i_b], noise_b[k], pb_m)
            elif pa_m is not None:
                lag(np.stack((y[i_a], y[i_b])), lagged)
                noisy_pressure_reading(sensors, lagged[0], noise_a[k], pa_m)
                noisy_pressure_reading(sensors, lagged[1], noise_b[k], pb_m)
        return read
    return reader, positions, parts


def _stiffness(port, setup, integrator: str, h: float, progress) -> dict:
    """The plant's stiffest mode at its start (vdcgen.plant.compiled: CompiledPlant.stiffest_mode)
    against the integrator's stability region: {stiffest_rate_per_s, stiffest_state,
    stiff_h_lambda}; a progress line when h·|λ| is outside the region (the run's trajectories near
    rest then depend on the substep: docs/simulation.md, Integrator). Empty for the Python plant."""
    if not hasattr(port, "cplant"):
        return {}
    lam, i = port.cplant.stiffest_mode(setup.y0, np.zeros(setup.plant.n))
    if i < 0:                                  # a derivative that is not finite, or no decaying mode
        return {"stiffest_rate_per_s": None if math.isnan(lam) else lam, "stiffest_state": None,
                "stiff_h_lambda": None if math.isnan(lam) else lam * h}
    state = setup.plant.layout.names([j.name for j in setup.plant_model.joints])[i]
    limit = STABLE_H_LAMBDA[integrator]
    if lam * h > limit:
        progress(f"  plant: its stiffest mode at the start ({state}, |λ| = {lam:.3g} 1/s) has h·|λ| = {lam * h:.2g} "
                 f"at h = {h:g} s, outside {integrator.upper()}'s stability region ({limit:g}): trajectories near "
                 f"rest are not converged (a substep of at most {limit / lam:.2g} s would be inside it)")
    return {"stiffest_rate_per_s": lam, "stiffest_state": state, "stiff_h_lambda": lam * h}


def _step_buffers(step, n_state: int, m: int, n: int, nh: int, n_params: int):
    """(inputs, outputs, call): the step's input and output arrays by port name (a machine without
    hydraulic actuators has no pa, pb) and the call that reads and writes them. A compiled step's own
    buffers (vdcgen.harness: nz_in, nz_out, call_raw); any other callable `step(*inputs)` (a
    sweep's or a test's wrapper) gets arrays of its own (the outputs: new arrays every call)."""
    if hasattr(step, "nz_in"):
        return dict(zip(step.input_names, step.nz_in)), dict(zip(step.output_names, step.nz_out)), step.call_raw
    sizes = {"state": n_state, "q": n, "dq": n, "pa": nh, "pb": nh, "params": n_params}
    arg = {nm: np.zeros(sizes.get(nm, m)) for nm in step.input_names}
    res = {}

    def call():
        res.update(zip(step.output_names, step(*[arg[nm] for nm in step.input_names])))
    return arg, res, call


def controller_real(step, requested: str = "double") -> str:
    """The C type a step computes in: its library's casadi_real for a harness step (vdcgen.harness:
    real_size 8 or 4), else the type it was asked for (a wrapper's)."""
    lib = getattr(step, "library", None)
    return {8: "double", 4: "float"}[lib.real_size] if lib is not None else requested


def task_force(axes, F) -> np.ndarray:
    """The ideal force sensor: Gf = −F_env on the task axes (a point contact at {G}: no moment)."""
    out = np.zeros(len(axes))
    task_force_into(axes, out)(F)
    return out


def task_force_rows(axes) -> list[tuple[int, int]]:
    """(task row, base axis) of the ideal force sensor: Gf[row] = −F_env[axis] on the linear axes."""
    return [(i, "xyz".index(a)) for i, a in enumerate(axes) if a in "xyz"]


def task_force_into(axes, out):
    """write(F): task_force(axes, F) written into `out` (its rotational entries stay 0), the
    axes' rows found once (the loop writes the step's input every sample)."""
    rows = task_force_rows(axes)
    out[:] = 0.0

    def write(F):
        for i, j in rows:
            out[i] = -F[j]
    return write


def _record(N: int, n: int, m: int, nh: int, n_objects: int, nc: int) -> dict:
    """The series of a run; pa, pb, spool, f_pr and f_p over the hydraulic actuators (nh); q, dq, u
    and effort over the plant's joints (n: a passive joint's u and effort 0), what the step read
    over the controller's (nc)."""
    shapes = {"t": (), "q": (n,), "dq": (n,), "p": (3,), "v": (6,), "R": (9,), "chi_d": (m,), "dchi_d": (m,),
              "ddchi_d": (m,), "f_d": (m,),
              "pa": (nh,), "pb": (nh,), "spool": (nh,), "u": (n,), "u_applied": (n,), "effort": (n,),
              "F_env": (3,), "Gf_used": (m,), "f_pr": (nh,), "f_p": (nh,), "theta_mass": (n_objects,),
              "fault": (), "status": (), **{f"sensed_{k}": s for k, s in zip(SENSED, [(nc,), (nc,), (nh,), (nh,), (m,)])}}
    return {k: np.zeros((N + 1,) + s) for k, s in shapes.items()}


def _info(setup, model, params, scenario, Ts, sub, backend) -> dict:
    """What the summary needs to know about the run besides its time series."""
    spec, ff = model.spec, model.spec.contact.force_filter
    plane = scenario.plane
    return {"Ts": Ts, "substep": Ts / sub, "substeps": sub, "integrator": INTEGRATOR_TEXT[scenario.integrator],
            "backend": backend, "delay_samples": scenario.delay,
            "controller_spec": str(setup.controller_spec_path), "controller_force": spec.contact.force,
            "force_filter_hz": ff.cutoff if ff else None, "force_filter_type": ff.type if ff else None,
            "dither_period_samples": (spec.contact.dither.period_samples
                                      if spec.contact.force == "estimated_friction" else None),   # (E-63)
            "dither_amplitude": (spec.contact.dither.amplitude
                                 if spec.contact.force == "estimated_friction" else None),        # (E-63)
            "axes": list(spec.contact.axes), "joints": [j.name for j in setup.plant_model.joints],
            "actuators": [d.params.name for d in setup.plant.drives],       # a passive joint: its own name
            "controlled": setup.plant.controlled.tolist(),
            "hydraulic": [p.actuator for p in setup.plant.layout.hydraulic],
            "efforts": [list(d.kind.EFFORT) for d in setup.plant.drives],
            "joint_limits": [[j.lower, j.upper] for j in setup.plant_model.joints],
            "effort_limits": [d.kind.effort_limit(d.params) for d in setup.plant.drives],
            "D_d": np.array(spec.impedance.D_d, float).tolist(), "K_d": np.array(spec.impedance.K_d, float).tolist(),
            "f_d": list(spec.impedance.f_d),
            "plane": None if plane is None else {"point": plane.point.tolist(), "normal": plane.normal.tolist()},
            "payload_mass": params.payload_mass, "q0": setup.q0.tolist()}


def run(spec_path, scenario: Scenario, gen_dir: Path, progress=print, progress_every: float = 5.0,
        backend: str = "c", builder=None, before_loop=None, loop: str = "c", real: str = "double"):
    """Simulate `scenario`; returns (time-series dict, info dict).

    backend "c": the plant compiled to C (vdcgen.plant.compiled, the same equations, one foreign call
    per sample); "python": `Plant.rk4` (Pinocchio ABA + vdcgen.plant numpy, ≈ 40× slower), the
    reference the compiled plant is tested against. `builder(spec, gen_dir, progress)` → (model,
    step) builds the controller (default: this module's `build_controller`, looked up at the call;
    vdcgen.sweep keeps the ones it built). `before_loop()`, if given, is called after the build,
    before the loop's clock starts (vdcgen.sim.api: the plotting process's imports done).
    `loop` "c": the samples run in vdcgen.sim.compiled_loop (one C call per chunk) wherever it
    applies, else (and with "python") in the Python loop below, the reference it equals to the
    last bit; info["loop"] says which ran. `real` ("double", "float"): the type the default
    builder's step computes in (the plant stays double); a float step runs in the Python loop
    (compiled_loop.applies: closed_loop.c's buffers are double), and info["controller_real"] is
    the type of the step that ran (its library's casadi_real)."""
    t_build = time.perf_counter()
    setup = prepare(spec_path, scenario, Path(gen_dir) / "specs")       # exit 2 before compiling
    scenario = setup.scenario                                            # bound to the task axes
    model, step = (builder or functools.partial(build_controller, real=real))(setup.controller_spec, gen_dir, progress)
    # the plant is the nominal machine of the ORIGINAL spec plus the scenario's plant overrides
    params, plant = setup.params, setup.plant
    Ts, sub = model.spec.sample_time, setup.substeps
    port = _PlantPort(plant, Ts / sub, sub, backend, scenario.integrator)
    stiffness = _stiffness(port, setup, scenario.integrator, Ts / sub, progress)
    y, n, lay, axes = port.y, plant.n, state_layout(model), model.spec.contact.axes
    y[:] = setup.y0
    N = setup.samples
    f_d_spec = np.array(model.spec.impedance.f_d, float)
    nh = len(plant.layout.hydraulic)
    ctrl, nc = plant.controlled, model.n_dof
    rec = _record(N, n, len(axes), nh, len(lay.theta), nc)
    i_mass = np.array([sl.start for sl in lay.theta.values()], np.intp)   # θ̂_1 = m of every object (adaptation)
    runtime = np.asarray(default_params(model), float).ravel()   # the spec's runtime parameters (vdcgen.controller.params)
    arg, res, call_step = _step_buffers(step, len(initial_state(model)), len(axes), nc, nh, len(runtime))
    arg["params"][:] = runtime
    inject = injection.actions(setup.injections, arg, runtime)     # sample → its faults and retunes
    xs = arg["state"]
    info = _info(setup, model, params, scenario, Ts, sub, backend)
    info["injections"] = list(setup.injections)
    info["controller_real"] = controller_real(step, real)
    info.update(stiffness)
    t_build = time.perf_counter() - t_build
    if before_loop is not None:
        before_loop()
    t0, next_report, ok = time.perf_counter(), progress_every, True
    reader, positions, parts = _sensors(model, plant, params.sensors, make_rng(params.sensors.seed), N)
    read = reader(y, arg["q"], arg["dq"], arg.get("pa"), arg.get("pb"))
    xs[:] = initial_state(model)   # the step's bumpless first start: f_pr's derivative, every filter at rest
    if lay.has("q_prev"):          # the joint-rate estimate's last reading (E-25)
        xs[lay["q_prev"]] = positions(setup.q0)
    info["state0"] = np.array(xs, float)       # the step's first state input (vdcgen.sim.replay)
    a_chi, a_dchi, a_ddchi, a_fd, f_contact = (arg[nm] for nm in ("chi_d", "dchi_d", "ddchi_d", "f_d", "f_contact"))
    write_force = task_force_into(axes, f_contact)
    o_p, o_v, o_F, o_R, o_effort = port.out
    u_out, u_sample, outputs, advance = port.u_out, port.u_sample, port.outputs, port.advance
    delay = scenario.delay
    # the reference of every sample, once (scenario.desired_series: equal to desired(t) to the last bit)
    times = np.arange(N + 1) * Ts
    s_chi, s_dchi, s_ddchi = scenario.desired_series(times)
    s_fd = scenario.desired_force_series(times, f_d_spec)
    # the record: the plant state y and V's nonzeros per sample, split into their series after the loop
    r_y, r_v = np.zeros((N + 1, plant.size)), np.zeros((N + 1, len(port.v_rows)))
    r_p, r_R, r_F, r_effort, r_u, r_ua = (rec[nm] for nm in ("p", "R", "F_env", "effort", "u", "u_applied"))
    rec["chi_d"][:], rec["dchi_d"][:], rec["ddchi_d"][:], rec["f_d"][:] = s_chi, s_dchi, s_ddchi, s_fd
    r_gf, r_fpr, r_mass, r_fault, r_status = (
        rec[nm] for nm in ("Gf_used", "f_pr", "theta_mass", "fault", "status"))
    isfinite, finite, total = np.isfinite, math.isfinite, sum
    sensed = [(rec[f"sensed_{nm}"], arg[nm]) for nm in SENSED if nm in arg]
    parts.force_rows = task_force_rows(axes)
    compiled = loop == "c" and compiled_loop.applies(port, step, parts)
    info["loop"] = "compiled (vdcgen.sim.compiled_loop)" if compiled else "python"
    if compiled:
        series = {"chi_d": s_chi, "dchi_d": s_dchi, "ddchi_d": s_ddchi, "f_d": s_fd}
        cl = compiled_loop.ClosedLoop(port, step, arg, res, parts, series, rec, r_y, r_v, i_mass, scenario.delay,
                                      N, len(xs))
        stopped = compiled_loop.run_chunks(
            cl, inject, N, Ts, next_report, progress_every,
            lambda k: progress(_progress_line(axes, k * Ts, scenario.duration, s_chi[k], port.out, t0)))
        if stopped is not None:
            ok, N = False, stopped
            progress(f"  non-finite state at t = {stopped * Ts:.3f} s: stopping")
    else:
        # computation delay: the command computed from the samples at t_k acts from t_{k+d}
        pending = [np.zeros(n) for _ in range(delay)]          # plant-sized: a passive joint's entry stays 0
        for k in range(N + 1):
            t = k * Ts
            u_out[:] = pending[0] if pending else 0.0
            outputs()
            read(k)
            a_chi[:], a_dchi[:], a_ddchi[:], a_fd[:] = s_chi[k], s_dchi[k], s_ddchi[k], s_fd[k]
            write_force(o_F)
            act = inject.get(k)
            if act is not None:
                act()
            call_step()
            u = np.zeros(n)
            u[ctrl] = res["u"]
            pending.append(u)
            u_act = pending.pop(0)
            if delay == 0:
                u_out[:] = u_act
                outputs()
            state_next = res["state_next"]
            r_y[k], r_p[k], r_v[k], r_F[k], r_R[k], r_effort[k] = y, o_p, o_v, o_F, o_R, o_effort
            r_u[k], r_ua[k] = u, u_act
            r_gf[k], r_mass[k], r_fault[k], r_status[k] = (res["f_contact_used"], state_next[i_mass], res["fault"][0],
                                                          res["status"][0])
            for r_in, a_in in sensed:
                r_in[k] = a_in
            if nh:
                r_fpr[k] = res["f_pr"]
            xs[:] = state_next
            # a sum is finite only if every term is (inf, nan propagate); if not, the exact test
            if not finite(total(y.tolist()) + total(u.tolist())) and not (isfinite(y).all() and isfinite(u).all()):
                ok = False
                progress(f"  non-finite state at t = {t:.3f} s: stopping")
                N = k
                break
            if k == N:
                break
            u_sample[:] = u_act
            advance()
            if t >= next_report:
                progress(_progress_line(axes, t, scenario.duration, s_chi[k], port.out, t0))
                next_report += progress_every
    _split_record(rec, r_y, r_v, port.v_rows, plant, Ts)
    rec = {k: v[:N + 1] for k, v in rec.items()}
    rec["retune_params"] = np.array([runtime] + injection.retuned(setup.injections, runtime))
    info.update(wall_s=time.perf_counter() - t0, build_s=t_build, simulated_s=rec["t"][-1], finite=ok,
                scenario=scenario)         # bound to the spec (not for summary.json)
    return rec, info


def _progress_line(axes, t: float, duration: float, chi_d, out, t0: float) -> str:
    """The loop's progress line at time t: the task error and the contact force of that sample."""
    o_p, _, o_F, o_R, _ = out
    el = time.perf_counter() - t0
    e = task_error(axes, chi_d, o_p, o_R.reshape(3, 3, order="F"))
    return (f"  t = {t:5.1f}/{duration:g} s  |χ_d − χ| = {np.linalg.norm(e) * 1e3:6.1f} mm (mrad)"
            f"  |F_env| = {np.linalg.norm(o_F):8.0f} N  ({el:.1f} s wall, ×{t / el:.2f} real time)")


def _split_record(rec, r_y, r_v, v_rows, plant, Ts):
    """The series the loop recorded whole: t, q, dq, the hydraulic actuators' spool, pa, pb (from
    y), V (its nonzeros), f_p (the hydraulic actuators' efforts)."""
    n, hydraulic = plant.n, plant.layout.hydraulic
    rec["t"][:] = np.arange(len(r_y)) * Ts
    rec["q"][:], rec["dq"][:] = r_y[:, :n], r_y[:, n:2 * n]
    rec["v"][:, v_rows] = r_v
    if hydraulic:
        rec["pa"][:], rec["pb"][:] = (r_y[:, plant.layout.pressure_indices(side)] for side in (0, 1))
        rec["spool"][:] = r_y[:, [p.index("spool") for p in hydraulic]]
        rec["f_p"][:] = rec["effort"][:, [p.joint for p in hydraulic]]
