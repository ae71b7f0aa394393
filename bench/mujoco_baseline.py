"""MuJoCo as a baseline of the closed loop (issue 24), in one process, on the arms it can model:

1. The same arm: `mjcf` writes an MJCF (a string, in memory) from `Model.to_pinocchio()`, the
   data bench/side_by_side.py hands to Pinocchio's C++: one body per Pinocchio joint at its joint
   placement (pos, quat), a hinge or slide joint on the joint's axis at the body's origin, the
   joint's inertia as <inertial> (mass, centre of mass, and the inertia about it in the joint frame
   as its principal moments and axes: diaginertia, quat, by numpy.linalg.eigh; `principal`),
   the model's gravity, timestep = the spec's control period Ts. No geoms (so no contacts), no
   damping, armature, friction loss, springs or joint limits. `same_arm` checks it before any
   timing against Pinocchio as the oracle: MuJoCo's inverse dynamics (mj_inverse, qfrc_inverse)
   against pinocchio.rnea and its mass matrix (mj_fullM) against pinocchio.crba at 20 random
   states (q in the middle 60 % of the limits, q̇ and q̈ standard normal); a relative error above
   1e-9 raises.
2. Timed, over the scenario's samples (the same simulated duration as vdcgen's run), interleaved
   rounds, best of each:
   (a) `pd`: MuJoCo in a Python loop at Ts: a joint PD from q0 + 0.1 rad to the scenario's start
       pose q0 with gravity compensation from qfrc_bias (as the last mj_step left it), τ saturated
       at the effort limits into qfrc_applied, one mj_step per sample (the default Euler);
   (b) `vdc`: the same loop with vdcgen's generated controller step (the harness's CFunction on
       its own buffers, as vdcgen.sim.loop's Python loop calls it) instead of the PD: the
       scenario's path, MuJoCo's q (through the scenario's encoder quantum) and q̇ as its sensors,
       f_contact = 0 (free space), its torque applied `delay` samples later: vdcgen's closed loop
       with MuJoCo as the plant. Its q is compared with vdcgen's own run of the scenario;
   (c) `rk4`, `rk4x4`: (a) with MuJoCo's RK4 at one step of Ts, and at four of Ts/4 per sample
       (mj_step's nstep = 4, the torque held);
   and `vdc_rk4`: (b) with RK4 at Ts, the integrator and substep of vdcgen's plant in these
   scenarios, so its q against vdcgen's own run checks the whole loop (the plant, the
   encoders, the delay) against an independent simulator;
   and vdcgen's compiled and Python loops of the same spec and scenario (bench/loop.py: speed).
   Also µs per mj_step alone of each integrator (bench/loop.py's `_alone`: its Python call included).

The hydraulic specs are not modelled (NOT_MODELLED): MuJoCo has no valve, oil chamber or cylinder
linkage, and the timber crane's four-bar is a closed chain.

`python -m bench --only mujoco`; `mujoco` in bench/results.json.
"""
from __future__ import annotations

import functools
import os
import time
from pathlib import Path

import numpy as np

from . import loop as bench_loop
from .side_by_side import _joint_kind

ROOT = Path(__file__).resolve().parents[1]
CASES = [("serial_6dof", "free-space-6d"), ("panda", "free-space-6d")]
NOT_MODELLED = {
    "hydraulic_2dof": "a valve-controlled cylinder on two pins (E-13)-(E-17), (E-38): MuJoCo has no valve or oil chamber",
    "crane_3dof": "valve-controlled cylinders, one a telescope (E-13)-(E-17): MuJoCo has no valve or oil chamber",
    "timber_crane_4dof": "cylinders on pins and through a four-bar (E-53), a closed chain, and a hydraulic slew motor "
                         "(E-54): MuJoCo has no valve or oil chamber",
}
STATES, TOL = 20, 1e-9              # same_arm: random states, relative error
START_OFFSET = 0.1                  # rad (m): the PD loops start at q0 + this
PD_HZ, PD_ZETA = 3.0, 1.0           # the PD's bandwidth and damping ratio on M(q0)'s diagonal
LOOPS = ("pd", "vdc", "rk4", "rk4x4", "vdc_rk4")
INTEGRATOR = {"pd": ("Euler", 1), "vdc": ("Euler", 1), "rk4": ("RK4", 1), "rk4x4": ("RK4", 4), "vdc_rk4": ("RK4", 1)}


