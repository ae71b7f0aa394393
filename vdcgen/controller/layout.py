"""The controller state: one contiguous vector for the CasADi interface, made of named blocks.

Every block has a name, an offset and a size, defined once here. The step reads and writes the
state by block name, the manifest lists the blocks, and the C header declares a struct with one
member per block, so no offset is ever typed twice.

Blocks, in order:
    <object>.theta_hat      13   θ̂ of every object (E-3)
    <joint>.<block>              every actuator's own blocks (vdcgen.controller.actuators: STATE_BLOCKS);
                                 a hydraulic one's: θ̂_f = [Fc, Fv] (2, E-19), θ̂_d = [1/β, Aa, Ab, cl]
                                 (4, E-20), f_pr_prev (1), df_pr_filtered (1, E-20), θ̂_v (4, E-21)
    dq_r_prev, ddq_r_filt    n   for the filtered q̈_r (E-24)                  with `derivative: filtered`
    q_prev, dq_filt          n   for the joint-rate estimate (E-25)             with `joint_velocity: estimated`
    f_filt                   m   the filtered contact force (E-25), (E-30)      with a `force_filter`
    f_filt_rate              m   its rate                                       with the ramp filter (E-30)
    dq_prev, ddq_filt        n   for the filtered q̈ of the dynamic force estimate (E-31)   with `estimated_dynamic`
                                 or `estimated_friction`
    f_window          (N − 1) m  the last N − 1 estimates (E-31) without friction, newest first (E-63)
    rate_window       (N − 1) n  the last N − 1 joint rates q̇, newest first (E-63)   with `estimated_friction`
    dither_phase             1   the dither's sample count k mod N (E-63)          with `estimated_friction`
    held.<s>, age.<s>            every sensor s (q, dq, pa, pb, f_contact): its last good value and the
                                 samples since (−1: none yet) (E-44)
    u_prev                   n   the last command, for the slew limit (E-45)
    recovery                 1   λ of the command's ramp after a fault, 1 when not recovering (E-45)
    params_lag, params_used  g   the gains' blend (E-46): its first lag, and the gains in use, of
                                 the g gains the retune box lets change (none without a box)
    started                  1   0 before the first step (and after a fault), which starts every
                                 filter at rest

On a fault the state keeps θ̂ (every adaptation estimate), the holds and the gains in use; what
bridges time from one sample to the next (BRIDGING) is re-initialised, `started` and `recovery`
are 0, so the first good sample starts bumplessly and the command ramps in (E-45).

A block whose law the spec does not use is left out: the step neither stores nor checks it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import actuators as kinds

SENSORS = ("q", "dq", "pa", "pb", "f_contact")
# what bridges time (a difference, a filter's memory): re-initialised on a fault
BRIDGING = ("dq_r_prev", "ddq_r_filt", "q_prev", "dq_filt", "f_filt", "f_filt_rate",
            "dq_prev", "ddq_filt", "f_window", "rate_window", "dither_phase")


@dataclass(frozen=True)
class Block:
    name: str
    start: int
    size: int

    @property
    def slice(self) -> slice:
        return slice(self.start, self.start + self.size)

    @property
    def c_name(self) -> str:
        """The member name in the C struct: '.' becomes '_'."""
        return self.name.replace(".", "_")


@dataclass(frozen=True)
class StateLayout:
    blocks: tuple[Block, ...]
    objects: tuple[str, ...]          # object names, in order
    actuated: tuple[tuple[str, str], ...]   # (joint name, its actuator's type) of every joint with state blocks

    @property
    def size(self) -> int:
        return self.blocks[-1].start + self.blocks[-1].size

    def has(self, name: str) -> bool:
        return any(b.name == name for b in self.blocks)

    def __getitem__(self, name: str) -> slice:
        for b in self.blocks:
            if b.name == name:
                return b.slice
        raise KeyError(f"no state block '{name}'; the blocks are " + ", ".join(b.name for b in self.blocks))

    @property
    def theta(self) -> dict[str, slice]:
        """object name → its θ̂ block."""
        return {o: self[f"{o}.theta_hat"] for o in self.objects}

    def clamped(self) -> list[int]:
        """Indices held inside bounds by the projection (E-5): finite by construction."""
        names = [f"{o}.theta_hat" for o in self.objects]
        names += [f"{j}.{b}" for j, t in self.actuated for b in kinds.KINDS[t].CLAMPED]
        return [i for nm in names for i in range(self[nm].start, self[nm].stop)]

    def supervision(self) -> list[int]:
        """Indices of the supervision's blocks (holds, ages, u_prev, recovery, params_used)."""
        return [i for b in self.blocks if b.name.startswith(("held.", "age.")) or b.name in
                ("u_prev", "recovery", "params_lag", "params_used") for i in range(b.start, b.start + b.size)]

    def bridging_blocks(self) -> list[str]:
        """The names of the blocks that bridge time: BRIDGING, and every actuator's own."""
        names = set(BRIDGING) | {f"{j}.{b}" for j, t in self.actuated for b in kinds.KINDS[t].BRIDGING}
        return [b.name for b in self.blocks if b.name in names]

    def bridging(self) -> list[int]:
        """Indices of the bridging blocks."""
        return [i for nm in self.bridging_blocks() for i in range(self[nm].start, self[nm].stop)]

    def assemble(self, values: dict):
        """The state vector from a value per block name (CasADi or numpy), in block order."""
        import casadi as ca
        missing = [b.name for b in self.blocks if b.name not in values]
        if missing:
            raise KeyError("no value for the state blocks " + ", ".join(missing))
        return ca.vertcat(*[values[b.name] for b in self.blocks])


