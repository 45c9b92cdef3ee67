"""Hand targets → arm joints (pink + DAQP) against forward kinematics, on every arm robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from conftest import ARM_ROBOTS
from quadarm.control.hand_ik import HandIK
from quadarm.errors import ConfigError
from quadarm.robots.registry import load_robot


def _targets(ik: HandIK, n: int, seed: int) -> list[tuple[pin.SE3, np.ndarray]]:
    """Reachable, well-conditioned targets: FK of random poses within the limits (pulled 10 %
    inside) whose Jacobian's smallest singular value is at least twice the singular threshold
    (near a singularity the damped IK converges slowly; that case is reported, tested below)."""
    rng = np.random.default_rng(seed)
    mid, half = (ik.lower + ik.upper) / 2, 0.45 * (ik.upper - ik.lower)
    half = np.minimum(half, 1.0)  # ±2π continuous joints: stay within a turn of the middle
    out: list[tuple[pin.SE3, np.ndarray]] = []
    while len(out) < n:
        q = mid + half * rng.uniform(-1, 1, ik.n)
        if ik.sigma_min(q) >= 2 * ik.config.sigma_singular:
            out.append((ik.forward(q), q))
    return out


@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_reachable_targets_are_reached_within_the_limits(name: str) -> None:
    ik = HandIK(load_robot(name))
    reached = 0
    targets = _targets(ik, 10, seed=1)
    for target, _ in targets:
        res = ik.solve(target, ik.q_home)
        assert np.all(res.q >= ik.lower - 1e-9) and np.all(res.q <= ik.upper + 1e-9)
        T = ik.forward(res.q)  # independent check: forward kinematics of the answer
        err = float(np.linalg.norm(T.translation - target.translation))
        assert err == pytest.approx(res.position_error_m, abs=1e-9)
        if res.reachable:
            assert err < 1e-4
            reached += 1
    assert reached == len(targets), f"{name}: {reached}/{len(targets)} targets reached"


def test_a_target_out_of_reach_is_reported_not_crashed_through() -> None:
    ik = HandIK(load_robot("hyq-hyarm"))
    home = ik.forward(ik.q_home)
    far = pin.SE3(home.rotation, home.translation + np.array([3.0, 0.0, 0.0]))
    res = ik.solve(far, ik.q_home, max_iterations=100)
    assert not res.reachable and res.position_error_m > 1.0
    assert np.all(res.q >= ik.lower - 1e-9) and np.all(res.q <= ik.upper + 1e-9)


def test_world_targets_go_through_the_base_pose() -> None:
    ik = HandIK(load_robot("b1-z1"))
    R = pin.utils.rpyToMatrix(0.0, 0.0, 0.7)
    p = np.array([1.0, -2.0, 0.5])
    target_B = ik.forward(ik.q_home)
    target_W = pin.SE3(R, p) * target_B
    back = HandIK.target_in_trunk(target_W, p, R)
    assert np.allclose(back.homogeneous, target_B.homogeneous, atol=1e-12)


def test_a_robot_without_an_arm_is_refused() -> None:
    with pytest.raises(ConfigError, match="no arm"):
        HandIK(load_robot("go2"))


def test_a_singular_pose_is_reported() -> None:
    ik = HandIK(load_robot("hyq-hyarm"))
    q = ik.q_home.copy()
    q[4] = 0.0  # the HyArm's wrist roll at 0: the wrist is singular (docs/arm-controller.md)
    res = ik.solve(ik.forward(q), q)
    assert res.singular and res.sigma_min < ik.config.sigma_singular


@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_direct_daqp_gives_solve_iks_bits(name: str) -> None:
    """The QP handed to DAQP directly against pink.solve_ik through qpsolvers: the same steps to
    the bit, tick by tick, while the hand tracks moving targets (limits active near the ends);
    and the same solve results from the iterative IK."""
    fast, ref = HandIK(load_robot(name)), HandIK(load_robot(name))
    ref.direct_qp = False
    rng = np.random.default_rng(4)
    targets = _targets(fast, 3, seed=2)
    q_f = q_r = fast.q_home.copy()
    for target, _ in targets:
        for _ in range(150):
            jitter = pin.SE3(np.eye(3), rng.normal(0.0, 0.01, 3))
            goal = target * jitter
            q_f, v_f = fast.step(goal, q_f, 0.001)
            q_r, v_r = ref.step(goal, q_r, 0.001)
            assert q_f.tobytes() == q_r.tobytes() and v_f.tobytes() == v_r.tobytes()
    edge = np.where(rng.random(fast.n) < 0.5, fast.lower, fast.upper)  # at the limits
    a, b = fast.step(targets[0][0], edge, 0.001), ref.step(targets[0][0], edge, 0.001)
    assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()
    for target, _ in targets:
        ra, rb = fast.solve(target, fast.q_home), ref.solve(target, ref.q_home)
        assert ra.q.tobytes() == rb.q.tobytes() and ra.iterations == rb.iterations
