"""The crawl planner's per-tick arithmetic (:meth:`CrawlPlanner.reference
<quadarm.planning.crawl.CrawlPlanner.reference>`) as two compiled calls.

The Python path computes in Python floats and small NumPy operations; these functions make the
same IEEE operations in the same order (Numba without fast-math; powers through libm's ``pow``,
the call CPython's ``x ** n`` on a float makes; ``math.cos``, ``math.sin``, ``math.atan`` are
the libm calls NumPy's loops make for one element here). The gait's events — a touchdown, the next
phase, planning a pair, fitting the ground — stay in Python between the two calls: they are
rare and change the state both read. Tested against the Python path to the bit on whole walks,
flat, turning and on a slope (tests/test_crawl_kernel.py).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
from typing import Any

import numba as nb
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from quadarm.packs import b1, f1, f2

#: libm's ``pow``, the call CPython's ``x ** n`` on a float makes, by address: compiled code
#: calls it through :func:`_pow` (an opaque call: LLVM would turn ``x ** 2.0`` into ``x * x``,
#: which differs from it in the last bit on ≈ 0.1 % of inputs, measured). The address is an
#: argument, not a constant, so the compiled functions stay cacheable.
POW = int(
    ctypes.cast(
        ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6").pow, ctypes.c_void_p
    ).value
    or 0
)


@intrinsic
def _pow_call(typingctx, fn, x, y):  # type: ignore[no-untyped-def]
    """``((double (*)(double, double)) fn)(x, y)`` for an integer address ``fn``."""
    if not isinstance(fn, types.Integer) or not all(isinstance(t, types.Float) for t in (x, y)):
        return None
    sig = types.float64(fn, types.float64, types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        d = ir.DoubleType()
        target = builder.inttoptr(args[0], ir.FunctionType(d, [d, d]).as_pointer())
        return builder.call(target, [args[1], args[2]])

    return sig, codegen


_pow: Any = _pow_call  # called as _pow(fn, x, y) in compiled code (the typing context is Numba's)


#: Phase kinds as the kernel reads them.
STAND, SHIFT, SWING = 0, 1, 2
#: :func:`advance`'s events: nothing, the swing foot touched down (then the next phase), the
#: phase's time is up (the next phase).
NONE, TOUCHDOWN, NEXT = 0, 1, 2


@nb.njit(cache=True)
def _min_jerk(tau, pw):  # type: ignore[no-untyped-def]
    t = min(max(tau, 0.0), 1.0)
    return (
        10.0 * _pow(pw, t, 3.0) - 15.0 * _pow(pw, t, 4.0) + 6.0 * _pow(pw, t, 5.0),
        30.0 * _pow(pw, t, 2.0) - 60.0 * _pow(pw, t, 3.0) + 30.0 * _pow(pw, t, 4.0),
        60.0 * t - 180.0 * _pow(pw, t, 2.0) + 120.0 * _pow(pw, t, 3.0),
    )


@nb.njit(cache=True)
def _follow(filt, i, target, dt, target_rate, filter_s):  # type: ignore[no-untyped-def]
    """``CrawlPlanner._follow``: row ``i`` of ``filt`` (3, 2) one tick towards ``target``."""
    w = 1.0 / filter_s
    x, v = filt[i, 0], filt[i, 1]
    v += (w * w * (target - x) + 2.0 * w * (target_rate - v)) * dt
    x += v * dt
    filt[i, 0], filt[i, 1] = x, v
    return x, v


@nb.njit(cache=True)
def advance(  # type: ignore[no-untyped-def]
    kind, elapsed, duration, leg, late, follow, shift_from, shift_d, com, com_vel, h, g0, g1,
    com_height, filt, filter_s, dt, swing_from, footholds, clearance, swing_feet, swing_vel,
    swing_acc, feet_meas, threshold, blocked, max_late, ground_z, pw,
):  # fmt: skip
    """The phase's continuous part: the CoM reference (shift: min-jerk; with ``follow``, its
    height through the filter), the swing foot's path (late: descending) and its touchdown
    test (``pw``: :data:`POW`). Writes ``com``, ``com_vel`` and the swing rows; returns
    ``(event, late)``."""
    if kind == SHIFT:
        s, ds, _ = _min_jerk(elapsed / duration, pw)
        for j in range(3):
            com[j] = shift_from[j] + shift_d[j] * s
            com_vel[j] = shift_d[j] * ds / duration
    else:
        com_vel[:] = 0.0
    if follow:
        target = h + (g0 * com[0] + g1 * com[1]) + com_height
        rate = 0.0 + g0 * com_vel[0] + g1 * com_vel[1]
        com[2], com_vel[2] = _follow(filt, 0, target, dt, rate, filter_s)
    if kind != SWING:
        return (NEXT if elapsed >= duration else NONE), late
    tau = elapsed / duration
    # swing_point: min-jerk from lift-off to the foothold and the bump 64 h τ³ (1 − τ)³ in z
    t = min(max(tau, 0.0), 1.0)
    s, ds, dds = _min_jerk(t, pw)
    d2 = _pow(pw, duration, 2.0)
    ax, ay, az = swing_from[leg, 0], swing_from[leg, 1], swing_from[leg, 2]
    dx, dy, dz = footholds[leg, 0] - ax, footholds[leg, 1] - ay, footholds[leg, 2] - az
    u = 1.0 - t
    hb = clearance * 64.0
    px, py = ax + dx * s, ay + dy * s
    pz = az + dz * s + hb * _pow(pw, t, 3.0) * _pow(pw, u, 3.0)
    vx, vy = dx * ds / duration, dy * ds / duration
    vz = (
        dz * ds / duration
        + hb
        * (3.0 * _pow(pw, t, 2.0) * _pow(pw, u, 3.0) - 3.0 * _pow(pw, t, 3.0) * _pow(pw, u, 2.0))
        / duration
    )
    qx, qy = dx * dds / d2, dy * dds / d2
    qz = (
        dz * dds / d2
        + hb
        * (
            6.0 * t * _pow(pw, u, 3.0)
            - 18.0 * _pow(pw, t, 2.0) * _pow(pw, u, 2.0)
            + 6.0 * _pow(pw, t, 3.0) * u
        )
        / d2
    )
    if tau >= 1.0:  # late: keep descending slowly while the schedule waits
        late = elapsed - duration
        px, py = footholds[leg, 0], footholds[leg, 1]
        pz = footholds[leg, 2] - 0.1 * late
        vx, vy, vz = 0.0, 0.0, -0.1
        qx, qy, qz = 0.0, 0.0, 0.0
    swing_feet[leg, 0], swing_feet[leg, 1], swing_feet[leg, 2] = px, py, pz
    swing_vel[leg, 0], swing_vel[leg, 1], swing_vel[leg, 2] = vx, vy, vz
    swing_acc[leg, 0], swing_acc[leg, 1], swing_acc[leg, 2] = qx, qy, qz
    fx, fy, fz = feet_meas[leg, 0], feet_meas[leg, 1], feet_meas[leg, 2]
    if follow:
        ground = h + (g0 * fx + g1 * fy)
        ground_ref = h + (g0 * px + g1 * py)
    else:
        ground = ground_ref = ground_z
    contact = fz - ground <= threshold
    if blocked > 0 and tau > 0.6 and vz < 0.0:
        contact = contact or fz - pz > blocked
    planned_air = pz - ground_ref > 2 * threshold
    early = tau > 0.5 and contact and planned_air
    on_time = tau >= 1.0 and (contact or late >= max_late)
    return (TOUCHDOWN if early or on_time else NONE), late


@nb.njit(cache=True)
def orient(  # type: ignore[no-untyped-def]
    follow, yaw, yaw_rate, g0, g1, filt, filter_s, dt, stance, feet, swing_feet, swing_vel,
    swing_acc, p_out, v_out, a_out, R_out, w_out,
):  # fmt: skip
    """The feet's references (stance feet where they stand, at rest; swing feet on their
    paths) and the trunk's orientation and rate: with ``follow`` turned to the plane's pitch
    and roll along the heading (through the filter), else the heading alone."""
    for k in range(stance.shape[0]):
        for j in range(3):
            if stance[k]:
                p_out[k, j], v_out[k, j], a_out[k, j] = feet[k, j], 0.0, 0.0
            else:
                p_out[k, j] = swing_feet[k, j]
                v_out[k, j] = swing_vel[k, j]
                a_out[k, j] = swing_acc[k, j]
    cy, sy = math.cos(yaw), math.sin(yaw)
    if not follow:
        R_out[0, 0], R_out[0, 1], R_out[0, 2] = cy, -sy, 0.0
        R_out[1, 0], R_out[1, 1], R_out[1, 2] = sy, cy, 0.0
        R_out[2, 0], R_out[2, 1], R_out[2, 2] = 0.0, 0.0, 1.0
        w_out[0], w_out[1], w_out[2] = 0.0, 0.0, yaw_rate
        return
    slope_pitch = math.atan(g0 * cy + g1 * sy)
    slope_roll = math.atan(-g0 * sy + g1 * cy)
    pitch, pitch_rate = _follow(filt, 1, -slope_pitch, dt, 0.0, filter_s)
    roll, roll_rate = _follow(filt, 2, slope_roll, dt, 0.0, filter_s)
    # attitude(yaw, pitch, roll): Rz Ry Rx
    cp, cr = math.cos(pitch), math.cos(roll)
    sp, sr = math.sin(pitch), math.sin(roll)
    R_out[0, 0], R_out[0, 1], R_out[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R_out[1, 0], R_out[1, 1], R_out[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R_out[2, 0], R_out[2, 1], R_out[2, 2] = -sp, cp * sr, cp * cr
    w_out[0] = cy * roll_rate - sy * pitch_rate
    w_out[1] = sy * roll_rate + cy * pitch_rate
    w_out[2] = yaw_rate


#: :func:`tick`'s pack (:class:`~quadarm.packs.Pack`), as the kinds it reads: the planner's
#: shift_from, shift_d, com, com_vel, filt, swing_from, footholds, swing_feet, swing_vel,
#: swing_acc, stance and feet
PACK = "f1 f1 f1 f1 f2 f2 f2 f2 f2 f2 b1 f2"


@nb.njit(cache=True)
def tick(  # type: ignore[no-untyped-def]
    P, kind, elapsed, duration, leg, late, follow, h, g0, g1, com_height, filter_s, dt,
    clearance, feet_meas, threshold, blocked, max_late, ground_z, pw, yaw, yaw_rate, p_out,
    v_out, a_out, R_out, w_out,
):  # fmt: skip
    """A tick's :func:`advance` and, where it ends in no event, :func:`orient` in one call
    (after an event the planner changes the state :func:`orient` reads — the phase, the
    stance, the plane — and calls it alone). ``P``: the planner's pack of :data:`PACK`.
    Returns ``(event, late)``."""
    shift_from, shift_d, com, com_vel = f1(P, 0), f1(P, 1), f1(P, 2), f1(P, 3)
    filt, swing_from, footholds = f2(P, 4), f2(P, 5), f2(P, 6)
    swing_feet, swing_vel, swing_acc = f2(P, 7), f2(P, 8), f2(P, 9)
    event, late = advance(
        kind, elapsed, duration, leg, late, follow, shift_from, shift_d, com, com_vel, h, g0,
        g1, com_height, filt, filter_s, dt, swing_from, footholds, clearance, swing_feet,
        swing_vel, swing_acc, feet_meas, threshold, blocked, max_late, ground_z, pw,
    )  # fmt: skip
    if event == NONE:
        orient(
            follow, yaw, yaw_rate, g0, g1, filt, filter_s, dt, b1(P, 10), f2(P, 11), swing_feet,
            swing_vel, swing_acc, p_out, v_out, a_out, R_out, w_out,
        )  # fmt: skip
    return event, late


__all__ = [
    "NEXT", "NONE", "PACK", "SHIFT", "STAND", "SWING", "TOUCHDOWN", "advance", "orient", "tick",
]  # fmt: skip
