"""Rotation helpers on SO(3): hat/vee, exponential and logarithm maps, orientation error.

All functions accept a single element (``(3,)`` vector or ``(3, 3)`` matrix) or a batch with
leading dimensions (``(..., 3)`` / ``(..., 3, 3)``) and are vectorised over the batch.

Conventions: a rotation vector ``w = θ·u`` [rad] encodes a rotation by ``θ ∈ [0, π]`` about the
unit axis ``u``; ``R = exp_map(w)`` maps coordinates in the rotated frame to the fixed frame
(e.g. ``R_base_to_world``). ``log_map`` returns ``θ ≤ π``; at exactly ``θ = π`` both ``±π·u``
describe the same rotation and either one may be returned.

The paper's orientation error ``e(R_b^d R_b^T)`` (eq. 4) is :func:`orientation_error`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["cross3", "cross_rows", "exp_map", "log_map", "orientation_error", "skew", "vee"]

FloatArray = NDArray[np.float64]

# Below this angle [rad] the Rodrigues coefficients use their Taylor series (exp_map).
_EXP_SERIES_ANGLE = 1e-4
# Below this norm of the quaternion's vector part, log_map uses the series of atan2(s, w)/s.
_LOG_SERIES_NORM = 1e-8


def cross3(a: np.ndarray, b: np.ndarray) -> FloatArray:
    """``a × b`` of two 3-vectors (float arrays): the bits of ``np.cross(a, b)``, whose three
    components are these products and differences (NumPy computes ``a1 b2 − a2 b1`` with a
    multiply, then a subtract), at a twentieth of its cost (≈ 1.4 against 30 µs here)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