def missing() -> str | None:
    """Why the baseline cannot run here (None: it can)."""
    try:
        import mujoco   # noqa: F401
    except ImportError as exc:
        return f"mujoco cannot be imported ({exc}); it is in the bench extra: pip install -e '.[bench]'"
    return None


# ------------------------------------------------------------------ the same arm
def _num(x) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def _quat(R) -> str:
    """MJCF's quat (w x y z) of the rotation matrix R."""
    import pinocchio as pin
    x, y, z, w = pin.Quaternion(np.asarray(R, float)).coeffs()
    return _num([w, x, y, z])


def principal(I) -> tuple[np.ndarray, np.ndarray]:
    """(moments, R): I = R diag(moments) Rᵀ with R a rotation, by numpy.linalg.eigh (MJCF's
    diaginertia and quat; its fullinertia, diagonalised by MuJoCo's compiler, reproduces the
    Panda's link 1 only to 6e-7 relative)."""
    moments, R = np.linalg.eigh(np.asarray(I, float))
    if np.linalg.det(R) < 0:
        R[:, 0] = -R[:, 0]
    return moments, R


def mjcf(pm, timestep: float, integrator: str = "Euler") -> str:
    """The MJCF of the Pinocchio model `pm` (module docstring, 1)."""
    children: dict[int, list[int]] = {i: [] for i in range(pm.njoints)}
    for i in range(1, pm.njoints):
        children[pm.parents[i]].append(i)

    def body(i: int, pad: str) -> list[str]:
        kind, axis = _joint_kind(pm.joints[i])
        if kind[1] in "XYZ":
            axis = np.eye(3)["XYZ".index(kind[1])]
        M, inertia = pm.jointPlacements[i], pm.inertias[i]
        moments, axes = principal(inertia.inertia)
        out = [f'{pad}<body name="{pm.names[i]}" pos="{_num(M.translation)}" quat="{_quat(M.rotation)}">',
               f'{pad}  <joint name="{pm.names[i]}" type="{"hinge" if kind[0] == "R" else "slide"}" '
               f'pos="0 0 0" axis="{_num(axis)}"/>',
               f'{pad}  <inertial pos="{_num(inertia.lever)}" mass="{inertia.mass!r}" quat="{_quat(axes)}" '
               f'diaginertia="{_num(moments)}"/>']
        for c in children[i]:
            out += body(c, pad + "  ")
        return out + [f"{pad}</body>"]
    lines = [f'<mujoco model="{pm.name}">', '  <compiler inertiafromgeom="false" autolimits="true"/>',
             f'  <option timestep="{timestep!r}" integrator="{integrator}" gravity="{_num(pm.gravity.linear)}">',
             '    <flag contact="disable"/>', "  </option>", "  <worldbody>"]
    for c in children[0]:
        lines += body(c, "    ")
    return "\n".join(lines + ["  </worldbody>", "</mujoco>", ""])


def same_arm(pm, m, states: int = STATES, seed: int = 0, tol: float = TOL) -> dict:
    """The largest relative errors of mj_inverse against pinocchio.rnea and of mj_fullM against
    pinocchio.crba at `states` random states; raises when one exceeds `tol`."""
    import mujoco
    import pinocchio as pin
    if m.nq != pm.nq or m.nv != pm.nv:
        raise RuntimeError(f"{pm.name}: MuJoCo has nq, nv = {m.nq}, {m.nv}, Pinocchio {pm.nq}, {pm.nv}")
    d, pd = mujoco.MjData(m), pm.createData()
    rng = np.random.default_rng([seed, pm.nv])
    lo, hi = pm.lowerPositionLimit, pm.upperPositionLimit
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    errs = {"inverse_vs_rnea": 0.0, "fullM_vs_crba": 0.0}
    M = np.zeros((m.nv, m.nv))
    for _ in range(states):
        q = mid + 0.6 * half * rng.uniform(-1, 1, size=pm.nq)
        v, a = rng.normal(size=(2, pm.nv))
        d.qpos[:], d.qvel[:], d.qacc[:] = q, v, a
        mujoco.mj_inverse(m, d)
        tau = pin.rnea(pm, pd, q, v, a)
        errs["inverse_vs_rnea"] = max(errs["inverse_vs_rnea"], np.abs(d.qfrc_inverse - tau).max() / np.abs(tau).max())
        mujoco.mj_fullM(m, M, d.qM)
        Mp = np.triu(pin.crba(pm, pd, q))               # crba fills the upper triangle
        Mp = Mp + np.triu(Mp, 1).T
        errs["fullM_vs_crba"] = max(errs["fullM_vs_crba"], np.abs(M - Mp).max() / np.abs(Mp).max())
    bad = {k: e for k, e in errs.items() if not e <= tol}
    if bad:
        raise RuntimeError(f"{pm.name}: the MJCF is not the same arm as Model.to_pinocchio(): "
                           + ", ".join(f"{k} relative error {e:.2e} > {tol:g}" for k, e in bad.items()))
    return errs


