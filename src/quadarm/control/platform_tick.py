"""The platform controller's tick in one compiled call (:mod:`quadarm.control.platform`).

:meth:`PlatformController.compute`'s common path, the stance feet on flat ground with the
compiled kernels in use, calls five compiled pieces one after another from Python: the leg
gravity (the C++ ``GravityKernel``), the joint PD (:func:`~quadarm.control.platform_kernel.
joint_pd`), the QP's build (:func:`~quadarm.control.grf_kernel.build_problem`), DAQP's solve
with its diagnostics (:func:`~quadarm.control.grf_kernel.solve_direct`) and eq. (7) with the
joint PD (``grf_leg_torques``). Timed one by one in a walking tick, the pieces took ≈ 39 µs of
the stage's ≈ 70. Here the same calls run in the same order, on the same arrays, inside
compiled functions (the stage: 61–66 µs, docs/architecture.md):

* :func:`front`: the leg gravity through the kernel's C entry point
  (:data:`quadarm.model.native.GRAVITY_CALL`; ``q`` copied into the buffer whose address the
  kernel reads), the joint PD, the torque bias ``g + τ_pd`` and the QP's build;
* :func:`back`: the solve and, for a finite solution, eq. (7) with the joint PD, timed
  alone, as the solve was (``GrfSolution.solve_time_s``);
* :func:`tick`: both in one call, ``back`` timed inside by the C library's
  ``clock_gettime`` on ``time.perf_counter``'s clock (:data:`CLOCK`); where the C library
  has none, the controller calls ``front`` and ``back`` and times ``back`` itself.

Nothing is computed differently: each step is the kernel it was, so the torques, forces and
diagnostics are the call-by-call path's bits (tests/test_platform_tick.py: walks of every
registered robot, tick by tick, and the fallbacks). Where a step fails (Pinocchio threw, the
reference has other shapes, a non-finite problem, DAQP found no solution) the controller goes
on from there with the Python path's own handling.
"""

from __future__ import annotations

import ctypes
import time
from typing import Any

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from quadarm.control.grf_kernel import BUILD_OK, build_problem, solve_direct
from quadarm.control.platform_kernel import grf_leg_torques, joint_pd
from quadarm.control.state import _packed_state
from quadarm.model import native
from quadarm.packs import b1, c1, f1, f2, f3, i1, u1

#: :func:`front`'s result where the gravity kernel failed (Pinocchio threw)
GRAVITY_FAILED = -1
#: :func:`tick_state`'s where the model state's kernel failed
STATE_FAILED = -2
_EMPTY = np.zeros(0)


def _clock_gettime() -> int:
    """The C library's ``clock_gettime`` by address (0: none here)."""
    try:
        fn = ctypes.CDLL(None).clock_gettime
    except (OSError, AttributeError):
        return 0
    return int(ctypes.cast(fn, ctypes.c_void_p).value or 0)


#: ``clock_gettime`` and the clock ``time.perf_counter`` reads, for :func:`tick`'s solve time
#: (an address passed as an argument, as the crawl kernel's ``pow``: the functions stay
#: cacheable); 0 where the C library has none, and then the controller makes two calls
CLOCK = _clock_gettime() if time.get_clock_info("perf_counter").implementation.startswith(
    "clock_gettime(CLOCK_MONOTONIC)"
) else 0  # fmt: skip
CLOCK_ID = int(getattr(time, "CLOCK_MONOTONIC", 1))


@intrinsic
def _clock_call(typingctx, fn, clock_id, ts):  # type: ignore[no-untyped-def]
    """``((int (*)(int, void*)) fn)(clock_id, ts)`` for integer addresses ``fn`` and ``ts``."""
    if not all(isinstance(t, types.Integer) for t in (fn, clock_id, ts)):
        return None
    sig = types.int32(fn, clock_id, ts)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        i32 = ir.IntType(32)
        p8 = ir.IntType(8).as_pointer()
        target = builder.inttoptr(args[0], ir.FunctionType(i32, [i32, p8]).as_pointer())
        cid = builder.trunc(args[1], i32) if args[1].type.width > 32 else args[1]
        return builder.call(target, [cid, builder.inttoptr(args[2], p8)])

    return sig, codegen


_clock: Any = _clock_call  # called as _clock(fn, clock_id, ts) in compiled code


@nb.njit(cache=True)
def _seconds(clock, clock_id, ts):  # type: ignore[no-untyped-def]
    """The clock's time [s] through ``clock_gettime`` into ``ts`` (two int64: s, ns)."""
    _clock(clock, clock_id, ts.ctypes.data)
    return ts[0] + ts[1] * 1e-9


