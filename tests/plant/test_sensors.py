import numpy as np
import pytest

from vdcgen.plant import SensorParams, encoder_reading, lever, make_rng, pressure_reading, quantise

from .helpers import cylinders, reference_plant, reference_spec


def test_quantise_step_and_error():
    step = 1e-3
    x = np.linspace(-0.0123, 0.0456, 997)
    q = quantise(x, step)
    np.testing.assert_allclose(q / step, np.round(q / step), atol=1e-9)
    assert np.max(np.abs(q - x)) <= step / 2 + 1e-15
    levels = np.unique(np.round(q / step))
    assert np.all(np.diff(levels) == 1)            # consecutive levels one step apart
    np.testing.assert_array_equal(quantise(x, 0.0), x)


def test_encoder_step_resolves_piston_travel_over_the_joint_range():
    spec = reference_spec()
    p = reference_plant()
    for c in cylinders(p):
        j = spec.joint(c.joint)
        th = np.linspace(j.lower, j.upper, 2001)
        travel = np.abs(lever(c.linkage, th)) * c.encoder_step
        assert travel.max() <= p.sensors.piston_resolution * (1 + 1e-4)
        assert travel.max() >= p.sensors.piston_resolution * 0.999
        reading = encoder_reading(0.6123456, c.encoder_step)
        assert abs(reading - 0.6123456) <= c.encoder_step / 2


def test_pressure_noise_statistics():
    s = SensorParams()
    assert s.pressure_sigma == pytest.approx(25e3)
    n = 40000
    r = pressure_reading(s, np.full(n, 10e6), make_rng(1))
    assert np.std(r) == pytest.approx(25e3, rel=0.02)
    assert abs(np.mean(r) - 10e6) < 5 * 25e3 / np.sqrt(n)


def test_pressure_noise_is_reproducible_from_the_seed():
    s = SensorParams()
    p = np.array([5e6, 12e6])
    a = [pressure_reading(s, p, make_rng(7)) for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])
    assert not np.array_equal(a[0], pressure_reading(s, p, make_rng(8)))
    rng = make_rng(7)
    seq = np.concatenate([pressure_reading(s, p, rng), pressure_reading(s, p, rng)])
    assert not np.array_equal(seq[:2], seq[2:])     # a stream, not a repeated draw


def test_transmitter_range_clamp():
    s = SensorParams()
    r = pressure_reading(s, np.array([-2e6, 0.0, 30e6, 25e6]), make_rng(0))
    assert r.min() >= 0.0 and r.max() <= 25e6
    assert r[0] == 0.0 and r[2] == 25e6
