"""The one mapping between Pinocchio's and MuJoCo's state conventions.

=========  ==========================================  ==========================================
quantity   Pinocchio (controller model)                 MuJoCo (plant)
=========  ==========================================  ==========================================
q base     p_W (3), quaternion **x y z w** (4)          p_W (3), quaternion **w x y z** (4)
v base     v_B linear (3, trunk frame), ω_B (3)         v_W linear (3, *world* frame), ω_B (3)
joints     Pinocchio tree order (alphabetical here)     URDF body order
=========  ==========================================  ==========================================

Joint indices are matched by *name*, never by position. The base linear velocity conversion is
``v_B = R_base_to_worldᵀ v_W``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from quadarm.model.robot_model import RobotModel


def quat_wxyz_to_xyzw(quat: np.ndarray) -> np.ndarray:
    return np.array([quat[1], quat[2], quat[3], quat[0]])


def quat_xyzw_to_wxyz(quat: np.ndarray) -> np.ndarray:
    return np.array([quat[3], quat[0], quat[1], quat[2]])


def quat_to_matrix_wxyz(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return mat.reshape(3, 3)


class StateMap:
    """Index arrays and conversions between a :class:`RobotModel` and a MuJoCo model."""

    def __init__(self, robot: RobotModel, mj_model: mujoco.MjModel) -> None:
        names = robot.desc.actuated_joints
        self.names = names
        jids = [mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
        if min(jids) < 0:
            missing = [n for n, j in zip(names, jids, strict=True) if j < 0]
            raise KeyError(f"joints missing in the MuJoCo model: {missing}")
        #: MuJoCo qpos / qvel indices of the actuated joints, in actuated order.
        self.mj_q_idx = np.array([mj_model.jnt_qposadr[j] for j in jids])
        self.mj_v_idx = np.array([mj_model.jnt_dofadr[j] for j in jids])
        aids = [mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names]
        #: MuJoCo actuator indices, in actuated order.
        self.mj_u_idx = np.array(aids)
        self.pin_q_idx = robot.q_idx
        self.pin_v_idx = robot.v_idx
        self.nq_pin, self.nv_pin = robot.nq, robot.nv
        self.nq_mj, self.nv_mj = mj_model.nq, mj_model.nv

    # Pinocchio <- MuJoCo ------------------------------------------------------
    def q_pin_from_mj(self, qpos: np.ndarray) -> np.ndarray:
        q = np.zeros(self.nq_pin)
        q[:3] = qpos[:3]
        q[3:7] = quat_wxyz_to_xyzw(qpos[3:7])
        q[self.pin_q_idx] = qpos[self.mj_q_idx]
        return q

    def v_pin_from_mj(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        v = np.zeros(self.nv_pin)
        R = quat_to_matrix_wxyz(qpos[3:7])
        v[:3] = R.T @ qvel[:3]
        v[3:6] = qvel[3:6]
        v[self.pin_v_idx] = qvel[self.mj_v_idx]
        return v

    # MuJoCo <- Pinocchio ------------------------------------------------------
    def qpos_mj_from_pin(self, q: np.ndarray) -> np.ndarray:
        qpos = np.zeros(self.nq_mj)
        qpos[:3] = q[:3]
        qpos[3:7] = quat_xyzw_to_wxyz(q[3:7])
        qpos[self.mj_q_idx] = q[self.pin_q_idx]
        return qpos

    def qvel_mj_from_pin(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        qvel = np.zeros(self.nv_mj)
        R = quat_to_matrix_wxyz(quat_xyzw_to_wxyz(q[3:7]))
        qvel[:3] = R @ v[:3]
        qvel[3:6] = v[3:6]
        qvel[self.mj_v_idx] = v[self.pin_v_idx]
        return qvel

    def velocity_transform(self, q: np.ndarray) -> np.ndarray:
        """T with ``v_pin = T · qvel_mj`` (nv_pin × nv_mj), at Pinocchio configuration ``q``."""
        T = np.zeros((self.nv_pin, self.nv_mj))
        R = quat_to_matrix_wxyz(quat_xyzw_to_wxyz(q[3:7]))
        T[:3, :3] = R.T
        T[3:6, 3:6] = np.eye(3)
        T[self.pin_v_idx, self.mj_v_idx] = 1.0
        return T
