"""The controller's view of the robot state, assembled once per tick from a Measurement."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np
import pinocchio as pin

from quadarm import scratch
from quadarm.errors import SolverError
from quadarm.interfaces import Measurement
from quadarm.model import native
from quadarm.model.frame_jacobian import frame_jacobians
from quadarm.model.robot_model import RobotModel
from quadarm.model.state_vectors import assemble_qv
from quadarm.packs import Pack, f1, i1

#: :func:`model_state` in one compiled call where the kernels are compiled (a free-flyer
#: model); False: ``qv_from`` and the kernel's ``run``, its reference (tests/test_native.py)
FUSED = True


@dataclass
class ModelState:
    """Pinocchio state and the whole-body quantities every controller needs at one tick.

    Attributes:
        q, v: Pinocchio configuration and velocity.
        com_W, com_vel_W: whole-body CoM (model, payload estimate included) [m], [m/s].
        R: R_base_to_world. w_W: base angular velocity in W [rad/s].
        feet_W: foot positions (n_legs, 3) [m]. Jc: stacked foot Jacobians (3 n_legs × nv),
            world-aligned.
        I_G: centroidal rotational inertia (3 × 3) [kg·m²], world axes.
        mass: total mass of the model (payload estimate included) [kg].

    :func:`model_state` makes fresh arrays; the controller's :class:`StateBuffers` writes the
    same arrays every tick (copy what is kept past the tick).
    """

    q: np.ndarray
    v: np.ndarray
    com_W: np.ndarray
    com_vel_W: np.ndarray
    R: np.ndarray
    w_W: np.ndarray
    feet_W: np.ndarray
    Jc: np.ndarray
    I_G: np.ndarray
    mass: float


@nb.njit(cache=True)
def _fused_state(  # type: ignore[no-untyped-def]
    fn, kernel, q_neutral, q_idx, v_idx, joints, p_W, quat, qd, R, v_W, w_B, mass, q, v, com,
    I_G, com_vel, feet, Jc, w_W,
):  # fmt: skip
    """:func:`model_state` with the compiled kernels in one compiled call, the calls its path
    makes in their order: ``q``, ``v`` (``assemble_qv``), the C++ kernel on them through its C
    entry point (``native.STATE_CALL``: ccrba, the Jacobians, the feet; its arrays' addresses
    made here, in ``run``'s order) and ``w_W = R w_B`` (``np.dot``: the BLAS call of NumPy's
    ``R @ w``). Returns the kernel's status (0, or 1 where Pinocchio threw)."""
    assemble_qv(q_neutral, q_idx, v_idx, joints, p_W, quat, qd, R, v_W, w_B, q, v)
    m = np.empty(1)
    m[0] = mass
    addrs = np.empty(8, dtype=np.int64)
    addrs[0], addrs[1], addrs[2] = q.ctypes.data, v.ctypes.data, m.ctypes.data
    addrs[3], addrs[4], addrs[5] = com.ctypes.data, I_G.ctypes.data, com_vel.ctypes.data
    addrs[6], addrs[7] = feet.ctypes.data, Jc.ctypes.data
    status: int = native.call_kernel(fn, kernel, addrs.ctypes.data)  # type: ignore[call-arg]
    w_W[:] = np.dot(R, w_B)
    return status


#: :func:`_packed_state`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`)
_STATE_PACK = "f1 i1 i1 f1 f1 f1 f1 f2 f1 f2 f2 f1 i1"