#: :func:`front`'s pack (:class:`~quadarm.packs.Pack`): the arrays that live as long as the
#: controller's stance set, as the kinds the call reads them: q_buf, the IK's chains, lower and
#: upper limits and work arrays (q, feet, J, Jw, g, g0), the swing inertia, the joint PD's
#: feet_B_des and τ_pd, the leg gravity, the torque bias, the CoM PD's gains, the QP's fa, ia
#: and lay, the joint PD's kp, kd and stance mask
FRONT_PACK = "f1 f3 f2 f2 f1 f2 f3 f3 f1 f1 f3 f2 f1 f1 f1 f2 f1 i1 i1 f1 f1 b1"
#: :func:`back`'s pack: DAQP's call (ptrs, words, sense, x), the QP's fa, ia and lay, the stance
#: legs, the legs' columns, the leg gravity and τ_pd
BACK_PACK = "i1 u1 c1 f1 f1 i1 i1 i1 i1 f1 f1"
#: the model state's pack, read by both calls: q, com_W, com_vel_W, w_W, feet_W, I_G, Jc (the
#: controller's :class:`~quadarm.control.state.StateBuffers`, packed once; a state of fresh
#: arrays is packed at its tick)
STATE_PACK = "f1 f1 f1 f1 f2 f2 f2"


@nb.njit(cache=True)
def front(  # type: ignore[no-untyped-def]
    gravity_call, gravity_kernel, gravity_addrs, P, S, R, com_B, fixed, ref_com, R_des,
    feet_ref, stance, measured, damping, iterations, q_des, q_legs, qd_legs, feet_vel,
    use_rates, feet_acc, use_feedforward, include_pd, torque_rows, ref_com_vel, w_des, mass,
):  # fmt: skip
    """The leg gravity (``q`` into the pack's ``q_buf``; the kernel writes the generalized
    gravity and its leg entries ``g_legs`` at the addresses ``gravity_addrs`` lists), then
    :func:`~quadarm.control.platform_kernel.joint_pd` (its arguments, the trunk position
    ``q[:3]``), then ``bias = g_legs + τ_pd`` (``include_pd``; else ``g_legs``) and
    :func:`~quadarm.control.grf_kernel.build_problem` with eqs. (3)–(4) (the torque rows'
    Jacobian, ``Jc`` flat, and bias only with ``torque_rows``). ``P``: the pack of
    :data:`FRONT_PACK`; ``S``: the model state's (:data:`STATE_PACK`). Returns the build's
    code, or :data:`GRAVITY_FAILED`."""
    q, com_W, com_vel, w = f1(S, 0), f1(S, 1), f1(S, 2), f1(S, 3)
    feet_W, I_G, Jc = f2(S, 4), f2(S, 5), f2(S, 6)
    q_buf = f1(P, 0)
    q_buf[:] = q
    if native.call_kernel(gravity_call, gravity_kernel, gravity_addrs) != 0:  # type: ignore[call-arg]
        return GRAVITY_FAILED
    tau_pd, g_legs, bias = f1(P, 12), f1(P, 13), f1(P, 14)
    joint_pd(
        R, com_W, q[:3], com_B, fixed, ref_com, R_des, feet_ref, stance, measured, f3(P, 1),
        q_des, f2(P, 2), f2(P, 3), damping, iterations, f1(P, 4), f2(P, 5), f3(P, 6), f3(P, 7),
        f1(P, 8), f1(P, 9), q_legs, qd_legs, f1(P, 19), f1(P, 20), b1(P, 21), feet_vel,
        use_rates, feet_acc, use_feedforward, f3(P, 10), f2(P, 11), tau_pd,
    )  # fmt: skip
    if include_pd:
        for i in range(bias.shape[0]):
            bias[i] = g_legs[i] + tau_pd[i]
    else:
        bias[:] = g_legs
    return build_problem(
        True, ref_com, ref_com_vel, com_vel, R_des, R, w_des, w, f2(P, 15), feet_W, com_W, mass,
        I_G, Jc.reshape(Jc.size) if torque_rows else _EMPTY, bias if torque_rows else _EMPTY,
        f1(P, 16), i1(P, 17), i1(P, 18),
    )  # fmt: skip


