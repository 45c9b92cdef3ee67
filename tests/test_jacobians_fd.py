"""Jacobians against finite differences on the configuration manifold (pin.integrate)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from conftest import fresh_model, random_joints, random_quat_xyzw

H = 1e-7


def _fd_jacobian(robot, q, fn) -> np.ndarray:
    cols = []
    for i in range(robot.nv):
        e = np.zeros(robot.nv)
        e[i] = H
        plus = fn(pin.integrate(robot.model, q, e))
        minus = fn(pin.integrate(robot.model, q, -e))
        cols.append((plus - minus) / (2 * H))
    return np.column_stack(cols)


def test_foot_and_ee_jacobians() -> None:
    robot = fresh_model()
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = robot.q_from(random_joints(robot, rng), rng.normal(size=3), random_quat_xyzw(rng))
        Jc = robot.foot_jacobians(q)
        fd = _fd_jacobian(robot, q, lambda qq: robot.foot_positions(qq).ravel())
        assert np.allclose(Jc, fd, atol=1e-6)
        J = robot.ee_jacobian(q)
        fd_lin = _fd_jacobian(robot, q, lambda qq: robot.ee_pose(qq).translation)
        assert np.allclose(J[:3], fd_lin, atol=1e-6)
        R0 = robot.ee_pose(q).rotation

        def rot(qq, R0=R0):
            return pin.log3(robot.ee_pose(qq).rotation @ R0.T)  # world-frame rotation vector

        assert np.allclose(J[3:], _fd_jacobian(robot, q, rot), atol=1e-6)


def test_com_jacobian_matches_fd() -> None:
    robot = fresh_model()
    rng = np.random.default_rng(8)
    q = robot.q_from(random_joints(robot, rng), rng.normal(size=3), random_quat_xyzw(rng))
    Jcom = pin.jacobianCenterOfMass(robot.model, robot.data, q)
    fd = _fd_jacobian(robot, q, lambda qq: robot.com(qq)[0])
    assert np.allclose(Jcom, fd, atol=1e-6)
