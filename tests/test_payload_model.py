"""The payload estimator's model, the trunk and the arm without the legs
(quadarm.model.arm_on_trunk), against the whole robot's: the arm's torques at zero
acceleration and the end effector's Jacobian at the arm's columns, bit for bit, on random
states of every registered robot, through Pinocchio's bindings and through the compiled
kernel the estimator calls."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from conftest import ROBOTS
from quadarm.model import native
from quadarm.model.arm_on_trunk import ArmOnTrunk, urdf_without_legs
from quadarm.model.robot_model import RobotModel
from quadarm.robots.registry import load_robot

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _states(whole: RobotModel, arm: ArmOnTrunk, n: int, seed: int):  # type: ignore[no-untyped-def]
    """``n`` random states as both models' ``(q, v)``: a free trunk pose and velocity, every
    joint's angle and rate (the legs' read by the whole robot alone)."""
    rng = np.random.default_rng(seed)
    m = whole.model
    aq, av = whole.q_idx[whole.arm_slice], whole.v_idx[whole.arm_slice]
    for _ in range(n):
        q = pin.neutral(m)
        q[:3] = rng.normal(0.0, 1.0, 3)
        quat = rng.normal(0.0, 1.0, 4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(-1.0, 1.0, m.nq - 7)
        v = rng.normal(0.0, 1.0, m.nv)
        qa = pin.neutral(arm.model)
        qa[:7] = q[:7]
        qa[arm.q_idx] = q[aq]
        va = np.zeros(arm.nv)
        va[:6] = v[:6]
        va[arm.v_idx] = v[av]
        yield q, v, qa, va


@pytest.mark.parametrize("robot", ROBOTS)
def test_arm_torques_and_jacobian_are_the_whole_robots_bits(robot: str) -> None:
    desc = load_robot(robot)
    whole, arm = RobotModel(desc), ArmOnTrunk(desc)
    assert arm.nv == 6 + desc.n_arm  # the free trunk and the arm's joints alone
    urdf = urdf_without_legs(desc)
    for leg in desc.legs:
        for j in desc.leg_joints[leg]:
            assert not arm.model.existJointName(j) and f'"{j}"' not in urdf
    av = whole.v_idx[whole.arm_slice]
    m, d, ma, da = whole.model, whole.data, arm.model, arm.data
    for q, v, qa, va in _states(whole, arm, 200, seed=len(robot)):
        t_whole = pin.rnea(m, d, q, v, np.zeros(m.nv))[av]
        t_arm = pin.rnea(ma, da, qa, va, np.zeros(ma.nv))[arm.v_idx]
        assert t_whole.tobytes() == t_arm.tobytes()
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        J_whole = pin.getFrameJacobian(m, d, whole.ee_frame_id, LWA)[:, av]
        pin.computeJointJacobians(ma, da, qa)
        pin.updateFramePlacements(ma, da)
        J_arm = pin.getFrameJacobian(ma, da, arm.ee_frame_id, LWA)[:, arm.v_idx]
        assert J_whole.tobytes() == J_arm.tobytes()


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_compiled_kernel_gives_the_same_bits_on_both_models(robot: str) -> None:
    if not native.available():
        pytest.skip(native.STATUS)
    desc = load_robot(robot)
    whole, arm = RobotModel(desc), ArmOnTrunk(desc)
    av = whole.v_idx[whole.arm_slice]
    k_whole = native.payload_kernel(whole.model, whole.data, whole.ee_frame_id, av)
    k_arm = native.payload_kernel(arm.model, arm.data, arm.ee_frame_id, arm.v_idx)
    assert k_whole is not None and k_arm is not None
    n = len(av)
    for q, v, qa, va in _states(whole, arm, 50, seed=1):
        out = [(np.empty(n), np.empty((6, n))) for _ in range(2)]
        k_whole.run(q, v, *out[0])
        k_arm.run(qa, va, *out[1])
        assert out[0][0].tobytes() == out[1][0].tobytes()
        assert out[0][1].tobytes() == out[1][1].tobytes()
