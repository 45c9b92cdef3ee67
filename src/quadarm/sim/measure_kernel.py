"""The oracle world's :meth:`~quadarm.sim.plant.Plant.measure` in one compiled call.

The joint readings are gathered from MuJoCo's ``qpos``/``qvel``, the white noise added
(:func:`_add_noise`), the orientation's noise applied and the rotation matrix made by
MuJoCo's own ``mju_quatIntegrate`` and ``mju_quat2Mat``, called through their addresses in
``libmujoco`` (the functions the bindings call, so the bits are theirs; tests/test_measure_kernel.py
compares the two paths). Where the library or a function cannot be found, the addresses are 0
and the plant keeps its Python path.
"""

from __future__ import annotations

import ctypes
import glob
import os
from typing import Any

import mujoco
import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from quadarm.packs import f1, i1


def _address(name: str) -> int:
    """The address of MuJoCo's C function ``name`` in the loaded ``libmujoco`` (0: not found)."""
    libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    try:
        lib = ctypes.CDLL(libs[0]) if libs else None
        return (
            0 if lib is None else int(ctypes.cast(getattr(lib, name), ctypes.c_void_p).value or 0)
        )
    except (OSError, AttributeError):
        return 0


#: ``mju_quatIntegrate(quat[4], vel[3], scale)`` and ``mju_quat2Mat(res[9], quat[4])``.
QUAT_INTEGRATE = _address("mju_quatIntegrate")
QUAT2MAT = _address("mju_quat2Mat")


def available() -> bool:
    """Whether both MuJoCo functions were found (else :class:`Plant` measures in Python)."""
    return QUAT_INTEGRATE != 0 and QUAT2MAT != 0


def _data(context, builder, aryty, ary):  # type: ignore[no-untyped-def]
    p = context.make_array(aryty)(context, builder, ary).data
    return builder.bitcast(p, ir.DoubleType().as_pointer())


@intrinsic
def _quat_integrate(typingctx, fn, quat, vel, scale):  # type: ignore[no-untyped-def]
    """``((void (*)(double*, const double*, double)) fn)(quat.data, vel.data, scale)``."""
    if not isinstance(fn, types.Integer) or not isinstance(scale, types.Float):
        return None
    sig = types.void(fn, quat, vel, scale)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        f, q, v, s = args
        pd = ir.DoubleType().as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [pd, pd, ir.DoubleType()])
        target = builder.inttoptr(f, fnty.as_pointer())
        builder.call(target, [_data(context, builder, signature.args[1], q),
                              _data(context, builder, signature.args[2], v), s])  # fmt: skip
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _quat2mat(typingctx, fn, res, quat):  # type: ignore[no-untyped-def]
    """``((void (*)(double*, const double*)) fn)(res.data, quat.data)``."""
    if not isinstance(fn, types.Integer):
        return None
    sig = types.void(fn, res, quat)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        f, r, q = args
        pd = ir.DoubleType().as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [pd, pd])
        target = builder.inttoptr(f, fnty.as_pointer())
        builder.call(target, [_data(context, builder, signature.args[1], r),
                              _data(context, builder, signature.args[2], q)])  # fmt: skip
        return context.get_dummy_value()

    return sig, codegen


@nb.njit(cache=True)
def _add_noise(
    z: np.ndarray,
    enc_std: float,
    rate_std: float,
    gyro_std: float,
    orientation_std: float,
    torque_std: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    tau: np.ndarray,
    gyro: np.ndarray,
    rv: np.ndarray,
) -> None:
    """The oracle world's white noise on one reading, in place, from the tick's standard
    normals ``z`` (3n + 6): ``x += loc + σ z`` as ``Generator.normal(0, σ)`` computes it (the
    torques: ``normal(0, 1) · σ_τ``), and the orientation's rotation vector into ``rv``."""
    n = q.shape[0]
    for i in range(n):
        q[i] = q[i] + (0.0 + enc_std * z[i])
        qd[i] = qd[i] + (0.0 + rate_std * z[n + i])
        tau[i] = tau[i] + (0.0 + 1.0 * z[2 * n + i]) * torque_std[i]
    for j in range(3):
        gyro[j] = gyro[j] + (0.0 + gyro_std * z[3 * n + j])
        rv[j] = 0.0 + orientation_std * z[3 * n + 3 + j]


# called as _integrate(fn, quat, vel, scale) and _to_mat(fn, res, quat) in compiled code
_integrate: Any = _quat_integrate
_to_mat: Any = _quat2mat


#: Layout of one reading in :func:`oracle_reading`'s buffer: q, qd, tau (n each), then these.
P, QUAT, R, V, GYRO = 0, 3, 7, 16, 25  # offsets after the 3n joint values; 28 in all
EXTRA = 28


@nb.njit(cache=True)
def oracle_reading(  # type: ignore[no-untyped-def]
    qpos, qvel, sensordata, q_idx, v_idx, quat_adr, gyro_adr, act_out, noise, z, enc_std,
    rate_std, gyro_std, orientation_std, torque_std, integrate_fn, quat2mat_fn, out,
):  # fmt: skip
    """One reading into ``out`` (3n + 28): q, qd, tau, then p_W, the quaternion (x, y, z, w),
    R (row-major), v_W and the gyro, as :meth:`Plant.measure` computes them (``noise``: with
    the tick's standard normals ``z``)."""
    n = q_idx.shape[0]
    q, qd, tau = out[:n], out[n : 2 * n], out[2 * n : 3 * n]
    e = out[3 * n :]
    for i in range(n):
        q[i] = qpos[q_idx[i]]
        qd[i] = qvel[v_idx[i]]
        tau[i] = act_out[i]
    quat = np.empty(4)  # w, x, y, z
    for j in range(4):
        quat[j] = sensordata[quat_adr + j]
    gyro = e[GYRO : GYRO + 3]
    for j in range(3):
        gyro[j] = sensordata[gyro_adr + j]
    if noise:
        rv = np.empty(3)
        _add_noise(
            z, enc_std, rate_std, gyro_std, orientation_std, torque_std, q, qd, tau, gyro, rv
        )
        _integrate(integrate_fn, quat, rv, 1.0)
    for j in range(3):
        e[P + j] = qpos[j]
        e[V + j] = qvel[j]
    mat = np.empty(9)
    _to_mat(quat2mat_fn, mat, quat)
    for j in range(9):
        e[R + j] = mat[j]
    e[QUAT], e[QUAT + 1], e[QUAT + 2], e[QUAT + 3] = quat[1], quat[2], quat[3], quat[0]


#: :func:`oracle_reading_packed`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`)
READING_PACK = "f1 f1 f1 i1 i1 f1 f1"


@nb.njit(cache=True)
def oracle_reading_packed(  # type: ignore[no-untyped-def]
    P, quat_adr, gyro_adr, noise, z, enc_std, rate_std, gyro_std, orientation_std,
    integrate_fn, quat2mat_fn, out,
):  # fmt: skip
    """:func:`oracle_reading` with the plant's arrays from its pack ``P``
    (:class:`~quadarm.packs.Pack` of MuJoCo's ``qpos``, ``qvel`` and ``sensordata``, the
    joints' indices into the first two, the actuator's output and the torque noise's σ, in
    that order)."""
    oracle_reading(
        f1(P, 0), f1(P, 1), f1(P, 2), i1(P, 3), i1(P, 4), quat_adr, gyro_adr, f1(P, 5), noise,
        z, enc_std, rate_std, gyro_std, orientation_std, f1(P, 6), integrate_fn, quat2mat_fn,
        out,
    )  # fmt: skip
