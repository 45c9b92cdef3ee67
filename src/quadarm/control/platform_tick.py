"""The platform controller's tick in two compiled calls (:mod:`quadarm.control.platform`).

:meth:`PlatformController.compute`'s common path, the stance feet on flat ground with the
compiled kernels in use, calls five compiled pieces one after another from Python: the leg
gravity (the C++ ``GravityKernel``), the joint PD (:func:`~quadarm.control.platform_kernel.
joint_pd`), the QP's build (:func:`~quadarm.control.grf_kernel.build_problem`), DAQP's solve
with its diagnostics (:func:`~quadarm.control.grf_kernel.solve_direct`) and eq. (7) with the
joint PD (``grf_leg_torques``). Timed one by one in a walking tick, the pieces took ≈ 39 µs of
the stage's ≈ 70. Here the same calls run in the same order, on the same arrays, inside two
compiled functions (the stage: 61–66 µs, docs/architecture.md):

* :func:`front`: the leg gravity through the kernel's C entry point
  (:data:`quadarm.model.native.GRAVITY_CALL`; ``q`` copied into the buffer whose address the
  kernel reads), the joint PD, the torque bias ``g + τ_pd`` and the QP's build;
* :func:`back`: the solve and, for a finite solution, eq. (7) with the joint PD. The
  controller times this call alone, as it timed the solve (``GrfSolution.solve_time_s``).

Nothing is computed differently: each step is the kernel it was, so the torques, forces and
diagnostics are the call-by-call path's bits (tests/test_platform_tick.py: walks of every
registered robot, tick by tick, and the fallbacks). Where a step fails (Pinocchio threw, the
reference has other shapes, a non-finite problem, DAQP found no solution) the controller goes
on from there with the Python path's own handling.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from quadarm.control.grf_kernel import BUILD_OK, build_problem, solve_direct
from quadarm.control.platform_kernel import grf_leg_torques, joint_pd
from quadarm.model import native

#: :func:`front`'s result where the gravity kernel failed (Pinocchio threw)
GRAVITY_FAILED = -1
_EMPTY = np.zeros(0)


@nb.njit(cache=True)
def front(  # type: ignore[no-untyped-def]
    gravity_call, gravity_kernel, gravity_addrs, q_buf, q,
    R, com_W, com_B, fixed, ref_com, R_des, feet_ref, stance, measured,
    chain, q_des, lower, upper, damping, iterations, q_work, feet_work, J, Jw, g_work, g0,
    q_legs, qd_legs, kp, kd, stance3, feet_vel, use_rates, feet_acc, use_feedforward, M,
    feet_B_des, tau_pd,
    g_legs, include_pd, bias, torque_rows,
    ref_com_vel, com_vel, w_des, w, gains, feet_W, mass, I_G, Jc_flat, fa, ia, lay,
):  # fmt: skip
    """The leg gravity (``q`` into ``q_buf``; the kernel writes the generalized gravity and
    its leg entries ``g_legs`` at the addresses ``gravity_addrs`` lists), then
    :func:`~quadarm.control.platform_kernel.joint_pd` (its arguments, the trunk position
    ``q[:3]``), then ``bias = g_legs + τ_pd`` (``include_pd``; else ``g_legs``) and
    :func:`~quadarm.control.grf_kernel.build_problem` with eqs. (3)–(4) (the torque rows'
    Jacobian and bias only with ``torque_rows``). Returns the build's code, or
    :data:`GRAVITY_FAILED`."""
    q_buf[:] = q
    if native.call_kernel(gravity_call, gravity_kernel, gravity_addrs) != 0:  # type: ignore[call-arg]
        return GRAVITY_FAILED
    joint_pd(
        R, com_W, q[:3], com_B, fixed, ref_com, R_des, feet_ref, stance, measured, chain,
        q_des, lower, upper, damping, iterations, q_work, feet_work, J, Jw, g_work, g0, q_legs,
        qd_legs, kp, kd, stance3, feet_vel, use_rates, feet_acc, use_feedforward, M,
        feet_B_des, tau_pd,
    )  # fmt: skip
    if include_pd:
        for i in range(bias.shape[0]):
            bias[i] = g_legs[i] + tau_pd[i]
    else:
        bias[:] = g_legs
    return build_problem(
        True, ref_com, ref_com_vel, com_vel, R_des, R, w_des, w, gains, feet_W, com_W, mass,
        I_G, Jc_flat if torque_rows else _EMPTY, bias if torque_rows else _EMPTY, fa, ia, lay,
    )  # fmt: skip


@nb.njit(cache=True)
def back(  # type: ignore[no-untyped-def]
    ptrs, words, sense, x, wrench_error, fa, ia, lay, legs, Jc, leg_v, g_legs, tau_pd, forces,
    tau,
):  # fmt: skip
    """:func:`~quadarm.control.grf_kernel.solve_direct` and, for a finite solution (residual
    not −1), eq. (7) with the joint PD into ``forces`` (zeros) and ``tau``
    (``grf_leg_torques`` of ``x``). Returns the exit flag and the residual."""
    status, residual = solve_direct(ptrs, words, sense, x, wrench_error, fa, ia, lay)
    if residual != -1.0:
        grf_leg_torques(x.reshape((-1, 3)), legs, Jc, leg_v, g_legs, tau_pd, forces, tau)
    return status, residual


__all__ = ["BUILD_OK", "GRAVITY_FAILED", "back", "front"]
