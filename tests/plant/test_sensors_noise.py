"""The pressure noise drawn for a whole run at once is the noise of one reading per sample."""
import numpy as np

from vdcgen.plant import make_rng, pressure_reading
from vdcgen.plant.sensors import SensorParams, noisy_pressure_reading, pressure_noise


def test_noise_drawn_at_once_is_the_noise_drawn_per_sample():
    s = SensorParams()
    p = np.array([[24.99e6, 3e6], [1e6, 1e3]])        # near both ends of the range: the clamp acts
    per_sample = [pressure_reading(s, p, rng) for rng in [make_rng(5)] for _ in range(200)]
    noise = pressure_noise(s, (200,) + p.shape, make_rng(5))
    at_once = [noisy_pressure_reading(s, p, noise[k]) for k in range(200)]
    assert np.array_equal(np.array(per_sample), np.array(at_once))
    assert np.array(at_once).max() == s.pressure_full_scale and np.array(at_once).min() == 0.0
