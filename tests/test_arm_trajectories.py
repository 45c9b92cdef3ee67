"""Fitting the experiments' arm sinusoids to a joint's range and speed limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import ARM_ROBOTS, desc
from quadarm.experiments.arm_tracking import DEFAULT_MOTIONS
from quadarm.planning.arm_trajectories import (
    FIT_MARGIN_RAD,
    FIT_SPEED_FRACTION,
    Approach,
    ArmTrajectory,
    JointSine,
    fit_sine,
    fit_sines,
)

#: The paper's motions: A (SAA 0.5 rad at 0.5–0.7 Hz), B, D (SAA 0.5 rad at 0.5 Hz).
PAPER = (
    *(JointSine(0, 0.5, f, 1.0) for f in (0.5, 0.6, 0.7)),
    *(JointSine(j, a, f, 1.0) for j, a, f in DEFAULT_MOTIONS),
)


def test_hyarm_motions_are_unchanged() -> None:
    """Every paper motion fits the HyArm: the fitted sinusoids are the same objects."""
    d = desc()
    assert all(a is b for a, b in zip(fit_sines(PAPER, d), PAPER, strict=True))


def test_a_swing_past_the_limit_turns_or_shrinks() -> None:
    s = JointSine(0, 0.5, 0.1, 0.0)
    turned = fit_sine(s, q0=0.9, lower=-1.0, upper=1.0, v_max=100.0)  # no room above
    assert turned.amplitude == -0.5
    shrunk = fit_sine(s, q0=0.0, lower=-0.3, upper=0.3, v_max=100.0)  # room 0.28 each side
    assert shrunk.amplitude == pytest.approx((0.3 - FIT_MARGIN_RAD) / 2)


def test_speed_limit_bounds_the_amplitude() -> None:
    s = JointSine(0, 0.5, 0.7, 0.0)
    fitted = fit_sine(s, q0=0.0, lower=-3.0, upper=3.0, v_max=0.628)  # a Jaco² joint
    peak = 2 * math.pi * fitted.freq_hz * abs(fitted.amplitude)
    assert peak == pytest.approx(FIT_SPEED_FRACTION * 0.628)


@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_fitted_motions_stay_in_range_and_below_the_speed_limit(name: str) -> None:
    d = desc(None, name) if name != "hyq-hyarm" else desc()
    for s in fit_sines(PAPER, d):
        j = d.arm_joints[s.joint]
        q0, lim = d.home[j], d.limits[j]
        lo, hi = sorted((q0, q0 + 2 * s.amplitude))
        assert lo >= lim.lower + FIT_MARGIN_RAD - 1e-12 and hi <= lim.upper - FIT_MARGIN_RAD + 1e-12
        assert (
            2 * math.pi * s.freq_hz * abs(s.amplitude) <= FIT_SPEED_FRACTION * lim.velocity + 1e-12
        )


def test_approach_is_a_quintic_at_rest_at_both_ends() -> None:
    """The move from the start pose: position against the closed-form quintic, velocity and
    acceleration against central differences of the position, rest at both ends, then the hold
    pose with the sinusoid on top unchanged."""
    import numpy as np

    from quadarm.planning.arm_trajectories import Approach, ArmTrajectory

    start = np.array([-1.55, -0.5, 0.0, 1.5, 1.0, 0.6])
    hold = start + np.array([0.97, 0.1, 0.0, -0.2, 0.0, 0.0])
    sine = JointSine(0, 0.5, 0.7, 1.0)
    traj = ArmTrajectory(hold, (sine,), Approach(tuple(start), 1.0))
    plain = ArmTrajectory(hold, (sine,))
    for t in (0.0, 1.0):
        q, qd, qdd = traj(t)
        assert np.allclose(q, start if t == 0.0 else hold) and np.allclose(qd, 0.0)
        assert np.allclose(qdd[1:], 0.0)
    h = 1e-5
    for t in (0.13, 0.5, 0.77):
        tau = t / 1.0
        q, qd, qdd = traj(t)
        assert np.allclose(q, start + (10 * tau**3 - 15 * tau**4 + 6 * tau**5) * (hold - start))
        assert np.allclose(qd, (traj(t + h)[0] - traj(t - h)[0]) / (2 * h), atol=1e-7)
        assert np.allclose(qdd, (traj(t + h)[1] - traj(t - h)[1]) / (2 * h), atol=1e-5)
    for t in (1.0, 1.3, 4.2):
        assert all(np.allclose(a, b) for a, b in zip(traj(t), plain(t), strict=True))


def test_approach_refuses_a_sinusoid_that_starts_during_it() -> None:
    import numpy as np

    from quadarm.errors import ConfigError
    from quadarm.planning.arm_trajectories import Approach, ArmTrajectory

    with pytest.raises(ConfigError, match="approach"):
        ArmTrajectory(np.zeros(2), (JointSine(0, 0.1, 1.0, 0.5),), Approach((0.1, 0.0), 1.0))


def test_sinusoids_through_math_give_numpys_bits() -> None:
    """ArmTrajectory's cos and sin (math's, libm) against NumPy's scalar calls, the expression it
    replaced, over a minute of every paper joint motion at 1 kHz and random phases."""
    rng = np.random.default_rng(0)
    for wt in np.concatenate([rng.uniform(0.0, 500.0, 200_000), np.arange(0.0, 265.0, 0.0044)]):
        assert math.cos(wt) == float(np.cos(wt)) and math.sin(wt) == float(np.sin(wt))
    sine = JointSine(joint=1, amplitude=0.3, freq_hz=0.6, t0=1.0)
    traj = ArmTrajectory(np.zeros(6), (sine,))
    for t in np.arange(0.0, 60.0, 0.001):
        q, qd, qdd = traj(float(t))
        if t < 1.0:
            continue
        wt = 2 * np.pi * 0.6 * (t - 1.0)
        c = float(np.cos(wt))
        assert q[1] == 0.3 * (1 - c) and qd[1] == 0.3 * (2 * np.pi * 0.6) * float(np.sin(wt))
        assert qdd[1] == 0.3 * (2 * np.pi * 0.6) * (2 * np.pi * 0.6) * c


def test_the_compiled_path_gives_the_python_paths_bits() -> None:
    """ArmTrajectory after its approach as one compiled call against its Python path: every
    paper motion at once (two sinusoids on one joint, starts at 1 s), an approach of 0.8 s
    (the Python path's, both ways), over 20 s at 1 kHz and at odd times."""
    approach = Approach(tuple(np.linspace(-0.3, 0.3, 6)), 0.8)
    hold = np.array([-1.2, 0.4, -0.9, 0.1, 0.2, -0.3])
    trajs = [ArmTrajectory(hold, PAPER, approach) for _ in range(2)]
    trajs[1].compiled = False
    times = np.concatenate(
        [np.arange(0.0, 20.0, 0.001), np.random.default_rng(1).uniform(0, 40, 999)]
    )
    for t in times:
        for a, b in zip(trajs[0](float(t)), trajs[1](float(t)), strict=True):
            np.testing.assert_array_equal(a, b)
    assert len({s.joint for s in PAPER}) < len(PAPER)  # a joint with two sinusoids
