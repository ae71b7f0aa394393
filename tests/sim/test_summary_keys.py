"""The summary numbers of issue 12 on hand-made records, whose right answer is known by construction:
the pressing plateau (the median over the hold, not pulled down by the unloading), the joint-limit
violations, and the orientation error on the rotational axes."""
import numpy as np
import pytest

from vdcgen.sim.summary import error_keys, limit_keys, plateau


def test_plateau_is_the_median_of_the_hold_and_ignores_the_unloading():
    t = np.arange(0.0, 6.0, 0.01)
    Gf = np.where(t < 1.0, -9500.0 * t, -9500.0)                      # ramp in, then hold
    Gf = np.where(t > 4.0, -9500.0 * np.clip(5.0 - t, 0.0, 1.0), Gf)   # unload from 4 s to 5 s
    Gf[(t > 2.0) & (t < 2.05)] = -20000.0                             # a short spike in the hold
    rest = (t > 1.0) & (t < 4.0)                                      # χ̇_d = 0
    window = t >= 0.5
    episode = (0, len(t) - 1)
    assert plateau(t, Gf, rest, episode, window) == -9500.0
    assert np.mean(Gf[window]) > -8000.0                              # what the old mean reported


def test_limit_violations_name_the_joint_its_largest_excursion_and_when():
    t = np.arange(0.0, 2.0, 0.001)
    q = np.stack([0.2 * np.sin(np.pi * t), -2.5 - 0.33 * np.exp(-((t - 1.2) / 0.1) ** 2)], axis=1)
    info = {"joints": ["lift", "tilt"], "joint_limits": [(-1.0, 1.0), (-2.5, 2.5)]}
    keys = limit_keys({"t": t, "q": q}, info)
    assert list(keys["limit_violations"]) == ["tilt"]
    v = keys["limit_violations"]["tilt"]
    assert v["limit"] == "lower" and v["at"] == -2.5
    assert abs(v["excursion"] - 0.33) < 1e-9 and abs(v["t_s"] - 1.2) < 1e-9
    assert keys["max_limit_excursion"] == v["excursion"]
    assert limit_keys({"t": t, "q": 0.1 * q}, info) == {"limit_violations": {}, "max_limit_excursion": 0.0}


def test_orientation_error_is_the_norm_over_the_rotational_axes_only():
    e = np.zeros((3, 6))
    e[1, 3:] = [0.003, -0.004, 0.0]           # 5 mrad
    e[2, :3] = [0.3, 0.4, 0.0]                # 0.5 m, not an angle
    sig = {"axes": ["x", "y", "z", "rx", "ry", "rz"], "n_task": None}
    keys = error_keys({"e": e}, sig, np.zeros(3, bool))
    assert abs(keys["max_orientation_error_rad"] - 0.005) < 1e-15
    assert abs(keys["max_cartesian_error_m"] - 0.5) < 1e-15
    assert error_keys({"e": e[:, :2]}, {"axes": ["x", "y"], "n_task": None},
                      np.zeros(3, bool))["max_orientation_error_rad"] is None


@pytest.mark.parametrize("axes", [("x", "y"), ("x", "y", "z"), ("x", "z", "rx", "ry", "rz")])
def test_the_task_signals_of_a_run_are_every_samples_task_error_and_force(axes):
    """summary.task_signals takes e and Gf of every sample at once on linear axes; they are, bit for
    bit, preflight.task_error and loop.task_force (the loop's ideal sensor) sample by sample."""
    from scipy.spatial.transform import Rotation
    from vdcgen.sim.loop import task_force
    from vdcgen.sim.preflight import task_error
    from vdcgen.sim.summary import task_signals
    rng, N, m = np.random.default_rng(2), 50, len(axes)
    R = Rotation.random(N, random_state=3).as_matrix()
    rec = {"t": np.arange(N) * 3e-3, "chi_d": rng.normal(size=(N, m)), "dchi_d": rng.normal(size=(N, m)),
           "f_d": rng.normal(size=(N, m)), "p": rng.normal(size=(N, 3)), "v": rng.normal(size=(N, 6)),
           "F_env": rng.normal(size=(N, 3)), "R": np.transpose(R, (0, 2, 1)).reshape(N, 9)}   # column-major
    task_signals(rec, {"axes": axes, "D_d": np.eye(m), "K_d": np.eye(m)})
    assert np.array_equal(rec["e"], np.array([task_error(axes, c, p, r) for c, p, r in zip(rec["chi_d"], rec["p"], R)]))
    assert np.array_equal(rec["Gf"], np.array([task_force(axes, F) for F in rec["F_env"]]))
