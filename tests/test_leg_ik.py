"""The leg IK: its compiled Newton steps against the Pinocchio path (the reference) on every
registered robot, and both against the feet they were asked for."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROBOTS, desc
from quadarm.control.leg_ik import LegIK


def _home_legs(ik: LegIK, robot: str) -> np.ndarray:
    d = desc(None, robot)
    return np.array([[d.home.get(j, 0.0) for j in d.leg_joints[leg]] for leg in d.legs])


@pytest.mark.parametrize("robot", ROBOTS)
def test_compiled_steps_match_pinocchio(robot: str) -> None:
    d = desc(None, robot)
    fast, ref = LegIK(d), LegIK(d, compiled=False)
    assert fast.chain is not None, f"{robot}: legs not taken by the compiled path"
    assert ref.chain is None
    rng = np.random.default_rng(3)
    home = _home_legs(ref, robot)
    span = ref.upper - ref.lower
    for _ in range(20):
        q = np.clip(home + rng.uniform(-0.15, 0.15, home.shape) * span, ref.lower, ref.upper)
        feet = ref.foot_positions_B(q)
        np.testing.assert_allclose(fast.foot_positions_B(q), feet, atol=1e-12)
        target = feet + rng.normal(scale=0.01, size=feet.shape)
        for n in (1, 3):
            a, ea = fast.solve(target, q, iterations=n)
            b, eb = ref.solve(target, q, iterations=n)
            np.testing.assert_allclose(a, b, atol=1e-9)
            assert ea == pytest.approx(eb, abs=1e-12)
        np.testing.assert_allclose(fast._J, ref._J, atol=1e-12)  # the last step's Jacobians
        v = rng.normal(size=feet.shape)  # a leg near its singularity amplifies the last bits
        np.testing.assert_allclose(fast.joint_rates(v), ref.joint_rates(v), rtol=1e-6)
        # the feet in the world: the compiled call against NumPy's p + feet_B Rᵀ on the same
        # chain (1e-13), and the Pinocchio path's
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R, p = Q * np.sign(np.linalg.det(Q)), rng.normal(size=3)
        want = p + fast.foot_positions_B(q) @ R.T
        np.testing.assert_allclose(fast.foot_positions_W(q, R, p), want, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(ref.foot_positions_W(q, R, p), want, atol=1e-12)


def test_steps_reach_the_target_and_respect_the_limits() -> None:
    """Ten steps from home to feet 2 cm away: within 1e-9 m; a target out of reach ends with
    every angle inside its limits."""
    d = desc(None, "hyq-hyarm")
    ik = LegIK(d)
    home = _home_legs(ik, "hyq-hyarm")
    target = ik.foot_positions_B(home) + np.array([0.02, -0.01, 0.015])
    sol, _ = ik.solve(target, home, iterations=10)
    np.testing.assert_allclose(ik.foot_positions_B(sol), target, atol=1e-9)
    far, err = ik.solve(target + np.array([0.0, 0.0, -5.0]), home, iterations=10)
    assert err > 1.0
    assert np.all(far >= ik.lower) and np.all(far <= ik.upper)
    _, none = ik.solve(target, home, iterations=0)
    assert none == np.inf
