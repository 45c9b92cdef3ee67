"""The floating-base decomposition of eqs. (8)–(13)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from conftest import fresh_model, random_joints, random_quat_xyzw


def test_schur_complement_definition() -> None:
    robot = fresh_model()
    rng = np.random.default_rng(4)
    for _ in range(10):
        q = robot.q_from(random_joints(robot, rng), rng.normal(size=3), random_quat_xyzw(rng))
        v = rng.normal(size=robot.nv)
        fb = robot.floating_base_dynamics(q, v)
        M_full = robot.crba(q)
        h_full = robot.bias(q, v)
        j = robot.v_idx
        assert np.allclose(fb.I0c, M_full[:6, :6])
        assert np.allclose(fb.F, M_full[:6][:, j])
        expected = (
            M_full[np.ix_(j, j)]
            - M_full[j][:, :6] @ np.linalg.inv(M_full[:6, :6]) @ M_full[:6][:, j]
        )
        assert np.allclose(fb.M_fl, expected, rtol=1e-10, atol=1e-10)
        expected_h = h_full[j] - M_full[j][:, :6] @ np.linalg.solve(M_full[:6, :6], h_full[:6])
        assert np.allclose(fb.h_fl, expected_h, rtol=1e-10, atol=1e-9)
        # partitions of eq. (11)
        n = robot.n_legs
        assert np.allclose(fb.M21, fb.M_fl[n:, :n]) and np.allclose(fb.M22, fb.M_fl[n:, n:])
        assert np.allclose(fb.M12, fb.M21.T)
        assert fb.M22.shape == (6, 6) and fb.M11.shape == (12, 12)
        # the base-free dynamics are "lighter": M − M_fl is positive semi-definite
        assert np.linalg.eigvalsh(fb.M - fb.M_fl).min() > -1e-9
        # eq. (10) is consistent with the full dynamics: for a joint acceleration, the base
        # acceleration of the free system and the full equation give the same joint torques
        qdd = rng.normal(size=robot.n_joints)
        a0 = -np.linalg.solve(fb.I0c, fb.h0c + fb.F @ qdd)
        a = np.zeros(robot.nv)
        a[:6] = a0
        a[j] = qdd
        tau_full = robot.rnea(q, v, a)
        assert np.allclose(tau_full[:6], 0.0, atol=1e-8)
        assert np.allclose(tau_full[j], fb.M_fl @ qdd + fb.h_fl, rtol=1e-9, atol=1e-8)


def test_joint_block_is_the_fixed_base_mass_matrix() -> None:
    floating = fresh_model()
    fixed = fresh_model(free_flyer=False)
    rng = np.random.default_rng(5)
    for _ in range(5):
        joints = random_joints(floating, rng)
        q = floating.q_from(joints, rng.normal(size=3), random_quat_xyzw(rng))
        fb = floating.floating_base_dynamics(q, np.zeros(floating.nv))
        M_fixed = fixed.crba(fixed.q_from(joints))[np.ix_(fixed.v_idx, fixed.v_idx)]
        assert np.allclose(fb.M, M_fixed, rtol=1e-12, atol=1e-12)


def test_base_fixed_limit_reduces_to_fixed_base() -> None:
    """With an (almost) immovable base, M_fl → M of the legs and arm."""
    floating = fresh_model()
    fixed = fresh_model(free_flyer=False)
    trunk = floating.model.frames[floating.trunk_frame_id].parentJoint
    inertia = floating.model.inertias[trunk]
    floating.model.inertias[trunk] = pin.Inertia(
        inertia.mass * 1e9, inertia.lever, inertia.inertia * 1e9
    )
    rng = np.random.default_rng(6)
    joints = random_joints(floating, rng)
    q = floating.q_from(joints)
    fb = floating.floating_base_dynamics(q, np.zeros(floating.nv))
    M_fixed = fixed.crba(fixed.q_from(joints))[np.ix_(fixed.v_idx, fixed.v_idx)]
    assert np.allclose(fb.M_fl, M_fixed, rtol=1e-6, atol=1e-7)
    # the unmodified robot is far from that limit (the base does move)
    fb_real = fresh_model().floating_base_dynamics(q, np.zeros(floating.nv))
    assert np.abs(fb_real.M_fl - M_fixed).max() > 1e-2
