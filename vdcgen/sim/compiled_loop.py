"""The closed loop in compiled code: vdcgen/sim/closed_loop.c, one call from Python per chunk.

The chunk runs, sample by sample, what vdcgen.sim.loop's Python loop runs (the encoders, the
transmitters with their lag and the noise drawn before the run, the reference sampled before the
run, the ideal force sensor, the generated controller step, the delay queue, the record, the plant
sample), through the harness's own buffers of the step and the plant: the same libraries, the same
operations, so the record is the same to the last bit (tests/sim/test_compiled_loop.py).

A chunk ends where Python has something to do: a sample with a fault injection or a retune
(vdcgen.sim.injection acts between the sensors and the step: `sense`, the injection, then the run
from the step on), a progress line, the run's end. Piston sensors (control.joint_sensors:
pistons: each reading is its mechanism's x(θ), a Python function) and a plant or a step that is not
a harness CFunction (backend="python", a sweep's or a test's wrapper) keep the Python loop, and so
does a float step (vdcgen compile --real float: `simulate --real float`): closed_loop.c's buffers
are double, and `ClosedLoop` refuses a function of another casadi_real or casadi_int.
"""
from __future__ import annotations

import bisect
import ctypes
import functools
import math
from pathlib import Path

import numpy as np

from ..harness import Harness
from ..harness.errors import CallError

SOURCE = Path(__file__).with_name("closed_loop.c")
I64, F64 = ctypes.c_longlong, ctypes.c_double
P = ctypes.c_void_p


class _Call(ctypes.Structure):
    _fields_ = [("f", P), ("arg", P), ("res", P), ("iw", P), ("w", P), ("mem", I64)]


def _fields(names: str, t) -> list:
    return [(nm, t) for nm in names.split()]


class _Loop(ctypes.Structure):
    """closed_loop.c's `vdc_loop`, field for field."""
    _fields_ = (_fields("n nc m nh ny nv n_mass n_force n_state delay N", I64)
                + [("outputs", _Call), ("step", _Call), ("sample", _Call)]
                + _fields("y y_next o_y u_out u_sample o_p o_v o_F o_R o_effort", P)
                + _fields("a_state a_chi_d a_dchi_d a_ddchi_d a_f_d a_q a_dq a_pa a_pb a_f", P)
                + _fields("r_u r_state_next r_gf r_fault r_status r_fpr", P)
                + _fields("ctrl i_a i_b enc_step", P)
                + [("noise", P), ("p_full_scale", F64)] + _fields("lag_on lag_started", I64)
                + _fields("lag_a lag_c", F64) + _fields("lag_y lag_p lag_in", P)
                + _fields("force_i force_j s_chi_d s_dchi_d s_ddchi_d s_f_d queue", P) + [("head", I64), ("u", P)]
                + _fields("rec_y rec_p rec_v rec_F rec_R rec_effort rec_u rec_ua rec_gf rec_mass rec_fault "
                          "rec_status rec_fpr rec_q rec_dq rec_pa rec_pb rec_f i_mass", P)
                + _fields("stopped_at failed_call failed_at", I64))


REFERENCE = ("chi_d", "dchi_d", "ddchi_d", "f_d")    # the step's reference inputs, sampled before the run
CALLS = {1: "plant_outputs", 2: "the controller step", 3: "plant_sample"}     # vdc_loop.failed_call


def _check_layout(lib) -> None:
    """The ctypes mirror is closed_loop.c's struct: its size, and every field's name and offset."""
    size, count, field = lib.symbol("vdc_loop_size"), lib.symbol("vdc_loop_fields"), lib.symbol("vdc_loop_field")
    size.restype, size.argtypes, count.restype, count.argtypes = I64, [], I64, []
    field.restype, field.argtypes = ctypes.c_char_p, [I64, ctypes.POINTER(I64)]
    offset = I64()
    c_side = {field(i, ctypes.byref(offset)).decode(): offset.value for i in range(count())}
    mirror = {name: getattr(_Loop, name).offset for name, _ in _Loop._fields_}
    if size() != ctypes.sizeof(_Loop) or c_side != mirror:
        raise RuntimeError(f"closed_loop.c's vdc_loop ({size()} bytes) is not its ctypes mirror "
                           f"({ctypes.sizeof(_Loop)} bytes): fields {sorted(set(c_side.items()) ^ set(mirror.items()))}")


@functools.lru_cache(maxsize=None)
def _library():
    """(vdc_loop_sense, vdc_loop_run) of the compiled closed_loop.c (the harness's build cache;
    -ffp-contract=off: the C's arithmetic is numpy's, operation by operation)."""
    lib = Harness.from_sources([SOURCE], extra_flags=["-ffp-contract=off"]).library
    _check_layout(lib)
    sense, run = lib.symbol("vdc_loop_sense"), lib.symbol("vdc_loop_run")
    sense.restype, sense.argtypes = ctypes.c_int, [ctypes.POINTER(_Loop), I64]
    run.restype, run.argtypes = ctypes.c_int, [ctypes.POINTER(_Loop), I64, I64, I64]
    return lib, sense, run