def state_layout(model) -> StateLayout:
    sizes = [(f"{o.name}.theta_hat", 13) for o in model.objects]
    actuated = tuple((j.name, j.actuator.type) for j in model.joints
                     if j.actuator is not None and kinds.of(j).STATE_BLOCKS)
    sizes += [(f"{j}.{b}", k) for j, t in actuated for b, k in kinds.KINDS[t].STATE_BLOCKS]
    n = model.n_dof
    m = len(model.spec.contact.axes) if model.spec.contact is not None else 0
    control, contact = model.spec.control, model.spec.contact
    ff = contact.force_filter if contact is not None else None
    used = {"dq_r_prev": control.derivative == "filtered", "q_prev": control.joint_velocity == "estimated",
            "f_filt": ff is not None, "f_filt_rate": ff is not None and ff.type != "lowpass",
            "dq_prev": contact is not None and contact.force in ("estimated_dynamic", "estimated_friction"),
            "f_window": contact is not None and contact.force == "estimated_friction"}
    used.update(ddq_r_filt=used["dq_r_prev"], dq_filt=used["q_prev"], ddq_filt=used["dq_prev"],
                rate_window=used["f_window"], dither_phase=used["f_window"])
    N = contact.dither.period_samples if contact is not None else 0
    sizes += [(b, k) for b, k in (("dq_r_prev", n), ("ddq_r_filt", n), ("q_prev", n), ("dq_filt", n), ("f_filt", m),
                                  ("f_filt_rate", m), ("dq_prev", n), ("ddq_filt", n), ("f_window", (N - 1) * m),
                                  ("rate_window", (N - 1) * n), ("dither_phase", 1)) if used[b]]
    npr = len(kinds.reads_pressures(model))
    sensor_size = {"q": n, "dq": n, "pa": npr, "pb": npr, "f_contact": m}
    sizes += [(f"{kind}.{s}", sensor_size[s]) for s in SENSORS if sensor_size[s] for kind in ("held", "age")]
    sizes += [("u_prev", n), ("recovery", 1)]
    if model.spec.contact is not None:
        from .params import gain_indices, param_layout
        g = len(gain_indices(param_layout(model)))
        if g:
            sizes += [("params_lag", g), ("params_used", g)]
    sizes += [("started", 1)]
    blocks, k = [], 0
    for name, size in sizes:
        blocks.append(Block(name, k, size))
        k += size
    return StateLayout(tuple(blocks), tuple(o.name for o in model.objects), actuated)


def theta_bounds(model, obj) -> tuple[np.ndarray, np.ndarray]:
    """θ_lo, θ_hi of the projection (P-25): the spec's, or a margin about the nominal θ."""
    c = model.spec.control.for_object(obj.name)
    if c.lower is not None:
        return np.array(c.lower), np.array(c.upper)
    th = obj.theta
    b = model.spec.control.bounds
    margin = b.relative * np.abs(th) + b.absolute
    return th - margin, th + margin


def initial_state(model) -> np.ndarray:
    """θ̂ at the nominal parameters, every filter at rest, `started` = 0."""
    lay = state_layout(model)
    x = np.zeros(lay.size)
    for o in model.objects:
        x[lay[f"{o.name}.theta_hat"]] = o.theta
    for j in model.joints:
        if j.actuator is not None:
            for b, v in kinds.of(j).initial_state(j.actuator).items():
                x[lay[f"{j.name}.{b}"]] = v
    for s in SENSORS:
        if lay.has(f"age.{s}"):
            x[lay[f"age.{s}"]] = -1.0        # no good sample yet (E-44)
    x[lay["recovery"]] = 1.0
    if lay.has("params_used"):
        from .params import default_params, gain_indices, param_layout
        x[lay["params_lag"]] = x[lay["params_used"]] = default_params(model)[gain_indices(param_layout(model))]
    return x
