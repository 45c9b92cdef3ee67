"""The leg IK's damped Newton steps as one compiled (Numba) call.

:meth:`quadarm.control.leg_ik.LegIK.solve` does, per Newton step, with Pinocchio and NumPy:
``computeJointJacobians`` and ``updateFramePlacements`` on the fixed-trunk model (the arm's
joints included), four ``getFrameJacobian`` calls and one batched ``numpy.linalg.solve`` of the
four 3×3 damped normal equations — ≈ 70 µs a step where the arithmetic is a few hundred
multiply-adds. :func:`solve` does the same arithmetic on the legs' chains: the composition of
the joint placements and revolute axes is the base-state estimator's
(:func:`quadarm.estimation.ekf_kernel.leg_chains`, the same order of products as Pinocchio's
``oMi = oMi[parent] · jointPlacement · Rot(axis, q)``), each leg's ``(JᵀJ + λ I) δ = Jᵀ e``
solved by cofactors. Tested against the Pinocchio path to 1e-9 (tests/test_leg_ik.py).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from quadarm import scratch
from quadarm.estimation.ekf_kernel import _legs
from quadarm.packs import f1, f2, f3


@nb.njit(cache=True)
def _solve3_sym(A: np.ndarray, r: np.ndarray, out: np.ndarray) -> None:
    """``out = A⁻¹ r`` for a symmetric positive-definite 3×3 ``A`` (cofactors)."""
    a00, a01, a02 = A[0, 0], A[0, 1], A[0, 2]
    a11, a12, a22 = A[1, 1], A[1, 2], A[2, 2]
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    inv = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    out[0] = (c00 * r[0] + c01 * r[1] + c02 * r[2]) * inv
    out[1] = (c01 * r[0] + c11 * r[1] + c12 * r[2]) * inv
    out[2] = (c02 * r[0] + c12 * r[1] + c22 * r[2]) * inv


@nb.njit(cache=True)
def _damped_step(J: np.ndarray, leg: int, e: np.ndarray, damping: float, A, rhs, out) -> None:
    """``out = (JᵀJ + λ I)⁻¹ Jᵀ e`` for leg ``leg``'s 3×3 Jacobian ``J[leg]``."""
    for i in range(3):
        rhs[i] = J[leg, 0, i] * e[0] + J[leg, 1, i] * e[1] + J[leg, 2, i] * e[2]
        for j in range(3):
            A[i, j] = (
                J[leg, 0, i] * J[leg, 0, j]
                + J[leg, 1, i] * J[leg, 1, j]
                + J[leg, 2, i] * J[leg, 2, j]
            )
        A[i, i] += damping
    _solve3_sym(A, rhs, out)


@nb.njit(cache=True)
def rates(J, v, damping, out):
    """Damped joint rates ``(JᵀJ + λ I)⁻¹ Jᵀ v`` of each leg (4, 3) into ``out`` (4, 3)."""
    A = nb.carray(scratch.f8(9), (3, 3))
    rhs = nb.carray(scratch.f8(3), (3,))
    step = nb.carray(scratch.f8(3), (3,))
    for leg in range(4):
        _damped_step(J, leg, v[leg], damping, A, rhs, step)
        for k in range(3):
            out[leg, k] = step[k]


@nb.njit(cache=True)
def solve(chain, target, sol, lower, upper, damping, iterations, q, feet, J, Jw, g_leg, g0):
    """``iterations`` damped Newton steps of the four legs' IK, in place on ``sol`` (4, 3).

    ``target``: the feet in the trunk frame (4, 3) [m]; ``lower``/``upper`` (4, 3): joint
    limits the angles are clipped to after each step; ``q`` (12,), ``feet`` (4, 3), ``J``,
    ``Jw`` (4, 3, 3), ``g_leg`` (12,): work arrays (``J`` ends holding the Jacobians the last
    step used, as the reference's); ``g0``: zeros (3,) (gravity, unused). Returns the largest
    foot position error [m] before the last step (``inf`` for no step).
    """
    A = nb.carray(scratch.f8(9), (3, 3))
    rhs = nb.carray(scratch.f8(3), (3,))
    step = nb.carray(scratch.f8(3), (3,))
    e = nb.carray(scratch.f8(3), (3,))
    err = np.inf
    for _ in range(iterations):
        for leg in range(4):
            for k in range(3):
                q[3 * leg + k] = sol[leg, k]
        _legs(chain, q, g0, feet, J, Jw, g_leg)
        err = 0.0
        for leg in range(4):
            for i in range(3):
                e[i] = target[leg, i] - feet[leg, i]
                if abs(e[i]) > err:
                    err = abs(e[i])
            _damped_step(J, leg, e, damping, A, rhs, step)
            for k in range(3):
                s = sol[leg, k] + step[k]
                sol[leg, k] = min(max(s, lower[leg, k]), upper[leg, k])
    return err


@nb.njit(cache=True)
def feet(chain, leg_q, q, feet_out, J, Jw, g_leg, g0):
    """The feet (4, 3) in the trunk frame for leg angles ``leg_q`` (4, 3), into ``feet_out``."""
    for leg in range(4):
        for k in range(3):
            q[3 * leg + k] = leg_q[leg, k]
    _legs(chain, q, g0, feet_out, J, Jw, g_leg)


@nb.njit(cache=True)
def feet_world(chain, leg_q, R, p, q, feet_B, J, Jw, g_leg, g0, out):
    """:func:`feet`, then the feet in the world frame ``p + feet_B Rᵀ`` (4, 3) into ``out``
    (``np.dot``: the BLAS call of NumPy's ``feet_B @ R.T``, see
    :mod:`quadarm.control.grf_kernel`)."""
    feet(chain, leg_q, q, feet_B, J, Jw, g_leg, g0)
    fR = nb.carray(scratch.f8(12), (4, 3))  # an aligned work array, as np.dot's own result
    np.dot(feet_B, R.T, fR)
    for f in range(4):
        for i in range(3):
            out[f, i] = p[i] + fR[f, i]


#: :func:`feet_world_packed`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`)
FEET_PACK = "f3 f1 f2 f3 f3 f1 f1"


@nb.njit(cache=True)
def feet_world_packed(P, leg_q, R, p, out):  # type: ignore[no-untyped-def]
    """:func:`feet_world` with the IK's arrays from its pack ``P`` (:class:`~quadarm.packs.
    Pack` of the chains and the work arrays ``q``, ``feet_B``, ``J``, ``Jw``, ``g_leg``,
    ``g0``, in that order)."""
    feet_world(
        f3(P, 0), leg_q, R, p, f1(P, 1), f2(P, 2), f3(P, 3), f3(P, 4), f1(P, 5), f1(P, 6), out
    )


__all__ = ["feet", "feet_world", "feet_world_packed", "rates", "solve"]
