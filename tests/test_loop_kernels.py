"""The experiment loop's compiled per-tick helpers against the NumPy expressions they replaced."""

from __future__ import annotations

import numpy as np

from quadarm.control.so3 import exp_map
from quadarm.experiments.loop import rpy_from_matrix, torque_ratios


def test_rpy_gives_numpys_bits() -> None:
    rng = np.random.default_rng(0)
    for R in exp_map(rng.standard_normal((20000, 3)) * 2.0):
        expected = np.array([
            np.arctan2(R[2, 1], R[2, 2]),
            np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0])),
            np.arctan2(R[1, 0], R[0, 0]),
        ])  # fmt: skip
        assert np.array_equal(rpy_from_matrix(R), expected)
    assert np.array_equal(rpy_from_matrix(np.eye(3)), np.zeros(3))


def test_torque_ratios_are_the_maxima_of_abs_tau_over_effort() -> None:
    rng = np.random.default_rng(1)
    effort = rng.uniform(5.0, 150.0, 18)
    for _ in range(2000):
        tau = rng.standard_normal(18) * effort * rng.uniform(0.1, 2.0)
        ratio = np.abs(tau) / effort
        assert torque_ratios(tau, effort, 12) == (ratio.max(), ratio[:12].max())
    tau = np.zeros(18)
    tau[15] = np.nan  # an arm joint's NaN: the whole maximum is NaN, the legs' is not
    top, legs = torque_ratios(tau, effort, 12)
    assert np.isnan(top) and legs == 0.0
    tau[3] = np.nan
    assert all(np.isnan(v) for v in torque_ratios(tau, effort, 12))


def test_crawl_reference_rows_are_np_where() -> None:
    """The crawl's stance/swing row selection against np.where, to the bit, every stance set."""
    from quadarm.planning.crawl import _select_rows

    rng = np.random.default_rng(2)
    for code in range(16):
        stance = np.array([(code >> i) & 1 == 1 for i in range(4)])
        feet, swing_feet, swing_vel, swing_acc = rng.standard_normal((4, 4, 3))
        out = np.full((3, 4, 3), np.nan)
        _select_rows(stance, feet, swing_feet, swing_vel, swing_acc, *out)
        assert np.array_equal(out[0], np.where(stance[:, None], feet, swing_feet))
        assert np.array_equal(out[1], np.where(stance[:, None], 0.0, swing_vel))
        assert np.array_equal(out[2], np.where(stance[:, None], 0.0, swing_acc))