# ------------------------------------------------------------------ the loops
def _pd_loop(m, d, q0, N: int, kp, kd, limit, substeps: int, rec) -> None:
    """(a), (c): τ = sat(kp (q0 − q) − kd q̇ + qfrc_bias), `substeps` mj_steps per sample."""
    import mujoco
    qpos, qvel, bias, applied = d.qpos, d.qvel, d.qfrc_bias, d.qfrc_applied
    step, clip = mujoco.mj_step, np.clip
    for k in range(N):
        rec[k] = qpos
        clip(kp * (q0 - qpos) - kd * qvel + bias, -limit, limit, out=applied)
        step(m, d, substeps)
    rec[N] = qpos


def _vdc_loop(m, d, ctl, N: int, limit, rec) -> None:
    """(b): the controller step's sensors from MuJoCo, its torque `delay` samples later."""
    import mujoco
    qpos, qvel, applied = d.qpos, d.qvel, d.qfrc_applied
    arg, res, call = ctl["arg"], ctl["res"], ctl["call"]
    q_m, dq_m, state = arg["q"], arg["dq"], arg["state"]
    a_chi, a_dchi, a_ddchi, a_fd = (arg[k] for k in ("chi_d", "dchi_d", "ddchi_d", "f_d"))
    s_chi, s_dchi, s_ddchi, s_fd = ctl["series"]
    u, state_next, quantise = res["u"], res["state_next"], ctl["quantise"]
    pending = [np.zeros(len(limit)) for _ in range(ctl["delay"])]
    step, clip = mujoco.mj_step, np.clip
    for k in range(N):
        rec[k] = qpos
        quantise(qpos, q_m)
        dq_m[:] = qvel
        a_chi[:], a_dchi[:], a_ddchi[:], a_fd[:] = s_chi[k], s_dchi[k], s_ddchi[k], s_fd[k]
        call()
        state[:] = state_next
        pending.append(clip(u, -limit, limit))
        applied[:] = pending.pop(0)
        step(m, d)
    rec[N] = qpos


def _controller(keep: dict, setup) -> dict:
    """(b)'s controller: the step's buffers by port name, the reference series, the encoders."""
    from vdcgen.controller.params import default_params
    from vdcgen.controller.step import initial_state, state_layout
    from vdcgen.plant.sensors import quantiser
    step, model = keep["step"], keep["model"]
    arg, res = dict(zip(step.input_names, step.nz_in)), dict(zip(step.output_names, step.nz_out))
    if "pa" in arg:
        raise RuntimeError(f"{model.name}: the step reads pressures; MuJoCo's arm has no hydraulic actuators")
    Ts = model.spec.sample_time
    times = np.arange(setup.samples + 1) * Ts
    series = (*setup.scenario.desired_series(times),
              setup.scenario.desired_force_series(times, np.array(model.spec.impedance.f_d, float)))
    quantise = quantiser([d.params.encoder_step for d in setup.plant.drives])
    x0 = np.asarray(initial_state(model), float)
    lay = state_layout(model)
    if lay.has("q_prev"):                      # the joint-rate estimate's last reading (E-25)
        x0[lay["q_prev"]] = quantise(setup.q0)
    return {"arg": arg, "res": res, "call": step.call_raw, "series": series, "quantise": quantise,
            "delay": setup.scenario.delay, "x0": x0, "params": np.asarray(default_params(model), float).ravel()}


