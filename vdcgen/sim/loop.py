"""Closed loop: the COMPILED generated C controller (`<name>_controller_step`, via vdcgen.harness)
in the loop with the plant, zero-order hold at Ts = spec.sample_time.

Per sample k (t_k = k Ts):
    sensors   θ_m = encoder_reading(θ), pa_m, pb_m = pressure_reading(p) (noise if on),
              θ̇_m = θ̇ (ideal; the controller ignores it when the spec says joint_velocity: estimated),
              f_m = −F_env (ideal force sensor; used only when the controller's contact.force is
              'measured', otherwise the C code estimates Gf from pa_m, pb_m, gravity removed)
    control   state, u_k = controller_step(state, χ_d, χ̇_d, χ̈_d, f_d, θ_m, θ̇_m, pa_m, pb_m, f_m)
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

from ..emit.writer import write_directory
from ..harness import Harness
from ..model import Model
from ..plant import encoder_reading, lever, make_rng, piston_position, pressure_reading, quantise
from ..spec import Spec, load_spec
from ..controller.step import initial_state, state_layout
from ..plant.compiled import CompiledPlant
from .preflight import controller_spec, inverse_kinematics, prepare, start_guess  # noqa: F401 (API)
from .scenario import Scenario


def build_controller(spec, gen_dir: Path, progress=print):
    """Emit the spec's C (vdcgen compile), compile and load it. → (model, CFunction).
    `spec` is a Spec or the path of a spec file."""
    spec = spec if isinstance(spec, Spec) else load_spec(spec)
    model = Model(spec)
    out = Path(gen_dir) / spec.name
    write_directory(model, out, progress=lambda *_: None)
    c_file = out / f"{spec.name}.c"
    h = Harness.from_sources([c_file])
    progress(f"  controller: {c_file} → {h.path.name}")
    return model, h[f"{spec.name}_controller_step"]


def run(spec_path, scenario: Scenario, gen_dir: Path, progress=print, progress_every: float = 5.0,
        backend: str = "c"):
    """Simulate `scenario`; returns (time-series dict, info dict).

    backend "c": the plant compiled to C (vdcgen.plant.compiled, the same equations, one foreign call
    per sample); "python": `Plant.rk4` (Pinocchio ABA + vdcgen.plant numpy, ≈ 40× slower), the
    reference the compiled plant is tested against."""
    t_build = time.perf_counter()
    setup = prepare(spec_path, scenario, Path(gen_dir) / "specs")       # exit 2 before compiling
    cspec = setup.controller_spec_path
    model, step = build_controller(setup.controller_spec, gen_dir, progress)
    # the plant is the nominal machine of the ORIGINAL spec plus the scenario's plant overrides
    params, plant = setup.params, setup.plant
    Ts = model.spec.sample_time
    sub = setup.substeps
    h = Ts / sub
    if backend == "c":
        cplant = CompiledPlant(plant, h, sub)
        advance = cplant.sample
        outputs = cplant.outputs
    elif backend == "python":
        def advance(y, u):
            return plant.rk4(y, u, h, sub)
        outputs = plant.outputs
    else:
        raise ValueError(f"backend must be 'c' or 'python', not {backend!r}")
    q0, y = setup.q0, setup.y0.copy()
    n = plant.n
    lay = state_layout(model)
    xs = initial_state(model)
    # (the controller's bumpless first step starts f_pr's derivative and every filter at rest)
    f_d = np.array(model.spec.impedance.f_d, float)
    rng = make_rng(params.sensors.seed)
    sensors = params.sensors
    enc = plant.encoder_step
    # control.joint_sensors: pistons — the step reads piston x [m] and ẋ of every cylinder joint
    # (the plant has a cylinder on every joint), quantised to the encoder's piston resolution
    pistons = getattr(model.spec.control, "joint_sensors", "angles") == "pistons"
    xs[lay["q_prev"]] = (quantise(piston_position(plant.link, q0), sensors.piston_resolution) if pistons
                      else encoder_reading(q0, enc))
    N = setup.samples
    out_names = step.output_names
    iu, igf, ifpr = out_names.index("u"), out_names.index("f_contact_used"), out_names.index("f_pr")
    ifault = out_names.index("fault")
    rec = {k: np.zeros((N + 1,) + s) for k, s in {
        "t": (), "q": (n,), "dq": (n,), "p": (2,), "v": (2,), "chi_d": (2,), "dchi_d": (2,),
        "pa": (n,), "pb": (n,), "spool": (n,), "u": (n,), "u_applied": (n,), "F_env": (2,),
        "Gf_used": (2,), "f_pr": (n,), "f_p": (n,), "theta_mass": (len(lay.theta),), "fault": ()}.items()}
    i_mass = [sl.start for sl in lay.theta.values()]     # θ̂_1 = m of every object (adaptation)
    # computation delay: the command computed from the samples at t_k acts from t_{k+d}
    delay = scenario.delay
    pending = [np.zeros(n) for _ in range(delay)]
    u = np.zeros(n)
    t_build = time.perf_counter() - t_build
    t0 = time.perf_counter()
    next_report = progress_every
    ok = True
    for k in range(N + 1):
        t = k * Ts
        q, dq, z = y[:n], y[n:2 * n], y[2 * n:].reshape(n, 4)
        p, v, F, f_p = outputs(y)
        chi_d, dchi_d, ddchi_d = scenario.desired(t)
        if pistons:
            q_m = quantise(piston_position(plant.link, q), sensors.piston_resolution)
            dq_m = lever(plant.link, q) * dq
        else:
            q_m, dq_m = encoder_reading(q, enc), dq
        pm = pressure_reading(sensors, z[:, 2:4], rng)
        res = step(xs, chi_d, dchi_d, ddchi_d, f_d, q_m, dq_m, pm[:, 0], pm[:, 1], -F)
        xs, u = res[0], res[iu]
        if delay:
            pending.append(u)
            u_act = pending.pop(0)
        else:
            u_act = u
        rec["t"][k] = t
        rec["q"][k], rec["dq"][k], rec["p"][k], rec["v"][k] = q, dq, p, v
        rec["chi_d"][k], rec["dchi_d"][k] = chi_d, dchi_d
        rec["pa"][k], rec["pb"][k], rec["spool"][k] = z[:, 2], z[:, 3], z[:, 0]
        rec["u"][k], rec["u_applied"][k], rec["F_env"][k] = u, u_act, F
        rec["Gf_used"][k], rec["f_pr"][k], rec["f_p"][k] = res[igf], res[ifpr], f_p
        rec["theta_mass"][k] = xs[i_mass]
        rec["fault"][k] = res[ifault][0]      # the step's fault code (vdcgen.controller.fault), 0 = valid
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(u))):
            ok = False
            progress(f"  non-finite state at t = {t:.3f} s: stopping")
            N = k
            break
        if k == N:
            break
        y = advance(y, u_act)
        if t >= next_report:
            el = time.perf_counter() - t0
            progress(f"  t = {t:5.1f}/{scenario.duration:g} s  |Y−Y_d| = {abs(p[1]-chi_d[1])*1e3:6.1f} mm"
                     f"  Fy = {-F[1]:8.0f} N  ({el:.1f} s wall, ×{t / el:.2f} real time)")
            next_report += progress_every
    wall = time.perf_counter() - t0
    rec = {k: v[:N + 1] for k, v in rec.items()}
    info = {"Ts": Ts, "substep": h, "substeps": sub, "integrator": "RK4 fixed step + projection",
            "backend": backend, "delay_samples": delay,
            "wall_s": wall, "build_s": t_build, "simulated_s": rec["t"][-1], "finite": ok,
            "controller_spec": str(cspec), "controller_force": model.spec.contact.force,
            "D_d": np.array(model.spec.impedance.D_d, float).tolist(),
            "K_d": np.array(model.spec.impedance.K_d, float).tolist(),
            "payload_mass": params.payload_mass, "q0": q0.tolist()}
    return rec, info
