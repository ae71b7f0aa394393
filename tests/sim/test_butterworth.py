"""vdcgen.sim.butterworth against scipy.signal: the same sections and the same zero-phase output."""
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
