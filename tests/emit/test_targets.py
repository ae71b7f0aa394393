"""The emitted C on the ARM targets (issue 25, vdcgen/emit/targets.py), under emulation: the fault
contract's replay (tests/emit/test_fault_contract.py: a valid sequence, then every fault case) run
on 32-bit ARM Linux under qemu-user gives the x86-64 build's codes, commands and states to 1e-12;
the float build, compiled for the Cortex-M4F with the conversion warnings as errors, runs it on
QEMU's mps2-an386 and keeps the contract, its stack (painted) within the bound the manifest and
the header state (vdcgen/emit/footprint.py). Each skips, with the command that
installs the tools, where they are missing (tools/install-targets; .ci/run runs it)."""
import json
import re
import subprocess

import numpy as np
import pytest

from vdcgen.controller import fault
from vdcgen.controller.layout import state_layout
from vdcgen.controller.step import command_limit
from vdcgen.emit import footprint
from vdcgen.emit.config import EmitConfig
from vdcgen.emit.targets import MPS2_AN386, TARGETS, toolchain_file
from vdcgen.scalar import FLOAT

from ..controller.variants import variant
from .conftest import PEDANTIC
from .test_fault_contract import FAULT_AT, STEPS, write_replay

# a double operation would be software floating point on the M4F
CONVERSIONS = ("-Wdouble-promotion", "-Wfloat-conversion")

SPECS = ("hydraulic_2dof", "panda")       # cylinders and pressures; torque actuators and rotations


def _build(t, d, name, out, sources, extra=(), opt="-O0"):
    """A program for target t (-O0: the replay compares arithmetic, not speed, and -O0 compiles
    fastest; -O1 where the emulator is the cost), with the conversion warnings, which a float
    build must pass."""
    cmd = [t.cc, "-std=c99", opt, *t.flags, *PEDANTIC, *CONVERSIONS, f"-I{d}", *extra, *map(str, sources), "-lm", "-o", str(out)]
    if t.static:
        cmd.insert(1, "-static")
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, f"{t.name}: {r.stderr[-3000:]}"
    return out


