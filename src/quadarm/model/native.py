"""The compiled kernels of ``quadarm_native`` (built from ``native/``), where they can be used.

``quadarm_native`` calls Pinocchio's C++ algorithms on the same ``pinocchio.Model`` /
``pinocchio.Data`` objects the Python path uses, one call per tick stage, and writes into arrays
the caller passes. Its results are the Python path's to the bit (tests/test_native.py); what it
saves is the Python between Pinocchio's calls (in a walking tick ≈ 24 µs of the controller's
model state and, with the fused update, ≈ 15 of the payload estimator's; ``quadarm bench``).

It is optional: ``pip install quadarm`` alone runs the Python path, which stays the reference.
The Makefile builds it (``pip install --no-build-isolation ./native``). It is used when

* it imports and has the interface this module uses (``API_VERSION``: an extension built from
  an older checkout is not used),
* it was built against the Pinocchio that is running (``pinocchio.__version__`` then and now:
  the Model's C++ layout must be the one it was compiled for), and
* ``QUADARM_NATIVE`` is not ``0`` (read once, at import; ``0`` forces the Python path).

:data:`STATUS` says which, in words (``quadarm bench`` prints it).
"""

from __future__ import annotations

import os
from types import ModuleType
from typing import Any

import numpy as np
import pinocchio as pin
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

ENV = "QUADARM_NATIVE"
#: The interface of ``quadarm_native`` this module uses (its ``API_VERSION``).
API_VERSION = 5


def _load() -> tuple[ModuleType | None, str]:
    if os.environ.get(ENV, "1") == "0":
        return None, f"off ({ENV}=0): the Python path"
    try:
        import quadarm_native as mod  # type: ignore[import-not-found]
    except ImportError as e:
        return None, f"not installed ({e}); the Python path"
    api = getattr(mod, "API_VERSION", 1)
    if api != API_VERSION:
        return None, (
            f"built from another quadarm (interface {api}, this one needs {API_VERSION}; "
            "rebuild: pip install --no-build-isolation ./native): the Python path"
        )
    built, running = str(mod.PINOCCHIO_PY_VERSION), str(pin.__version__)
    if built != running:
        return None, f"built for pinocchio {built}, running {running}: the Python path"
    return mod, f"in use (pinocchio {running})"


NATIVE, STATUS = _load()
#: The kernels' C entry points (0 without the extension), for compiled callers:
#: ``PAYLOAD_CALL`` the payload estimator's fused update's, ``GRAVITY_CALL`` the platform
#: controller's fused tick's, ``STATE_CALL`` the model state's (control/state.py).
STATE_CALL = 0 if NATIVE is None else int(NATIVE.STATE_CALL)
PAYLOAD_CALL = 0 if NATIVE is None else int(NATIVE.PAYLOAD_CALL)
GRAVITY_CALL = 0 if NATIVE is None else int(NATIVE.GRAVITY_CALL)
#: ``PayloadPoint.set``'s, for a compiled tick that sets the payload estimate itself
#: (experiments/compiled_tick.py): its one address is that of the mass [kg]
PAYLOAD_POINT_CALL = 0 if NATIVE is None else int(NATIVE.PAYLOAD_POINT_CALL)


def available() -> bool:
    """Whether the compiled kernels are in use in this process."""
    return NATIVE is not None


@intrinsic
def call_kernel(typingctx, fn, kernel, addrs):  # type: ignore[no-untyped-def]
    """``((int (*)(void*, double* const*)) fn)(kernel, addrs)`` for integer addresses, in
    compiled code: a kernel's C entry point (``STATE_CALL``, ``PAYLOAD_CALL``,
    ``GRAVITY_CALL``) on the arrays whose addresses :func:`addresses` listed; returns 0, or 1
    where Pinocchio threw."""
    if not all(isinstance(t, types.Integer) for t in (fn, kernel, addrs)):
        return None
    sig = types.int32(fn, kernel, addrs)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        p8 = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.IntType(32), [p8, p8])
        target = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(target, [builder.inttoptr(v, p8) for v in args[1:]])

    return sig, codegen


def addresses(arrays: list[tuple[str, np.ndarray, int]]) -> np.ndarray:
    """The data addresses of ``(name, array, size)`` in order, as a kernel's C entry point
    reads them, each array checked once here (float64, C-contiguous, ``size`` elements): the
    caller keeps the arrays alive and in place for as long as it uses the addresses."""
    out = np.empty(len(arrays), dtype=np.int64)
    for i, (name, a, size) in enumerate(arrays):
        if a.dtype != np.float64 or not a.flags.c_contiguous or a.size != size:
            raise ValueError(
                f"{name}: {a.dtype} {a.shape} (C-contiguous: {a.flags.c_contiguous}); "
                f"valid: float64, C-contiguous, {size} elements"
            )
        out[i] = a.ctypes.data
    return out


def state_kernel(model: pin.Model, data: pin.Data, foot_frames: list[int]) -> Any | None:
    """``StateKernel`` for :func:`quadarm.control.state.model_state`, or None (Python path)."""
    if NATIVE is None:
        return None
    return NATIVE.StateKernel(model, data, [int(f) for f in foot_frames])


def payload_kernel(model: pin.Model, data: pin.Data, ee_frame: int, arm_v: Any) -> Any | None:
    """``PayloadKernel`` for the online payload estimator's ``τ_ID`` and Jacobian, or None."""
    if NATIVE is None:
        return None
    return NATIVE.PayloadKernel(model, data, int(ee_frame), [int(j) for j in arm_v])


def arm_kernel(
    model: pin.Model, data: pin.Data, ee_frame: int, q_idx: Any, v_idx: Any
) -> Any | None:
    """``ArmKernel`` for the impedance law's arm kinematics (control/impedance.py), or None."""
    if NATIVE is None:
        return None
    return NATIVE.ArmKernel(
        model, data, int(ee_frame), [int(j) for j in q_idx], [int(j) for j in v_idx]
    )


def gravity_kernel(model: pin.Model, data: pin.Data, v_idx: Any) -> Any | None:
    """``GravityKernel`` (generalized gravity, and a gathered selection of it), or None."""
    if NATIVE is None:
        return None
    return NATIVE.GravityKernel(model, data, [int(j) for j in v_idx])


def payload_point(model: pin.Model, joint: int, lever: np.ndarray) -> Any | None:
    """``PayloadPoint`` (the hand joint's inertia with a point payload at ``lever``, set in the
    model; :meth:`quadarm.model.robot_model.RobotModel.set_payload`), or None."""
    if NATIVE is None:
        return None
    return NATIVE.PayloadPoint(model, int(joint), np.ascontiguousarray(lever, dtype=float))