@nb.njit(cache=True)
def _packed_state(fn, kernel, P, joints, p_W, quat, qd, R, v_W, w_B, mass):  # type: ignore[no-untyped-def]
    """:func:`_fused_state` on :class:`StateBuffers`' arrays, named by the pack ``P``: the
    model's neutral ``q`` and index arrays, ``q``, ``v``, the mass, ``com``, ``I_G``,
    ``com_vel``, ``feet``, ``Jc``, ``w_W`` and the kernel's addresses of the eight it writes
    or reads (in ``run``'s order), in that order. The same calls in the same order on the same
    kinds of array, so the same bits (tests/test_native.py)."""
    q_neutral, q_idx, v_idx = f1(P, 0), i1(P, 1), i1(P, 2)
    q, v, m, w_W, addrs = f1(P, 3), f1(P, 4), f1(P, 5), f1(P, 11), i1(P, 12)
    assemble_qv(q_neutral, q_idx, v_idx, joints, p_W, quat, qd, R, v_W, w_B, q, v)
    m[0] = mass
    # com, I_G, com_vel, feet and Jc (slots 6-10): written by the kernel through addrs
    status: int = native.call_kernel(fn, kernel, addrs.ctypes.data)  # type: ignore[call-arg]
    scratch.dot_into(R, w_B, w_W)
    return status