def _run(t, exe, d):
    r = subprocess.run([*t.runner, str(exe), str(d / "inputs.bin"), str(d / "cases.bin"), str(d / "results.bin")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{t.name}: exit {r.returncode}: {r.stderr[-2000:]}"
    return np.fromfile(d / "results.bin")


@pytest.mark.parametrize("name", ["hydraulic_2dof"])     # the Panda's ARM run is the Cortex-M4F's, below
def test_the_replay_on_32_bit_arm_linux_equals_x86_64(name, tmp_path):
    arm = TARGETS["armhf"]
    why = arm.missing()
    if why:
        pytest.skip(why)
    model = variant(name, {})
    gen, sources, runs, _ = write_replay(model, tmp_path)
    results = {}
    for t in (TARGETS["host"], arm):
        exe = _build(t, gen, model.name, tmp_path / f"replay-{t.name}", sources)
        results[t.name] = _run(t, exe, tmp_path).reshape(runs, STEPS, -1)
    host, got = results["host"], results["armhf"]
    assert np.array_equal(host[..., 0], got[..., 0]), "the fault codes differ"
    scale = np.maximum(np.abs(host), 1.0)
    err = float(np.max(np.abs(got - host) / scale))
    print(f"{name}: 32-bit ARM against x86-64, largest relative difference {err:.2e} over {runs} runs")
    assert err <= 1e-12, f"{name}: the 32-bit ARM replay differs from x86-64 by {err:.2e}"
    assert np.any(host[0, :, 0] == 0) and np.any(host[1:, FAULT_AT, 0] != 0)      # valid steps and faults


# the float step on the Cortex-M4F against the same float C on x86-64: glibc's and newlib's float
# libm (sinf, sqrtf, ...) round differently by an ulp here and there, and the replay carries it on.
# Measured: commands within 2.9e-4 of full scale (the rig), the estimates θ̂ within 4e-4; the
# difference quotients (df_pr, q̈_r: an ulp of a force over Ts) differ by up to 10 %
M4F_COMMAND_BOUND = 1e-3          # |Δu| over full scale (a valve's 1, an effort limit)
M4F_ESTIMATE_BOUND = 1e-3         # |Δθ̂| over max(|θ̂|, 1)


@pytest.mark.parametrize("name", SPECS)
def test_the_float_replay_on_a_cortex_m4f_under_qemu_equals_the_host_float_build(name, tmp_path):
    """The fault contract's replay of the float build on QEMU's mps2-an386 (semihosting): the same
    fault codes as the float C on x86-64 at every step of every case (NaN, ±Inf, ranges), every
    output finite, commands within M4F_COMMAND_BOUND of full scale, θ̂ within M4F_ESTIMATE_BOUND;
    built at the footprint's -O2, the stack the step used within the stated bound."""
    m4 = TARGETS["cortex-m4f"]
    why = m4.missing()
    if why:
        pytest.skip(why)
    model = variant(name, {})
    gen, sources, runs, cases = write_replay(model, tmp_path, EmitConfig(real="float", target="cortex-m4f"), state_every=8)
    assert (gen / "toolchain-cortex-m4f.cmake").read_text() == toolchain_file(m4, "float")
    host = _run(TARGETS["host"], _build(TARGETS["host"], gen, model.name, tmp_path / "replay-host", sources),
                tmp_path).reshape(runs, STEPS, -1)
    step = json.loads((gen / "manifest.json").read_text())["footprint"]["entry_points"][f"{model.name}_step"]
    bound = step["stack_bound_bytes"]
    header = (gen / f"{model.name}.h").read_text()
    assert f"#define {model.name.upper()}_STEP_STACK_BOUND {bound}\n" in header, "the header's bound is not the manifest's"
    paint = 2 * bound // 4                     # words painted below sp before each step: twice the bound
    exe = _build(m4, gen, model.name, tmp_path / "replay.elf",
                 [MPS2_AN386["startup"], *sources],
                 ("-DVDCGEN_ARGV=\"replay\",\"inputs.bin\",\"cases.bin\",\"results.bin\"", f"-DVDCGEN_STACK_PAINT={paint}",
                  *MPS2_AN386["link"], "-T", str(MPS2_AN386["linker_script"])), opt=footprint.OPT)
    (tmp_path / "results.bin").unlink()
    r = subprocess.run([*MPS2_AN386["machine"], str(exe)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, f"exit {r.returncode}: {(r.stdout + r.stderr)[-2000:]}"
    # the stack the step really used, on every sample of every case, within the stated bound; the
    # generated code's own frames are most of it (a painting that saw nothing would be no check)
    used = int(re.search(r"stack high water (\d+)", r.stdout).group(1))
    print(f"{name}: the step's stack on the M4F: {used} B used, {step['stack_bytes']} B gcc's frames, "
          f"{bound} B the bound (manifest and header)")
    assert step["stack_bytes"] // 2 <= used <= bound, (used, step["stack_bytes"], bound)
    got = np.fromfile(tmp_path / "results.bin").reshape(runs, STEPS, -1)
    # the float build keeps the fault contract (not only agrees with the M4F): the valid run has no
    # fault, and every case its bit, but where the value is beyond float's range: a double
    # converted to float is then ±Inf (undefined in ISO C without Annex F; IEEE here), a non-finite
    # input, and the 1e149 mass estimate a non-finite state instead of an overflow inside
    assert np.all(host[0, :, 0] == 0), host[0, :, 0]
    as_inf = {"state": "STATE_NONFINITE", "q": "SENSOR_NONFINITE", "dq": "SENSOR_NONFINITE", "pa": "SENSOR_NONFINITE",
              "pb": "SENSOR_NONFINITE", "f_contact": "SENSOR_NONFINITE", "chi_d": "REFERENCE_NONFINITE",
              "dchi_d": "REFERENCE_NONFINITE", "ddchi_d": "REFERENCE_NONFINITE", "f_d": "REFERENCE_NONFINITE",
              "params": "PARAMS_INVALID"}
    for k, (label, port, _, value, bit) in enumerate(cases, start=1):
        if np.isfinite(value) and abs(value) > FLOAT.max:
            bit = fault.BIT[as_inf[port]]
        assert int(host[k, FAULT_AT, 0]) & bit, (label, int(host[k, FAULT_AT, 0]), bit)
    assert np.array_equal(host[..., 0], got[..., 0]), "the fault codes differ"
    assert np.all(got[..., 1] == 1) and np.all(got[..., 2] == 1), "a non-finite output or state on the M4F"
    nu = model.n_dof
    full = np.array([command_limit(j) for j in model.joints], float)
    du = float(np.max(np.abs(got[..., 3:3 + nu] - host[..., 3:3 + nu]) / full))
    theta = [i for b in state_layout(model).blocks if "theta" in b.name.split(".")[-1]
             for i in range(3 + nu + b.start, 3 + nu + b.start + b.size)]
    dtheta = float(np.max(np.abs(got[..., theta] - host[..., theta]) / np.maximum(np.abs(host[..., theta]), 1.0)))
    print(f"{name}: Cortex-M4F against x86-64 (float) over {runs} runs: |du| {du:.2e} of full scale, "
          f"|dtheta| {dtheta:.2e}")
    assert du <= M4F_COMMAND_BOUND and dtheta <= M4F_ESTIMATE_BOUND, (du, dtheta)
