"""Pinocchio's ``q`` and ``v`` of a free-flyer model from one tick's measurement, compiled.

:meth:`RobotModel.q_from <quadarm.model.robot_model.RobotModel.q_from>` and
:meth:`~quadarm.model.robot_model.RobotModel.v_from` with the trunk's world velocity turned
into the trunk frame (``Rᵀ v_W``), in one call: the same values (the product is ``np.dot``,
which reaches the BLAS routine NumPy's ``matmul`` calls; tests/test_state_vectors.py checks the
bits). Two consumers read them each tick: the payload estimator's model and the controller's.
"""

from __future__ import annotations

import numba as nb

from quadarm import scratch


@nb.njit(cache=True)
def assemble_qv(q_neutral, q_idx, v_idx, joints, p_W, quat_xyzw, qd, R, v_W, w_B, q, v):  # type: ignore[no-untyped-def]
    """``q = q_from(joints, p_W, quat_xyzw)`` and ``v = v_from(qd, Rᵀ v_W, w_B)`` into ``q``
    (nq,) and ``v`` (nv,)."""
    q[:] = q_neutral
    q[:3] = p_W
    q[3:7] = quat_xyzw
    for i in range(q_idx.shape[0]):
        q[q_idx[i]] = joints[i]
    v[:] = 0.0
    scratch.dot_into(R.T, v_W, v[:3])
    v[3:6] = w_B
    for i in range(v_idx.shape[0]):
        v[v_idx[i]] = qd[i]


__all__ = ["assemble_qv"]