class StateBuffers:
    """:func:`model_state` into arrays made once: calling it with a measurement returns the
    same :class:`ModelState` object every tick, its arrays overwritten in place (its ``R`` and
    ``mass`` set anew). Whoever keeps a field past the tick copies it. The controller's own
    tick uses it (:class:`~quadarm.control.wholebody.WholeBodyController`): no eight arrays
    made per tick, and one array of addresses (a pack of thirteen, :mod:`quadarm.packs`) in
    place of the eleven arrays numba unboxed beside the measurement's. Where the compiled
    call does not apply (no kernel, a fixed base, or ``FUSED`` off), it returns
    :func:`model_state`'s fresh state."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.kernel: Any = robot.state_kernel if robot.free_flyer else None  # StateKernel
        self.state: ModelState | None = None
        if self.kernel is None:
            return
        n_feet = len(robot.foot_frame_ids)
        q, v, m, w_W = np.empty(robot.nq), np.empty(robot.nv), np.empty(1), np.empty(3)
        com, com_vel, I_G = np.empty(3), np.empty(3), np.empty((3, 3))
        feet, Jc = np.empty((n_feet, 3)), np.empty((3 * n_feet, robot.nv))
        addrs = np.array(
            [a.ctypes.data for a in (q, v, m, com, I_G, com_vel, feet, Jc)], dtype=np.int64
        )
        self._pack = Pack([
            robot._q_neutral, robot.q_idx, robot.v_idx, q, v, m, com, I_G, com_vel, feet, Jc,
            w_W, addrs,
        ], _STATE_PACK)  # fmt: skip
        self.state = ModelState(q, v, com, com_vel, np.eye(3), w_W, feet, Jc, I_G, 0.0)

    def __call__(self, meas: Measurement) -> ModelState:
        pending = self.pending(meas)
        if pending is None:
            return model_state(self.robot, meas)
        s, call = pending
        run_state(call)
        return s

    def pending(self, meas: Measurement) -> tuple[ModelState, tuple[Any, ...]] | None:
        """The state this tick's call returns (its ``R`` and ``mass`` set, its arrays not yet
        written) and :func:`_packed_state`'s arguments, for a caller that makes that call
        itself, inside its own compiled call (the platform controller's fused tick) or by
        :func:`run_state`, before anything reads the state. None where the call would return
        :func:`model_state`'s fresh state."""
        s, robot, kernel = self.state, self.robot, self.kernel
        if robot.state_kernel is not kernel or kernel is None or s is None or not FUSED:
            return None
        R = meas.R_base_to_world
        mass = robot.total_mass
        s.R = R
        s.mass = mass
        return s, (
            native.STATE_CALL, kernel.address, self._pack.slots, meas.q, meas.p_base_W,
            meas.quat_base_xyzw, meas.qd, R, meas.v_base_W, meas.w_base_B, mass,
        )  # fmt: skip


def run_state(call: tuple[Any, ...]) -> None:
    """:func:`_packed_state` on the arguments :meth:`StateBuffers.pending` gave."""
    if _packed_state(*call) != 0:
        raise SolverError("the model state's Pinocchio kernel failed")


def model_state(robot: RobotModel, meas: Measurement) -> ModelState:
    """Compute every model quantity of the tick with one kinematics pass (``ccrba``'s)."""
    R = meas.R_base_to_world
    kernel = robot.state_kernel
    if kernel is not None and robot.free_flyer and FUSED:  # one compiled call
        n_feet = len(robot.foot_frame_ids)
        q, v, w_W = np.empty(robot.nq), np.empty(robot.nv), np.empty(3)
        com, com_vel, I_G = np.empty(3), np.empty(3), np.empty((3, 3))
        feet, Jc = np.empty((n_feet, 3)), np.empty((3 * n_feet, robot.nv))
        mass = robot.total_mass
        status = _fused_state(
            native.STATE_CALL, kernel.address, robot._q_neutral, robot.q_idx, robot.v_idx,
            meas.q, meas.p_base_W, meas.quat_base_xyzw, meas.qd, R, meas.v_base_W,
            meas.w_base_B, mass, q, v, com, I_G, com_vel, feet, Jc, w_W,
        )  # fmt: skip
        if status != 0:
            raise SolverError("the model state's Pinocchio kernel failed")
        return ModelState(q, v, com, com_vel, R, w_W, feet, Jc, I_G, mass)
    q, v = robot.qv_from(meas)  # q_from and v_from (with Rᵀ v_W) in one call
    if kernel is not None:  # the same Pinocchio calls on the same data, in one C++ call
        n_feet = len(robot.foot_frame_ids)
        com, com_vel, I_G = np.empty(3), np.empty(3), np.empty((3, 3))
        feet, Jc = np.empty((n_feet, 3)), np.empty((3 * n_feet, robot.nv))
        kernel.run(q, v, robot.total_mass, com, I_G, com_vel, feet, Jc)
        return ModelState(q, v, com, com_vel, R, R @ meas.w_base_B, feet, Jc, I_G, robot.total_mass)
    return _model_state_py(robot, meas, R, q, v)


def _model_state_py(
    robot: RobotModel, meas: Measurement, R: np.ndarray, q: np.ndarray, v: np.ndarray
) -> ModelState:
    """:func:`model_state` through Pinocchio's Python bindings: the reference the compiled
    kernel is tested against (tests/test_native.py)."""
    m, d = robot.model, robot.data
    pin.ccrba(m, d, q, v)  # the tick's forward kinematics, CoM and the centroidal inertia
    com = d.com[0].copy()
    I_G = d.Ig.inertia.copy()
    com_vel = d.hg.linear / robot.total_mass  # centroidal momentum: h_lin = m v_com
    # the joint Jacobians from ccrba's placements (no second kinematics pass; the same bits as
    # computeJointJacobians(m, d, q), tests/test_kinematics_passes.py)
    pin.computeJointJacobians(m, d)
    pin.updateFramePlacements(m, d)
    n_feet = len(robot.foot_frame_ids)
    feet = np.empty((n_feet, 3))
    Jc = np.empty((3 * n_feet, robot.nv))
    for k, fid in enumerate(robot.foot_frame_ids):
        feet[k] = d.oMf[fid].translation
    # the feet's world-aligned Jacobians (linear rows) from data.J in one compiled call: the
    # bits of getFrameJacobian(m, d, fid, LOCAL_WORLD_ALIGNED)[:3] (tests/test_frame_jacobian.py)
    frame_jacobians(d.J, feet, robot.foot_columns, 3, Jc)
    return ModelState(
        q=q,
        v=v,
        com_W=com,
        com_vel_W=com_vel,
        R=R,
        w_W=R @ meas.w_base_B,
        feet_W=feet,
        Jc=Jc,
        I_G=I_G,
        mass=robot.total_mass,
    )
