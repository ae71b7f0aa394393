"""Closed loop: the COMPILED generated C controller (`<name>_controller_step`, via vdcgen.harness)
in the loop with the plant, zero-order hold at Ts = spec.sample_time.

Per sample k (t_k = k Ts):
    sensors   θ_m = encoder_reading(θ) (piston or 20-bit joint encoders), pa_m, pb_m = pressure_reading(p)
              of every cylinder (noise if on),
              θ̇_m = θ̇ (ideal; the controller ignores it when the spec says joint_velocity: estimated),
              f_m = −F_env on the task axes (ideal force sensor, no moment at the point contact;
              used only when the controller's contact.force is
              'measured', otherwise the C code estimates Gf from pa_m, pb_m, gravity removed)
    control   state, u_k = controller_step(state, χ_d, χ̇_d, χ̈_d, f_d, θ_m, θ̇_m, pa_m, pb_m, f_m)
              (by port name: a machine without cylinders has no pa, pb)
    delay     the command applied over [t_k, t_k+1) is u_{k−d} (scenario `delay`, default d = 1:
              the real controller writes its output one tick after it sampled its inputs)
    plant     held for Ts; Ts / h fixed RK4 substeps, projection after each, in ONE call of the
              compiled plant (vdcgen.plant.compiled; backend="python" runs Plant.rk4 instead)

Before anything is compiled, vdcgen.sim.preflight checks the spec, the scenario, the merged
controller spec and the start pose (a bad combination is one SpecError, exit 2).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..emit import cache as generated_cache
from ..emit.writer import write_directory
from ..harness import Harness
from ..model import Model
from ..plant import encoder_reading, lever, make_rng, piston_position, quantise
from ..plant.sensors import noisy_pressure_reading, pressure_noise
from ..spec import Spec, load_spec
from ..controller.params import default_params
from ..controller.step import initial_state, state_layout
from ..plant.compiled import CompiledPlant
from .preflight import controller_spec, inverse_kinematics, prepare, start_guess, task_error  # noqa: F401 (API)
from .scenario import Scenario


def build_controller(spec, gen_dir: Path, progress=print):
    """Emit the spec's C (vdcgen compile; copied from vdcgen.emit.cache when derived before),
    compile and load it. → (model, CFunction). `spec` is a Spec or the path of a spec file."""
    spec = spec if isinstance(spec, Spec) else load_spec(spec)
    model = Model(spec)
    out = Path(gen_dir) / spec.name
    write_directory(model, out, progress=lambda *_: None, cache_dir=generated_cache.default_dir())
    c_file = out / f"{spec.name}.c"
    h = Harness.from_sources([c_file])
    progress(f"  controller: {c_file} → {h.path.name}")
    return model, h[f"{spec.name}_controller_step"]


def _plant_stepper(plant, h: float, substeps: int, backend: str):
    """(advance(y, u) over one sample, outputs(y)) of the compiled or the Python plant."""
    if backend == "c":
        cplant = CompiledPlant(plant, h, substeps)
        return cplant.sample, cplant.outputs
    if backend == "python":
        return (lambda y, u: plant.rk4(y, u, h, substeps)), plant.outputs
    raise ValueError(f"backend must be 'c' or 'python', not {backend!r}")


def _sensors(model, plant, sensors, rng, samples: int):
    """read(k, y) → (q_m, dq_m, pa_m, pb_m) at sample k: encoder angles, or piston x and ẋ of
    every cylinder joint (control.joint_sensors: pistons) quantised to the encoder's piston
    resolution, and the cylinders' noisy pressures (empty without cylinders). The noise of all
    `samples` + 1 samples is drawn at once: the same numbers, in the same order, as one
    `pressure_reading` per sample."""
    pistons = model.spec.control.joint_sensors == "pistons"
    n, ci = plant.n, plant.cyl_index
    lay = plant.layout
    noise = pressure_noise(sensors, (samples + 1, len(plant.cylinders), 2), rng)

    def positions(q):
        q_m = encoder_reading(q, plant.encoder_step)
        if pistons and len(ci):
            q_m[ci] = quantise(piston_position(plant.link, q[ci]), sensors.piston_resolution)
        return q_m

    def read(k, y):
        q, dq = y[:n], y[n:2 * n]
        dq_m = np.array(dq, float)
        if pistons and len(ci):
            dq_m[ci] = lever(plant.link, q[ci]) * dq[ci]
        p = y[lay.z_start:lay.e_start].reshape(-1, 4)[:, 2:4]
        pm = noisy_pressure_reading(sensors, p, noise[k])
        return positions(q), dq_m, pm[:, 0], pm[:, 1]
    return read, positions


def _step_buffers(step, n_state: int, m: int, n: int, ncyl: int, n_params: int):
    """(inputs, outputs, call): the step's input and output arrays by port name (a machine without
    cylinders has no pa, pb) and the call that reads and writes them. A compiled step's own
    buffers (vdcgen.harness: nz_in, nz_out, call_raw); any other callable `step(*inputs)` (a
    sweep's or a test's wrapper) gets arrays of its own."""
    if hasattr(step, "nz_in"):
        return dict(zip(step.input_names, step.nz_in)), dict(zip(step.output_names, step.nz_out)), step.call_raw
    sizes = {"state": n_state, "q": n, "dq": n, "pa": ncyl, "pb": ncyl, "params": n_params}
    arg = {nm: np.zeros(sizes.get(nm, m)) for nm in step.input_names}
    res = {}

    def call():
        res.update(zip(step.output_names, step(*[arg[nm] for nm in step.input_names])))
    return arg, res, call


def task_force(axes, F) -> np.ndarray:
    """The ideal force sensor: Gf = −F_env on the task axes (a point contact at {G}: no moment)."""
    return np.array([-F["xyz".index(a)] if a in "xyz" else 0.0 for a in axes])


def _record(N: int, n: int, m: int, ncyl: int, n_objects: int) -> dict:
    shapes = {"t": (), "q": (n,), "dq": (n,), "p": (3,), "v": (6,), "R": (9,), "chi_d": (m,), "dchi_d": (m,), "f_d": (m,),
              "pa": (ncyl,), "pb": (ncyl,), "spool": (ncyl,), "u": (n,), "u_applied": (n,), "effort": (n,),
              "F_env": (3,), "Gf_used": (m,), "f_pr": (ncyl,), "f_p": (ncyl,), "theta_mass": (n_objects,),
              "fault": ()}
    return {k: np.zeros((N + 1,) + s) for k, s in shapes.items()}


def _info(setup, model, params, scenario, Ts, sub, backend) -> dict:
    """What the summary needs to know about the run besides its time series."""
    spec, ff = model.spec, model.spec.contact.force_filter
    plane = scenario.plane
    return {"Ts": Ts, "substep": Ts / sub, "substeps": sub, "integrator": "RK4 fixed step + projection",
            "backend": backend, "delay_samples": scenario.delay,
            "controller_spec": str(setup.controller_spec_path), "controller_force": spec.contact.force,
            "force_filter_hz": ff.cutoff if ff else None, "force_filter_type": ff.type if ff else None,
            "axes": list(spec.contact.axes), "joints": [j.name for j in model.joints],
            "actuators": [j.actuator.name for j in model.joints],
            "cylinders": [c.name for c in setup.plant.cylinders],
            "joint_limits": [[j.lower, j.upper] for j in model.joints],
            "effort_limits": [j.actuator.effort_limit if j.actuator.type == "ideal" else None for j in model.joints],
            "D_d": np.array(spec.impedance.D_d, float).tolist(), "K_d": np.array(spec.impedance.K_d, float).tolist(),
            "f_d": list(spec.impedance.f_d),
            "plane": None if plane is None else {"point": plane.point.tolist(), "normal": plane.normal.tolist()},
            "payload_mass": params.payload_mass, "q0": setup.q0.tolist()}


def run(spec_path, scenario: Scenario, gen_dir: Path, progress=print, progress_every: float = 5.0,
        backend: str = "c", builder=None):
    """Simulate `scenario`; returns (time-series dict, info dict).

    backend "c": the plant compiled to C (vdcgen.plant.compiled, the same equations, one foreign call
    per sample); "python": `Plant.rk4` (Pinocchio ABA + vdcgen.plant numpy, ≈ 40× slower), the
    reference the compiled plant is tested against. `builder(spec, gen_dir, progress)` → (model,
    step) builds the controller (default: this module's `build_controller`, looked up at the call;
    vdcgen.sweep keeps the ones it built)."""
    t_build = time.perf_counter()
    setup = prepare(spec_path, scenario, Path(gen_dir) / "specs")       # exit 2 before compiling
    scenario = setup.scenario                                            # bound to the task axes
    model, step = (builder or build_controller)(setup.controller_spec, gen_dir, progress)
    # the plant is the nominal machine of the ORIGINAL spec plus the scenario's plant overrides
    params, plant = setup.params, setup.plant
    Ts, sub = model.spec.sample_time, setup.substeps
    advance, outputs = _plant_stepper(plant, Ts / sub, sub, backend)
    y, n, lay, axes = setup.y0.copy(), plant.n, state_layout(model), model.spec.contact.axes
    N = setup.samples
    f_d_spec = np.array(model.spec.impedance.f_d, float)
    rec = _record(N, n, len(axes), len(plant.cylinders), len(lay.theta))
    i_mass = [sl.start for sl in lay.theta.values()]     # θ̂_1 = m of every object (adaptation)
    runtime = np.asarray(default_params(model), float).ravel()   # the spec's runtime parameters (vdcgen.controller.params)
    arg, res, call_step = _step_buffers(step, len(initial_state(model)), len(axes), n, len(plant.cylinders), len(runtime))
    arg["params"][:] = runtime
    xs = arg["state"]
    info = _info(setup, model, params, scenario, Ts, sub, backend)
    t_build = time.perf_counter() - t_build
    t0, next_report, ok = time.perf_counter(), progress_every, True
    read, positions = _sensors(model, plant, params.sensors, make_rng(params.sensors.seed), N)
    xs[:] = initial_state(model)   # the step's bumpless first start: f_pr's derivative, every filter at rest
    xs[lay["q_prev"]] = positions(setup.q0)
    force_rows = [(k, "xyz".index(a)) for k, a in enumerate(axes) if a in "xyz"]   # task_force
    f_contact = arg["f_contact"]
    # computation delay: the command computed from the samples at t_k acts from t_{k+d}
    pending = [np.zeros(n) for _ in range(scenario.delay)]
    for k in range(N + 1):
        t = k * Ts
        p, V, F, R, effort = outputs(y, pending[0] if pending else np.zeros(n))
        chi_d, dchi_d, ddchi_d = scenario.desired(t)
        f_d = scenario.desired_force(t, f_d_spec)
        q_m, dq_m, pa_m, pb_m = read(k, y)
        arg["chi_d"][:], arg["dchi_d"][:], arg["ddchi_d"][:], arg["f_d"][:] = chi_d, dchi_d, ddchi_d, f_d
        arg["q"][:], arg["dq"][:] = q_m, dq_m
        if "pa" in arg:
            arg["pa"][:], arg["pb"][:] = pa_m, pb_m
        for i, j in force_rows:
            f_contact[i] = -F[j]
        call_step()
        u = res["u"].copy()
        pending.append(u)
        u_act = pending.pop(0)
        if scenario.delay == 0:
            effort = outputs(y, u_act)[4]
        rec["f_d"][k] = f_d
        _store(rec, k, t, y, plant, p, V, R, F, chi_d, dchi_d, u, u_act, effort, res, res["state_next"][i_mass])
        xs[:] = res["state_next"]
        if not (np.isfinite(y).all() and np.isfinite(u).all()):
            ok = False
            progress(f"  non-finite state at t = {t:.3f} s: stopping")
            N = k
            break
        if k == N:
            break
        y = advance(y, u_act)
        if t >= next_report:
            el = time.perf_counter() - t0
            e = task_error(axes, chi_d, p, R.reshape(3, 3, order="F"))
            progress(f"  t = {t:5.1f}/{scenario.duration:g} s  |χ_d − χ| = {np.linalg.norm(e) * 1e3:6.1f} mm (mrad)"
                     f"  |F_env| = {np.linalg.norm(F):8.0f} N  ({el:.1f} s wall, ×{t / el:.2f} real time)")
            next_report += progress_every
    rec = {k: v[:N + 1] for k, v in rec.items()}
    info.update(wall_s=time.perf_counter() - t0, build_s=t_build, simulated_s=rec["t"][-1], finite=ok,
                scenario=scenario)         # bound to the spec (not for summary.json)
    return rec, info


def _store(rec, k, t, y, plant, p, V, R, F, chi_d, dchi_d, u, u_act, effort, res, theta_mass):
    q, dq, z, _ = plant.split(y)
    rec["t"][k] = t
    rec["q"][k], rec["dq"][k], rec["p"][k], rec["v"][k], rec["R"][k] = q, dq, p, V, R
    rec["chi_d"][k], rec["dchi_d"][k] = chi_d, dchi_d
    rec["u"][k], rec["u_applied"][k], rec["effort"][k], rec["F_env"][k] = u, u_act, effort, F
    rec["Gf_used"][k] = res["f_contact_used"]
    if plant.cylinders:
        rec["pa"][k], rec["pb"][k], rec["spool"][k] = z[:, 2], z[:, 3], z[:, 0]
        rec["f_pr"][k], rec["f_p"][k] = res["f_pr"], effort[plant.cyl_index]
    rec["theta_mass"][k] = theta_mass
    rec["fault"][k] = res["fault"][0]      # the step's fault code (vdcgen.controller.fault), 0 = valid