def applies(port, step, sensors) -> bool:
    """The compiled loop runs this run: the compiled plant, a harness step, no piston readers, and
    every function in closed_loop.c's types (casadi_int long long, casadi_real double): a float
    step (vdcgen compile --real float) keeps the Python loop, whose assignments into its float32
    buffers convert."""
    if not (hasattr(port, "sample_function") and hasattr(step, "c_call")) or sensors.readers:
        return False
    return not _foreign_types(step, port.sample_function, port.outputs_function)


def _foreign_types(*functions) -> list[str]:
    """The functions whose library is not in closed_loop.c's types (vdc_int, double), with theirs."""
    return [f"{f.name} (casadi_int {f.library.int_size} bytes, casadi_real {f.library.real_size} bytes)"
            for f in functions if (f.library.int_size, f.library.real_size) != (8, 8)]


INDICES = {"ctrl", "i_a", "i_b", "force_i", "force_j", "i_mass"}          # vdc_int arrays; the rest double


def _ptr(name: str, a, size: int | None) -> int | None:
    """The address of the C-contiguous array bound to field `name` (None: NULL), checked to hold
    the `size` entries the C reads or writes there and to be of the field's type."""
    if a is None:
        if size:
            raise ValueError(f"closed loop: {name} is missing ({size} entries expected)")
        return None
    dtype = np.int64 if name in INDICES else np.float64
    if not a.flags.c_contiguous or a.dtype != dtype or (size is not None and a.size != size):
        raise ValueError(f"closed loop: {name} is {a.dtype} {a.shape} (contiguous {a.flags.c_contiguous}), "
                         f"expected {size} contiguous {np.dtype(dtype).name}")
    return a.ctypes.data


def _call(fn) -> _Call:
    f, arg, res, iw, w, mem = fn.c_call
    return _Call(f, arg, res, iw, w, mem)


