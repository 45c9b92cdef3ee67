"""Compiled (Numba) parts of the platform controller's joint PD (:mod:`quadarm.control.platform`).

Each computes what the NumPy lines it replaced computed, in their order: the element-wise steps
are one IEEE operation per entry (Numba without fast-math), the products are ``np.dot`` calls,
which hand the same BLAS routines the shapes NumPy's ``matmul`` gives them (see
:mod:`quadarm.control.grf_kernel`), and the swing inertia's three-term sums are added in
``np.einsum``'s order for ``"kij,kj->ki"`` (the first and third products, then the second:
its inner loop's two accumulators, measured). tests/test_platform_kernel.py checks each
against the NumPy expression, and :func:`joint_pd` (all of them with the leg IK's step, one
call) against the controller's call-by-call path, to the bit.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from quadarm import scratch
from quadarm.control.leg_ik_kernel import rates
from quadarm.control.leg_ik_kernel import solve as leg_ik_solve

#: The four-leg kernels' work arrays are on the stack (quadarm.scratch): the legs' rows
#: (rates() and the IK take four 3-joint legs), and trunk_frame_targets' for up to this many
#: feet (more: allocated)
MAX_STACK_FEET = 4
_N3 = 3 * MAX_STACK_FEET
#: grf_leg_torques' Jᵀf on the stack for models of up to this many velocity coordinates
MAX_STACK_DOFS = 64


@nb.njit(cache=True)
def trunk_frame_targets(
    R: np.ndarray,  # (3, 3) the measured trunk rotation
    com_W: np.ndarray,  # (3,) the model's CoM
    base_W: np.ndarray,  # (3,) the measured trunk position
    com_B: np.ndarray,  # (3,) the CoM offset in the trunk frame: out, or in when ``fixed``
    fixed: bool,
    ref_com: np.ndarray,  # (3,) the desired CoM
    R_des: np.ndarray,  # (3, 3) the desired trunk rotation
    feet_ref: np.ndarray,  # (n, 3) the feet's targets, W
    stance: np.ndarray,  # (n,) bool
    measured: bool,  # swing feet seen from the measured trunk
    out: np.ndarray,  # (n, 3) the feet's targets in the trunk frame
) -> None:
    """The joint PD's IK targets: ``com_B = Rᵀ(c − p)``, the desired trunk position
    ``p_d = c_d − R_d com_B``, each foot's ``R_dᵀ(f − p_d)``, and with ``measured`` the swing
    feet's ``Rᵀ(f − p)`` instead. The differences and products go into aligned work arrays
    (on the stack: quadarm.scratch, up to :data:`MAX_STACK_FEET` feet) as NumPy's
    temporaries did, and are copied."""
    n = feet_ref.shape[0]
    if (
        ref_com.shape[0] != 3 or com_W.shape[0] != 3 or base_W.shape[0] != 3
        or feet_ref.shape[1] != 3 or out.shape[0] != n or out.shape[1] != 3
        or stance.shape[0] != n
    ):  # fmt: skip
        raise ValueError("trunk_frame_targets: the CoM, trunk and feet must be (3,) and (n, 3)")
    v = nb.carray(scratch.f8(3), (3,))
    Rv = nb.carray(scratch.f8(3), (3,))
    if not fixed:
        for i in range(3):
            v[i] = com_W[i] - base_W[i]
        scratch.dot_into(R.T, v, com_B)
    np.dot(R_des, com_B, Rv)
    p_des = v
    for i in range(3):
        p_des[i] = ref_com[i] - Rv[i]
    small = n <= MAX_STACK_FEET
    d = nb.carray(scratch.f8(_N3), (_N3,))[: 3 * n].reshape((n, 3)) if small else np.empty((n, 3))
    for f in range(n):
        for i in range(3):
            d[f, i] = feet_ref[f, i] - p_des[i]
    scratch.dot_into(d, R_des, out)
    if not measured:
        return
    m = 0  # the swing feet, d's first rows
    swing = (
        nb.carray(scratch.i8(MAX_STACK_FEET), (MAX_STACK_FEET,)) if small else np.empty(n, np.int64)
    )
    for f in range(n):
        if not stance[f]:
            swing[m] = f
            m += 1
    if m > 0:
        rows = d[:m]
        for r in range(m):
            for i in range(3):
                rows[r, i] = feet_ref[swing[r], i] - base_W[i]
        seen = (
            nb.carray(scratch.f8(_N3), (_N3,))[: 3 * m].reshape((m, 3))
            if small
            else np.empty((m, 3))
        )
        np.dot(rows, R, seen)
        for r in range(m):
            out[swing[r]] = seen[r]


@nb.njit(cache=True)
def swing_rates(
    J: np.ndarray,  # (4, 3, 3) the legs' Jacobians of the last IK step
    feet_vel: np.ndarray,  # (4, 3) the feet's reference velocities, W
    R_des: np.ndarray,
    damping: float,
    out: np.ndarray,  # (12,)
) -> None:
    """The damped IK rates (``J⁻¹ v``) of the feet's velocities in the desired trunk frame,
    leg-major into ``out`` (the swing legs' joint-rate references; trunk assumed still)."""
    v = nb.carray(scratch.f8(_N3), (_N3,))[: 3 * J.shape[0]].reshape((J.shape[0], 3))
    np.dot(feet_vel, R_des, v)
    rates(J, v, damping, out.reshape((J.shape[0], 3)))


@nb.njit(cache=True)
def swing_feedforward(
    J: np.ndarray,  # (4, 3, 3) the legs' Jacobians of the last IK step
    feet_acc: np.ndarray,  # (4, 3) the feet's reference accelerations, W
    R_des: np.ndarray,
    damping: float,
    M: np.ndarray,  # (4, 3, 3) the legs' joint-space inertia
    stance: np.ndarray,  # (4,) bool
    tau_pd: np.ndarray,  # (12,) in place
) -> None:
    """``τ_pd += M q̈_d`` with ``q̈_d`` the damped IK rates of the feet's accelerations in the
    desired trunk frame (``J⁻¹ a``, no ``J̇ q̇``), zero on stance legs."""
    n = J.shape[0]
    qdd = nb.carray(scratch.f8(_N3), (_N3,))[: 3 * n].reshape((n, 3))
    a = nb.carray(scratch.f8(_N3), (_N3,))[: 3 * n].reshape((n, 3))
    np.dot(feet_acc, R_des, a)
    rates(J, a, damping, qdd)
    for leg in range(n):
        if stance[leg]:
            qdd[leg] = 0.0
    for k in range(n):
        for i in range(3):
            s = M[k, i, 0] * qdd[k, 0] + M[k, i, 2] * qdd[k, 2]
            tau_pd[3 * k + i] = tau_pd[3 * k + i] + (s + M[k, i, 1] * qdd[k, 1])


@nb.njit(cache=True)
def joint_pd_torques(q_des, q, qd_des, qd, kp, kd, stance3, swing_rates, out):  # type: ignore[no-untyped-def]
    """``kp (q_des − q) + kd (q̇_des − q̇)`` per leg joint, with ``q̇_des`` the swing legs'
    rates (``swing_rates``; zero on stance joints) or zero: NumPy's element-wise expression."""
    for i in range(out.shape[0]):
        rate = qd_des[i] if swing_rates and not stance3[i] else 0.0
        out[i] = kp[i] * (q_des[i] - q[i]) + kd[i] * (rate - qd[i])


@nb.njit(cache=True)
def joint_pd(  # type: ignore[no-untyped-def]
    R, com_W, base_W, com_B, fixed, ref_com, R_des, feet_ref, stance, measured,
    chain, q_des, lower, upper, damping, iterations, q_work, feet_work, J, Jw, g_work, g0,
    q_legs, qd_legs, kp, kd, stance3, feet_vel, use_rates, feet_acc, use_feedforward, M,
    feet_B_des, tau_pd,
):  # fmt: skip
    """The platform's joint PD for four 3-joint legs in one call: :func:`trunk_frame_targets`
    into ``feet_B_des``, the IK's Newton steps from ``q_des`` (4, 3) in place
    (:func:`quadarm.control.leg_ik_kernel.solve`, ``J`` ending with the last step's
    Jacobians), then ``τ_pd`` (12,): :func:`joint_pd_torques` with the swing legs' rates
    (:func:`swing_rates` of ``feet_vel``, with ``use_rates``) and the swing inertia's
    feed-forward (:func:`swing_feedforward` of ``feet_acc``, with ``use_feedforward``) — the
    calls :meth:`PlatformController._joint_pd` makes one by one, in its order.
    ``q_work``, ``feet_work``, ``Jw``, ``g_work``, ``g0``: the IK's work arrays
    (:class:`~quadarm.control.leg_ik.LegIK`'s)."""
    trunk_frame_targets(
        R, com_W, base_W, com_B, fixed, ref_com, R_des, feet_ref, stance, measured, feet_B_des
    )
    n = q_des.shape[0]
    leg_ik_solve(
        chain, feet_B_des, q_des, lower, upper, damping, iterations, q_work, feet_work, J, Jw,
        g_work, g0,
    )  # fmt: skip
    flat = q_des.reshape(3 * n)
    if use_rates:
        qd_des = nb.carray(scratch.f8(_N3), (_N3,))[: 3 * n]
        swing_rates(J, feet_vel, R_des, damping, qd_des)
        joint_pd_torques(flat, q_legs, qd_des, qd_legs, kp, kd, stance3, True, tau_pd)
    else:
        joint_pd_torques(flat, q_legs, qd_legs, qd_legs, kp, kd, stance3, False, tau_pd)
    if use_feedforward:
        swing_feedforward(J, feet_acc, R_des, damping, M, stance, tau_pd)


@nb.njit(cache=True)
def grf_leg_torques(
    f: np.ndarray,  # (c, 3) the stance legs' forces
    legs: np.ndarray,  # (c,) their legs, ascending
    Jc: np.ndarray,  # (3 n_feet, nv)
    leg_v: np.ndarray,
    g: np.ndarray,
    tau_pd: np.ndarray,
    forces: np.ndarray,  # (n_feet, 3) zeros, out
    out: np.ndarray,
) -> None:
    """``forces[legs] = f``, then eq. (7)'s feed-forward and the joint PD,
    ``(−(Jcᵀ forces)[leg_v] + g) + τ_pd``, into ``out`` (``np.dot``: the BLAS call of NumPy's
    ``Jc.T @ forces.ravel()``, see :mod:`quadarm.control.grf_kernel`)."""
    for i in range(legs.shape[0]):
        for a in range(3):
            forces[legs[i], a] = f[i, a]
    nv = Jc.shape[1]
    if nv <= MAX_STACK_DOFS:  # into an aligned work array, as np.dot's own result
        JTf = nb.carray(scratch.f8(MAX_STACK_DOFS), (MAX_STACK_DOFS,))[:nv]
        np.dot(Jc.T, forces.reshape(-1), JTf)
    else:
        JTf = np.dot(Jc.T, forces.reshape(-1))
    for i in range(out.shape[0]):
        out[i] = (-JTf[leg_v[i]] + g[i]) + tau_pd[i]