@nb.njit(cache=True)
def back(P, S, wrench_error, forces, tau):  # type: ignore[no-untyped-def]
    """:func:`~quadarm.control.grf_kernel.solve_direct` and, for a finite solution (residual
    not −1), eq. (7) with the joint PD into ``forces`` (zeros) and ``tau``
    (``grf_leg_torques`` of ``x``); the stance set's arrays are the pack ``P``
    (:data:`BACK_PACK`), the foot Jacobian the model state's (``S``, :data:`STATE_PACK`).
    Returns the exit flag and the residual."""
    x = f1(P, 3)
    fa, ia, lay = f1(P, 4), i1(P, 5), i1(P, 6)
    status, residual = solve_direct(i1(P, 0), u1(P, 1), c1(P, 2), x, wrench_error, fa, ia, lay)
    if residual != -1.0:
        grf_leg_torques(
            x.reshape((-1, 3)), i1(P, 7), f2(S, 6), i1(P, 8), f1(P, 9), f1(P, 10), forces, tau
        )
    return status, residual


# tick's own references to the two calls (a caller that wraps the module's ``front`` and
# ``back`` for timing, as ``quadarm bench`` does, leaves these as they are)
_front, _back = front, back


@nb.njit(cache=True)
def tick(  # type: ignore[no-untyped-def]
    clock, clock_id, ts, gravity_call, gravity_kernel, gravity_addrs, P, S, R, com_B, fixed,
    ref_com, R_des, feet_ref, stance, measured, damping, iterations, q_des, q_legs, qd_legs,
    feet_vel, use_rates, feet_acc, use_feedforward, include_pd, torque_rows, ref_com_vel, w_des,
    mass, B, wrench_error, forces, tau,
):  # fmt: skip
    """:func:`front` and, where it built a finite problem (``BUILD_OK``), :func:`back` (pack
    ``B``) in one call, the solve timed by ``clock_gettime`` (``clock``, ``clock_id``; ``ts``
    two int64). Returns ``(code, status, residual, solve time [s])``: front's code, and where
    it is not ``BUILD_OK`` back was not called (status 0, residual −1, time 0)."""
    code = _front(
        gravity_call, gravity_kernel, gravity_addrs, P, S, R, com_B, fixed, ref_com, R_des,
        feet_ref, stance, measured, damping, iterations, q_des, q_legs, qd_legs, feet_vel,
        use_rates, feet_acc, use_feedforward, include_pd, torque_rows, ref_com_vel, w_des, mass,
    )  # fmt: skip
    if code != BUILD_OK:
        return code, 0, -1.0, 0.0
    t0 = _seconds(clock, clock_id, ts)
    status, residual = _back(B, S, wrench_error, forces, tau)
    return code, status, residual, _seconds(clock, clock_id, ts) - t0


_tick = tick  # tick_state's own reference (see _front)


@nb.njit(cache=True)
def tick_state(  # type: ignore[no-untyped-def]
    state_call, state_kernel, SP, joints, p_W, quat, qd, R_meas, v_W, w_B, state_mass, clock,
    clock_id, ts, gravity_call, gravity_kernel, gravity_addrs, P, S, R, com_B, fixed, ref_com,
    R_des, feet_ref, stance, measured, damping, iterations, q_des, q_legs, qd_legs, feet_vel,
    use_rates, feet_acc, use_feedforward, include_pd, torque_rows, ref_com_vel, w_des, mass, B,
    wrench_error, forces, tau,
):  # fmt: skip
    """The controller's model state (:func:`~quadarm.control.state._packed_state` on the
    arguments :meth:`~quadarm.control.state.StateBuffers.pending` gave, into the arrays the
    pack ``S`` names), then :func:`tick`, in one call. Returns :func:`tick`'s result, or
    ``(STATE_FAILED, 0, −1, 0)`` where the state's kernel failed."""
    if _packed_state(state_call, state_kernel, SP, joints, p_W, quat, qd, R_meas, v_W, w_B,
                     state_mass) != 0:  # fmt: skip
        return STATE_FAILED, 0, -1.0, 0.0
    return _tick(
        clock, clock_id, ts, gravity_call, gravity_kernel, gravity_addrs, P, S, R, com_B, fixed,
        ref_com, R_des, feet_ref, stance, measured, damping, iterations, q_des, q_legs, qd_legs,
        feet_vel, use_rates, feet_acc, use_feedforward, include_pd, torque_rows, ref_com_vel,
        w_des, mass, B, wrench_error, forces, tau,
    )  # fmt: skip


__all__ = [
    "BACK_PACK", "BUILD_OK", "CLOCK", "CLOCK_ID", "FRONT_PACK", "GRAVITY_FAILED", "STATE_FAILED",
    "STATE_PACK", "back", "front", "tick", "tick_state",
]  # fmt: skip
