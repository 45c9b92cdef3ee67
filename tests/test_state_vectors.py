"""RobotModel.qv_from against q_from and v_from (with ``Rᵀ v_W`` by NumPy's matmul), to the bit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from quadarm.interfaces import Measurement
from quadarm.model.robot_model import RobotModel
from quadarm.robots.registry import load_robot


def _measurement(rng: np.random.Generator, n: int) -> Measurement:
    quat = rng.standard_normal(4)
    quat /= np.linalg.norm(quat)
    R = pin.Quaternion(quat[3], *quat[:3]).toRotationMatrix()  # (w, x, y, z)
    return Measurement(
        t=0.0, q=rng.uniform(-2, 2, n), qd=rng.standard_normal(n), tau=np.zeros(n),
        p_base_W=rng.uniform(-3, 3, 3), quat_base_xyzw=quat, R_base_to_world=np.array(R),
        v_base_W=rng.standard_normal(3), w_base_B=rng.standard_normal(3),
    )  # fmt: skip


@pytest.mark.parametrize("name", ["hyq-hyarm", "b1-z1", "anymal-kinova"])
def test_qv_from_is_q_from_and_v_from(name: str) -> None:
    r = RobotModel(load_robot(name))
    rng = np.random.default_rng(3)
    for _ in range(200):
        meas = _measurement(rng, r.n_joints)
        q, v = r.qv_from(meas)
        R = meas.R_base_to_world
        q_ref = r.q_from(meas.q, meas.p_base_W, meas.quat_base_xyzw)
        v_ref = r.v_from(meas.qd, R.T @ meas.v_base_W, meas.w_base_B)
        assert q.shape == (r.nq,) and v.shape == (r.nv,)
        assert np.array_equal(q, q_ref)
        assert np.array_equal(v, v_ref)


def test_qv_from_fixed_base() -> None:
    r = RobotModel(load_robot("hyq-hyarm"), free_flyer=False)
    meas = _measurement(np.random.default_rng(4), r.n_joints)
    q, v = r.qv_from(meas)
    assert np.array_equal(q, r.q_from(meas.q))
    assert np.array_equal(v, r.v_from(meas.qd))