class _Arm:
    """One MuJoCo model of the arm per loop (its integrator and timestep), and the runs."""

    def __init__(self, pm, Ts: float, setup, keep: dict):
        import mujoco
        self.models = {}
        for name, (integrator, sub) in INTEGRATOR.items():
            m = mujoco.MjModel.from_xml_string(mjcf(pm, Ts / sub, integrator))
            self.models[name] = (m, mujoco.MjData(m), sub)
        self.q0, self.N = np.asarray(setup.q0, float), setup.samples
        self.limit = np.array([np.inf if (e := d.kind.effort_limit(d.params)) is None else e
                               for d in setup.plant.drives])
        m, d, _ = self.models["pd"]
        d.qpos[:] = self.q0
        mujoco.mj_forward(m, d)
        Mq = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, Mq, d.qM)
        w = 2 * np.pi * PD_HZ
        self.kp, self.kd = np.diag(Mq) * w ** 2, np.diag(Mq) * 2 * PD_ZETA * w
        self.ctl = _controller(keep, setup)

    def run(self, name: str) -> tuple[float, np.ndarray]:
        """(wall seconds of the loop, q of every sample)."""
        import mujoco
        m, d, sub = self.models[name]
        mujoco.mj_resetData(m, d)
        rec = np.zeros((self.N + 1, m.nq))
        if name.startswith("vdc"):
            c = self.ctl
            d.qpos[:] = self.q0
            c["arg"]["state"][:], c["arg"]["params"][:], c["arg"]["f_contact"][:] = c["x0"], c["params"], 0.0
            mujoco.mj_forward(m, d)
            t0 = time.perf_counter()
            _vdc_loop(m, d, c, self.N, self.limit, rec)
        else:
            d.qpos[:] = self.q0 + START_OFFSET
            mujoco.mj_forward(m, d)             # qfrc_bias at the start
            t0 = time.perf_counter()
            _pd_loop(m, d, self.q0, self.N, self.kp, self.kd, self.limit, sub, rec)
        return time.perf_counter() - t0, rec

    def step_alone_us(self, name: str) -> float:
        """µs per mj_step call of this loop's model (nstep substeps), held at rest at q0 by qfrc_applied."""
        import mujoco
        m, d, sub = self.models[name]
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self.q0
        mujoco.mj_forward(m, d)
        d.qfrc_applied[:] = d.qfrc_bias
        return bench_loop._alone(functools.partial(mujoco.mj_step, m, d, sub))


def case(spec_name: str, scen: str, gen: Path, rounds: int = 7, progress=print) -> dict:
    """One spec and scenario: the check, then `rounds` interleaved rounds of vdcgen's loops and (a)-(c)."""
    import mujoco
    import vdcgen
    from vdcgen.sim.preflight import prepare
    from vdcgen.sim.scenario import load_scenario
    spec = ROOT / "specs" / f"{spec_name}.yaml"
    sc = load_scenario(scen, spec)
    setup = prepare(spec, sc, Path(gen) / "specs")
    pm = vdcgen.load(spec).to_pinocchio()
    if list(setup.plant.controlled) != list(range(pm.nv)) or setup.plant.n != pm.nv:
        raise RuntimeError(f"{spec_name}: the plant's joints are not the Pinocchio model's, one each")
    Ts = setup.plant_spec.sample_time
    keep: dict = {}
    rec_vdc, _ = bench_loop._run(spec, sc, gen, "c", keep)          # builds the step; its record for (b)
    arm = _Arm(pm, Ts, setup, keep)
    errs = same_arm(pm, arm.models["pd"][0])
    progress(f"  {spec_name}: the MJCF is the same arm (mj_inverse vs rnea {errs['inverse_vs_rnea']:.1e}, "
             f"mj_fullM vs crba {errs['fullM_vs_crba']:.1e}); {rounds} rounds ...")
    load0 = os.getloadavg()[0]
    walls: dict[str, list[float]] = {k: [] for k in LOOPS}
    speeds, recs = [], {}
    for _ in range(rounds):
        speeds.append(bench_loop.speed(spec_name, scen, gen, rounds=1))
        for name in LOOPS:
            wall, recs[name] = arm.run(name)
            walls[name].append(wall)
    # vdcgen: the round of the fastest compiled loop (its parts timed alone in that round), the fastest Python loop
    vdcgen_best = max(speeds, key=lambda r: r["compiled_realtime"]) | {
        "python_realtime": max(r["python_realtime"] for r in speeds)}
    simulated = arm.N * Ts
    n = min(len(rec_vdc["q"]), arm.N + 1)
    ref = recs["rk4x4"]
    out = {"spec": spec_name, "scenario": scen, "Ts_s": Ts, "samples": arm.N, "simulated_s": simulated,
           "rounds": rounds, "mujoco": mujoco.__version__, "same_arm": errs, "same_arm_states": STATES,
           "vdcgen": vdcgen_best, "load_average_1min": {"start": load0, "end": os.getloadavg()[0]},
           "loops": {}}
    for name in LOOPS:
        integrator, sub = INTEGRATOR[name]
        r = recs[name]
        row = {"integrator": integrator, "substeps": sub, "timestep_s": Ts / sub, "wall_s": min(walls[name]),
               "realtime": simulated / min(walls[name]), "us_per_sample": min(walls[name]) / arm.N * 1e6,
               "mj_step_us": arm.step_alone_us(name), "finite": bool(np.isfinite(r).all())}
        if name.startswith("vdc"):
            row["max_q_diff_vs_vdcgen"] = float(np.abs(r[:n] - rec_vdc["q"][:n]).max())
        else:
            row["final_q_error"] = float(np.abs(r[-1] - arm.q0).max())
            row["max_q_diff_vs_rk4x4"] = float(np.abs(r - ref).max())
        out["loops"][name] = row
    out["compiled_over_pd"] = vdcgen_best["compiled_realtime"] / out["loops"]["pd"]["realtime"]
    return out


