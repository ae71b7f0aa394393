"""vdcgen.sim.butterworth against scipy.signal: the same sections and the same zero-phase output."""
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from vdcgen.sim.butterworth import highpass_sos, zero_phase
from vdcgen.sim.oscillation import F_LO, ORDER, high_pass


@pytest.mark.parametrize("order", [2, 4, 6])
@pytest.mark.parametrize("Ts", [0.001, 0.003, 0.01])
def test_sections_are_scipys(order, Ts):
    ref = signal.butter(order, F_LO, "highpass", fs=1.0 / Ts, output="sos")
    np.testing.assert_allclose(highpass_sos(order, F_LO, 1.0 / Ts), ref, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("shape", [(3334,), (3334, 2), (400, 3), (5, 1)])
def test_zero_phase_is_sosfiltfilt(shape):
    rng = np.random.default_rng(7)
    Ts = 0.003
    x = np.cumsum(rng.normal(size=shape), axis=0) + 50.0 * np.sin(2 * np.pi * 12.0 * Ts * np.arange(shape[0])).reshape(
        (-1,) + (1,) * (len(shape) - 1))
    sos = signal.butter(ORDER, F_LO, "highpass", fs=1.0 / Ts, output="sos")
    pad = min(len(x) - 1, int(round(0.5 / (F_LO * Ts))))
    ref = signal.sosfiltfilt(sos, x, axis=0, padlen=pad)
    assert high_pass(x, Ts).shape == ref.shape
    np.testing.assert_allclose(zero_phase(sos, x, pad), ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))
    np.testing.assert_allclose(high_pass(x, Ts), ref, rtol=1e-11, atol=1e-11 * np.max(np.abs(ref)))


def test_odd_order_is_refused():
    with pytest.raises(ValueError, match="even order"):
        highpass_sos(3, F_LO, 333.0)


def _sample_by_sample(sos, x, padlen, dtype=float):
    """The filter as vdcgen computed it before its block form (and as scipy's sosfiltfilt does):
    direct form II transposed, one sample after another, each pass from the steady state of its
    first sample; in `dtype`'s arithmetic."""
    zi = signal.sosfilt_zi(sos).astype(dtype)
    sos = [tuple(r) for r in np.asarray(sos, dtype)]

    def cascade(v, z):
        z, out = [list(r) for r in z], []
        for w in v:
            for (b0, b1, b2, _, a1, a2), s in zip(sos, z):
                y = b0 * w + s[0]
                s[0] = b1 * w - a1 * y + s[1]
                s[1] = b2 * w - a2 * y
                w = y
            out.append(w)
        return out

    cols = []
    for v in np.reshape(x, (len(x), -1)).T.astype(dtype):
        ext = np.concatenate([2 * v[0] - v[padlen:0:-1], v, 2 * v[-1] - v[-2:-(padlen + 2):-1]])
        fwd = cascade(ext, zi * ext[0])
        cols.append(cascade(fwd[::-1], zi * fwd[-1])[::-1][padlen:len(ext) - padlen])
    return np.reshape(np.array(cols, float).T, np.shape(x))


@pytest.mark.parametrize("Ts", [0.001, 0.003, 0.01])
@pytest.mark.parametrize("n", [2000, 129, 64, 3])
def test_blocks_equal_the_sample_by_sample_filter(Ts, n):
    """Random walks on an offset, a tone and white noise, any length against BLOCK, several
    channels at once: the block form is the recurrence to rounding. Rounding scales with the
    input (both forms are 1e-11 of these outputs, 5e-14 of the inputs, off a long-double run at
    Ts = 1 ms), so the tolerance is 1e-12 of the input's largest value."""
    rng = np.random.default_rng(n)
    x = (300.0 + np.cumsum(rng.normal(size=(n, 3)), axis=0) + rng.normal(size=(n, 3))
         + np.sin(2 * np.pi * 25.0 * Ts * np.arange(n))[:, None])
    sos = highpass_sos(ORDER, F_LO, 1.0 / Ts)
    pad = min(n - 1, int(round(0.5 / (F_LO * Ts))))
    ref = _sample_by_sample(sos, x, pad)
    np.testing.assert_allclose(zero_phase(sos, x, pad), ref, rtol=0, atol=1e-12 * np.max(np.abs(x)))
    np.testing.assert_allclose(zero_phase(sos, x[:, 1], pad), ref[:, 1], rtol=0, atol=1e-12 * np.max(np.abs(x)))


@pytest.mark.skipif(np.finfo(np.longdouble).eps >= np.finfo(float).eps, reason="long double is double here")
@pytest.mark.parametrize("Ts", [0.001, 0.003])
def test_blocks_round_less_than_sosfiltfilt(Ts):
    """Off the recurrence in long double (64-bit mantissa), the block form's error is within that
    of scipy's sosfiltfilt in double: a signal far from zero (a force on a surface) costs it nothing."""
    rng = np.random.default_rng(3)
    n = 2000
    x = -2700.0 + np.cumsum(rng.normal(size=(n, 2)), axis=0) + 5.0 * np.sin(2 * np.pi * 17.0 * Ts * np.arange(n))[:, None]
    sos = highpass_sos(ORDER, F_LO, 1.0 / Ts)
    pad = int(round(0.5 / (F_LO * Ts)))
    exact = _sample_by_sample(sos, x, pad, np.longdouble)
    ours = np.max(np.abs(zero_phase(sos, x, pad) - exact))
    scipys = np.max(np.abs(signal.sosfiltfilt(sos, x, axis=0, padlen=pad) - exact))
    assert ours <= scipys and ours < 1e-13 * np.max(np.abs(x))


def test_the_simulation_does_not_import_scipy_signal():
    """The point of this module: `vdcgen simulate`'s modules leave scipy.signal (≈ 1 s) unimported."""
    code = "import sys, vdcgen.sim.api, vdcgen.sim.summary; print('scipy.signal' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
