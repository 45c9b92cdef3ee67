"""World-aligned frame Jacobians from the joint Jacobians Pinocchio already computed.

``pin.getFrameJacobian(model, data, frame, LOCAL_WORLD_ALIGNED)`` takes the columns of
``data.J`` (each joint's motion in the world frame, at the world origin) that support the
frame's parent joint and moves their linear part to the frame's origin ``p``:
``J_lin ← J_lin − p × J_ang``; the other columns are zero. :func:`frame_jacobians` does the
same arithmetic for several frames in one compiled call (the cross product's products and
differences in Eigen's order, no fused multiply-add), reading ``data.J`` as a view, where the
Python path makes one Pinocchio call, a 6 × nv array and a copy per frame. The same bits as
Pinocchio's (tests/test_frame_jacobian.py, every registered robot).
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pinocchio as pin


def support_columns(model: pin.Model, frame_ids: list[int]) -> np.ndarray:
    """Per frame, the velocity columns of the joints supporting its parent joint (the
    columns its Jacobian can be non-zero in), padded with −1: (n_frames, max) int."""
    cols = []
    for fid in frame_ids:
        joint = model.frames[fid].parentJoint
        c = [
            model.joints[j].idx_v + i
            for j in model.supports[joint]
            if j > 0
            for i in range(model.joints[j].nv)
        ]
        cols.append(sorted(c))
    out = np.full((len(cols), max((len(c) for c in cols), default=0)), -1, dtype=np.intp)
    for k, c in enumerate(cols):
        out[k, : len(c)] = c
    return out


@nb.njit(cache=True)
def frame_jacobians(J: np.ndarray, p: np.ndarray, cols: np.ndarray, rows: int, out: np.ndarray):
    """The first ``rows`` (3: linear; 6: linear and angular) rows of each frame's
    world-aligned Jacobian, stacked into ``out`` (rows · n_frames, nv), from the joint
    Jacobians ``J`` (6, nv, Pinocchio's ``data.J``), the frames' origins ``p`` (n_frames, 3)
    and their support columns ``cols`` (:func:`support_columns`)."""
    out[:] = 0.0
    for k in range(p.shape[0]):
        px, py, pz = p[k, 0], p[k, 1], p[k, 2]
        r = rows * k
        for n in range(cols.shape[1]):
            c = cols[k, n]
            if c < 0:
                break
            wx, wy, wz = J[3, c], J[4, c], J[5, c]
            out[r, c] = J[0, c] - (py * wz - pz * wy)
            out[r + 1, c] = J[1, c] - (pz * wx - px * wz)
            out[r + 2, c] = J[2, c] - (px * wy - py * wx)
            if rows == 6:
                out[r + 3, c] = wx
                out[r + 4, c] = wy
                out[r + 5, c] = wz