def run(progress=print, rounds: int = 7, gen: Path | None = None) -> dict:
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        gen = Path(gen or tmp)
        cases = []
        for spec, scen in CASES:
            progress(f"  MuJoCo baseline: {spec} {scen}")
            cases.append(case(spec, scen, gen, rounds, progress))
    return {"note": __doc__.strip(), "cases": cases, "not_modelled": NOT_MODELLED}


COLUMNS = {"pd": "(a) PD, Euler Ts", "vdc": "(b) vdcgen step, Euler Ts", "rk4": "(c) PD, RK4 Ts",
           "rk4x4": "(c) PD, 4 × RK4 Ts/4", "vdc_rk4": "(b) vdcgen step, RK4 Ts"}


def table(res: dict) -> str:
    lines = ["| spec | scenario | vdcgen compiled loop | vdcgen Python loop | "
             + " | ".join(f"MuJoCo {COLUMNS[k]}" for k in LOOPS) + " | compiled / (a) |",
             "|---|---|---|---|" + "---|" * len(LOOPS) + "---|"]
    for c in res["cases"]:
        lo, v = c["loops"], c["vdcgen"]
        lines.append(f"| {c['spec']} | {c['scenario']} | ×{v['compiled_realtime']:.0f} | ×{v['python_realtime']:.0f} | "
                     + " | ".join(f"×{lo[k]['realtime']:.0f}" for k in LOOPS) + f" | {c['compiled_over_pd']:.2f} |")
    lines += ["", "| spec | µs per sample: vdcgen compiled | " + " | ".join(COLUMNS[k] for k in LOOPS)
              + " | vdcgen step µs | vdcgen plant sample µs (RK4 Ts) | mj_step µs: Euler Ts | RK4 Ts | 4 × RK4 Ts/4 |",
              "|---|---|" + "---|" * len(LOOPS) + "---|---|---|---|---|"]
    for c in res["cases"]:
        lo, v = c["loops"], c["vdcgen"]
        lines.append(f"| {c['spec']} | {v['compiled_us_per_sample']:.1f} | "
                     + " | ".join(f"{lo[k]['us_per_sample']:.1f}" for k in LOOPS)
                     + f" | {v['step_us']:.2f} | {v['plant_sample_us']:.2f} | {lo['pd']['mj_step_us']:.2f} "
                     f"| {lo['rk4']['mj_step_us']:.2f} | {lo['rk4x4']['mj_step_us']:.2f} |")
    lines += ["", "| spec | mj_inverse vs rnea | mj_fullM vs crba | (b) max \\|q − q_vdcgen\\| rad: Euler | RK4 "
              "| (a), (c) max \\|q − q_RK4 Ts/4\\| rad: Euler | RK4 Ts | load average |", "|---|---|---|---|---|---|---|---|"]
    for c in res["cases"]:
        lo, la = c["loops"], c["load_average_1min"]
        lines.append(f"| {c['spec']} | {c['same_arm']['inverse_vs_rnea']:.1e} | {c['same_arm']['fullM_vs_crba']:.1e} "
                     f"| {lo['vdc']['max_q_diff_vs_vdcgen']:.1e} | {lo['vdc_rk4']['max_q_diff_vs_vdcgen']:.1e} "
                     f"| {lo['pd']['max_q_diff_vs_rk4x4']:.1e} | {lo['rk4']['max_q_diff_vs_rk4x4']:.1e} "
                     f"| {la['start']:.2f} → {la['end']:.2f} |")
    lines.append("not modelled in MuJoCo: " + "; ".join(f"{k}: {v}" for k, v in res["not_modelled"].items()))
    return "\n".join(lines)


if __name__ == "__main__":          # the tables only; `python -m bench --only mujoco` keeps them in results.json
    print(table(run()))