def cross_rows(a: np.ndarray, b: np.ndarray) -> FloatArray:
    """Row-wise ``a × b`` of (n, 3) arrays (either may be one (3,) row, broadcast): the bits of
    ``np.cross(a, b)``, element-wise on the columns."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def skew(v: ArrayLike) -> FloatArray:
    """Return the cross-product matrix ``[v×]`` with ``[v×] u = v × u``.

    Args:
        v: Vector(s), shape ``(..., 3)`` [any unit].

    Returns:
        Skew-symmetric matrix(es), shape ``(..., 3, 3)``, same unit as ``v``.
    """
    v = np.asarray(v, dtype=np.float64)
    if v.shape[-1:] != (3,):
        raise ValueError(f"skew: expected shape (..., 3), got {v.shape}")
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1] = -z
    out[..., 0, 2] = y
    out[..., 1, 0] = z
    out[..., 1, 2] = -x
    out[..., 2, 0] = -y
    out[..., 2, 1] = x
    return out


def vee(S: ArrayLike) -> FloatArray:
    """Inverse of :func:`skew`: the vector of the skew-symmetric part of ``S``, shape (..., 3)."""
    S = np.asarray(S, dtype=np.float64)
    return 0.5 * np.stack(
        (S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0], S[..., 1, 0] - S[..., 0, 1]),
        axis=-1,
    )


def exp_map(w: ArrayLike) -> FloatArray:
    """Rotation matrix of the rotation vector ``w`` (Rodrigues' formula).

    ``R = I + (sin θ/θ) [w×] + ((1 − cos θ)/θ²) [w×]²`` with ``θ = ‖w‖``; the coefficients use
    their Taylor series for ``θ < 1e-4`` so the result is accurate down to ``θ = 0``.

    Args:
        w: Rotation vector(s) ``θ·u``, shape ``(..., 3)`` [rad].

    Returns:
        Rotation matrix(es), shape ``(..., 3, 3)``.
    """
    w = np.asarray(w, dtype=np.float64)
    if w.shape == (3,):
        return _exp_map_single(float(w[0]), float(w[1]), float(w[2]))
    K = skew(w)
    theta2 = np.einsum("...i,...i->...", w, w)
    theta = np.sqrt(theta2)
    small = theta < _EXP_SERIES_ANGLE
    theta_safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta2 / 6.0, np.sin(theta_safe) / theta_safe)
    b = np.where(small, 0.5 - theta2 / 24.0, (1.0 - np.cos(theta_safe)) / theta_safe**2)
    R: FloatArray = np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)
    return R


def log_map(R: ArrayLike) -> FloatArray:
    """Rotation vector ``θ·u`` [rad] of the rotation matrix ``R``, with ``θ ∈ [0, π]``.

    Stable over the whole range: the unit quaternion is extracted with Shepperd's method (the
    column of ``4 q qᵀ`` with the largest diagonal entry, which is always ≥ 1), so neither
    ``θ → 0`` nor ``θ → π`` divides by a small number; then ``θ = 2·atan2(‖q_v‖, q_w)`` with
    ``q_w ≥ 0``. A slightly non-orthonormal ``R`` is tolerated (the quaternion is normalised).

    Args:
        R: Rotation matrix(es), shape ``(..., 3, 3)``.

    Returns:
        Rotation vector(s), shape ``(..., 3)`` [rad].
    """
    R = np.asarray(R, dtype=np.float64)
    if R.shape[-2:] != (3, 3):
        raise ValueError(f"log_map: expected shape (..., 3, 3), got {R.shape}")
    if R.ndim == 2:
        return _log_map_single(R)
    r00, r11, r22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    d21 = R[..., 2, 1] - R[..., 1, 2]
    d02 = R[..., 0, 2] - R[..., 2, 0]
    d10 = R[..., 1, 0] - R[..., 0, 1]
    s01 = R[..., 0, 1] + R[..., 1, 0]
    s02 = R[..., 0, 2] + R[..., 2, 0]
    s12 = R[..., 1, 2] + R[..., 2, 1]
    # M = 4 q qᵀ with q = (w, x, y, z), written linearly in the entries of R.
    M = np.stack(
        (
            np.stack((1.0 + r00 + r11 + r22, d21, d02, d10), axis=-1),
            np.stack((d21, 1.0 + r00 - r11 - r22, s01, s02), axis=-1),
            np.stack((d02, s01, 1.0 - r00 + r11 - r22, s12), axis=-1),
            np.stack((d10, s02, s12, 1.0 - r00 - r11 + r22), axis=-1),
        ),
        axis=-2,
    )
    k = np.argmax(np.diagonal(M, axis1=-2, axis2=-1), axis=-1)
    col = np.take_along_axis(M, k[..., None, None], axis=-1)[..., 0]  # ∝ ±q, norm ≥ 1
    q = col / np.linalg.norm(col, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0.0, -q, q)  # q_w ≥ 0  ⇒  θ ∈ [0, π]
    qw = q[..., 0]
    qv = q[..., 1:]
    s = np.linalg.norm(qv, axis=-1)
    small = s < _LOG_SERIES_NORM
    s_safe = np.where(small, 1.0, s)
    # θ/s = 2 atan2(s, w)/s; for s → 0 (then w → 1): 2/w · (1 − s²/(3 w²)).
    factor = np.where(
        small,
        2.0 / np.maximum(qw, 0.5) * (1.0 - s**2 / (3.0 * np.maximum(qw, 0.5) ** 2)),
        2.0 * np.arctan2(s_safe, qw) / s_safe,
    )
    out: FloatArray = factor[..., None] * qv
    return out


def orientation_error(R_des: ArrayLike, R: ArrayLike) -> FloatArray:
    """Orientation error ``e(R_des Rᵀ) = log_map(R_des @ Rᵀ)`` [rad] of the paper's eq. (4).

    With ``R`` and ``R_des`` the actual and desired ``R_base_to_world``, the result is the
    rotation vector, expressed in the world frame, that rotates the actual base orientation onto
    the desired one (``R_des = exp_map(e) @ R``).

    Args:
        R_des: Desired rotation matrix(es), shape ``(..., 3, 3)``.
        R: Actual rotation matrix(es), shape ``(..., 3, 3)``.

    Returns:
        Rotation vector(s), shape ``(..., 3)`` [rad], world frame.
    """
    R_des = np.asarray(R_des, dtype=np.float64)
    R = np.asarray(R, dtype=np.float64)
    return log_map(R_des @ np.swapaxes(R, -1, -2))


# --- Single-element fast paths (plain float arithmetic: ~10x faster than the batched numpy code
# for one 3x3 matrix, which matters in the 1 kHz control loop). Same formulas as above.


def _exp_map_single(x: float, y: float, z: float) -> FloatArray:
    theta2 = x * x + y * y + z * z
    if theta2 < _EXP_SERIES_ANGLE**2:
        a = 1.0 - theta2 / 6.0
        b = 0.5 - theta2 / 24.0
    else:
        theta = math.sqrt(theta2)
        a = math.sin(theta) / theta
        b = (1.0 - math.cos(theta)) / theta2
    # R = I + a K + b K², with K² = w wᵀ − θ² I.
    return np.array(
        [
            [1.0 + b * (x * x - theta2), b * x * y - a * z, b * x * z + a * y],
            [b * x * y + a * z, 1.0 + b * (y * y - theta2), b * y * z - a * x],
            [b * x * z - a * y, b * y * z + a * x, 1.0 + b * (z * z - theta2)],
        ]
    )


def _log_map_single(R: FloatArray) -> FloatArray:
    """:func:`log_map` of one (3, 3) matrix: :func:`log_map_into` into a new (3,) array."""
    out = np.empty(3)
    log_map_into(R, out)
    return out


@nb.njit(cache=True)
def log_map_into(R: np.ndarray, out: np.ndarray) -> None:
    """:func:`log_map` of one (3, 3) matrix into ``out`` (3,), compiled: Shepperd's quaternion,
    then ``θ/s`` (its series below ``_LOG_SERIES_NORM``); the operations of the earlier Python
    float path in its order (libm's ``atan2``, IEEE ``sqrt``), so its bits (tests/test_so3.py)."""
    r00, r01, r02 = R[0, 0], R[0, 1], R[0, 2]
    r10, r11, r12 = R[1, 0], R[1, 1], R[1, 2]
    r20, r21, r22 = R[2, 0], R[2, 1], R[2, 2]
    d21, d02, d10 = r21 - r12, r02 - r20, r10 - r01
    s01, s02, s12 = r01 + r10, r02 + r20, r12 + r21
    m00 = 1.0 + r00 + r11 + r22
    m11 = 1.0 + r00 - r11 - r22
    m22 = 1.0 - r00 + r11 - r22
    m33 = 1.0 - r00 - r11 + r22
    mx = max(m00, m11, m22, m33)
    if mx == m00:
        qw, qx, qy, qz = m00, d21, d02, d10
    elif mx == m11:
        qw, qx, qy, qz = d21, m11, s01, s02
    elif mx == m22:
        qw, qx, qy, qz = d02, s01, m22, s12
    else:
        qw, qx, qy, qz = d10, s02, s12, m33
    if qw < 0.0:
        qw, qx, qy, qz = -qw, -qx, -qy, -qz
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    s = math.sqrt(qx * qx + qy * qy + qz * qz)
    if s < _LOG_SERIES_NORM:
        w_ = max(qw, 0.5)
        factor = 2.0 / w_ * (1.0 - s * s / (3.0 * w_ * w_))
    else:
        factor = 2.0 * math.atan2(s, qw) / s
    out[0] = factor * qx
    out[1] = factor * qy
    out[2] = factor * qz