class ClosedLoop:
    """The `vdc_loop` of one run, bound to its buffers (kept alive here as long as the loop)."""

    def __init__(self, port, step, arg, res, sensors, series, rec, r_y, r_v, i_mass, delay, N, n_state):
        foreign = _foreign_types(step, port.sample_function, port.outputs_function)
        if foreign:            # closed_loop.c would hand them double buffers: refused, never converted silently
            raise TypeError("the compiled closed loop calls its functions with long long and double buffers; "
                            + ", ".join(foreign) + " would read them as another type (run the Python loop)")
        lib, self._sense, self._run = _library()
        plant = port.plant
        n, nc, nh = plant.n, len(plant.controlled), len(plant.layout.hydraulic)
        m = len(arg["chi_d"])
        lag = sensors.lag_coefficients
        keep = {
            "ctrl": np.ascontiguousarray(plant.controlled, np.int64),
            "i_a": np.ascontiguousarray(sensors.i_a, np.int64), "i_b": np.ascontiguousarray(sensors.i_b, np.int64),
            "enc_step": np.ascontiguousarray(sensors.steps, np.float64),
            "noise": np.ascontiguousarray(sensors.noise, np.float64),
            "lag_y": np.zeros(2 * nh), "lag_p": np.zeros(2 * nh), "lag_in": np.zeros(2 * nh),
            "force_i": np.array([i for i, _ in sensors.force_rows], np.int64),
            "force_j": np.array([j for _, j in sensors.force_rows], np.int64),
            "queue": np.zeros(max(delay, 1) * n), "u": np.zeros(n),
            "i_mass": np.ascontiguousarray(i_mass, np.int64),
            **{f"s_{k}": np.ascontiguousarray(v, np.float64) for k, v in series.items()},
        }
        self._keep = (keep, port, step, arg, res, rec, r_y, r_v)
        if nh and ("pa" not in arg or len(arg["pa"]) != nh):
            raise ValueError("the step's pressure inputs do not match the plant's hydraulic actuators")
        ny, nv, n_mass, n_force = plant.size, len(port.v_rows), len(i_mass), len(keep["force_i"])
        L = _Loop(n=n, nc=nc, m=m, nh=nh, ny=ny, nv=nv, n_mass=n_mass, n_force=n_force, n_state=n_state,
                  delay=delay, N=N,
                  outputs=_call(port.outputs_function), step=_call(step), sample=_call(port.sample_function),
                  p_full_scale=sensors.full_scale, lag_on=int(lag is not None), lag_started=0,
                  lag_a=lag[0] if lag else 0.0, lag_c=lag[1] if lag else 0.0, head=0, stopped_at=-1)
        y_next, = port.sample_function.nz_out
        o_y = port.outputs_function.nz_in[0]
        o_p, o_v, o_F, o_R, o_effort = port.out
        bound = {"y": port.y, "y_next": y_next, "o_y": o_y, "u_out": port.u_out, "u_sample": port.u_sample, "o_p": o_p,
                 "o_v": o_v, "o_F": o_F, "o_R": o_R, "o_effort": o_effort,
                 **{f"a_{k}": arg.get(k) for k in ("state", *REFERENCE, "q", "dq", "pa", "pb")},
                 "a_f": arg["f_contact"],
                 "r_u": res["u"], "r_state_next": res["state_next"], "r_gf": res["f_contact_used"],
                 "r_fault": res["fault"], "r_status": res["status"], "r_fpr": res.get("f_pr") if nh else None,
                 "rec_y": r_y, "rec_v": r_v,
                 **{f"rec_{k}": rec[k] for k in ("p", "R", "effort", "u")},
                 "rec_F": rec["F_env"], "rec_ua": rec["u_applied"], "rec_gf": rec["Gf_used"],
                 "rec_mass": rec["theta_mass"], "rec_fault": rec["fault"], "rec_status": rec["status"],
                 "rec_fpr": rec["f_pr"] if nh else None,
                 **{f"rec_{k}": rec[f"sensed_{k}"] for k in ("q", "dq")},
                 "rec_pa": rec["sensed_pa"] if nh else None, "rec_pb": rec["sensed_pb"] if nh else None,
                 "rec_f": rec["sensed_f_contact"], **keep}
        rows, h = N + 1, nh if nh else None
        sizes = {"y": ny, "y_next": ny, "o_y": ny, "u_out": n, "u_sample": n, "o_p": 3, "o_v": nv, "o_F": 3,
                 "o_R": 9, "o_effort": n, "a_state": n_state, "a_q": nc, "a_dq": nc, "a_pa": h, "a_pb": h,
                 "a_f": m, "r_u": nc, "r_state_next": n_state, "r_gf": m, "r_fault": 1, "r_status": 1, "r_fpr": h,
                 "ctrl": nc, "i_a": nh, "i_b": nh, "enc_step": nc, "noise": rows * nh * 2, "lag_y": 2 * nh,
                 "lag_p": 2 * nh, "lag_in": 2 * nh, "force_i": n_force, "force_j": n_force,
                 "queue": max(delay, 1) * n, "u": n, "i_mass": n_mass,
                 "rec_y": rows * ny, "rec_p": rows * 3, "rec_v": rows * nv, "rec_F": rows * 3, "rec_R": rows * 9,
                 "rec_effort": rows * n, "rec_u": rows * n, "rec_ua": rows * n, "rec_gf": rows * m,
                 "rec_mass": rows * n_mass, "rec_fault": rows, "rec_status": rows,
                 "rec_fpr": rows * nh if nh else None, "rec_q": rows * nc, "rec_dq": rows * nc,
                 "rec_pa": rows * nh if nh else None, "rec_pb": rows * nh if nh else None, "rec_f": rows * m,
                 **{f"s_{k}": rows * m for k in REFERENCE}, **{f"a_{k}": m for k in REFERENCE}}
        for field, a in bound.items():
            setattr(L, field, _ptr(field, a, sizes[field]))
        self.loop = L
        self._ref = ctypes.byref(L)

    def _failed(self, flag: int):
        L = self.loop
        return CallError(f"{CALLS.get(L.failed_call, 'a generated function')} returned error flag {flag} "
                         f"at sample {L.failed_at} (the compiled closed loop)")

    def sense(self, k: int) -> None:
        """Sample k's plant outputs, sensors and reference into the step's inputs (before an injection)."""
        flag = self._sense(self._ref, k)
        if flag:
            raise self._failed(flag)

    def run(self, k0: int, k1: int, sensed: bool = False) -> int | None:
        """Samples k0 … k1 − 1; the sample at which a non-finite y or u stopped the run, else None."""
        flag = self._run(self._ref, k0, k1, int(sensed))
        if flag:
            raise self._failed(flag)
        s = self.loop.stopped_at
        return None if s < 0 else int(s)


def run_chunks(cl: ClosedLoop, inject: dict, N: int, Ts: float, next_report: float, progress_every: float,
               report) -> int | None:
    """Samples 0 … N in chunks: each ends before a sample with an injection (`inject[k]()` acts
    between that sample's sensors and its step), after a sample whose time reaches the next
    progress report (`report(k)`, as the Python loop's `t >= next_report`), or at the end. The
    sample at which a non-finite state stopped the run, else None."""
    k, events = 0, sorted(e for e in inject if e <= N)
    while k <= N:
        act = inject.get(k)
        if act is not None:
            cl.sense(k)
            act()
        i = bisect.bisect_right(events, k)                   # the next injection after k
        k_report = report_sample(k, next_report, Ts, N)
        stop = min(events[i] if i < len(events) else N + 1, k_report + 1)
        stopped = cl.run(k, stop, sensed=act is not None)
        if stopped is not None:
            return stopped
        k = stop
        if stop - 1 == k_report and k_report < N:
            report(k_report)
            next_report += progress_every
    return None


def report_sample(k: int, next_report: float, Ts: float, N: int) -> int:
    """The first sample k' >= k whose time k' Ts reaches next_report (the Python loop's `t >= next_report`),
    at most N (no report is due before the end: N; so is a report time that is not finite)."""
    if not next_report <= N * Ts:
        return N
    kr = max(k, int(math.floor(next_report / Ts)) - 1)
    while kr * Ts < next_report:
        kr += 1
    return kr
