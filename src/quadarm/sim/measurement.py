"""Value objects between the plant and the controller. Joint vectors are in actuated order."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Measurement:
    """What the robot's sensors give at one tick (noise included when the plant adds it).

    Attributes:
        t: time [s].
        q, qd: joint angles [rad] and rates [rad/s] (encoders), actuated order.
        tau: measured joint torques [Nm] (torque sensors: actuator output), actuated order.
        p_base_W: trunk origin in the world frame [m] (ground truth or an estimate).
        quat_base_xyzw: trunk orientation (IMU), quaternion x y z w.
        R_base_to_world: the same orientation as a matrix.
        v_base_W: trunk linear velocity in the world frame [m/s].
        w_base_B: trunk angular velocity in the trunk frame [rad/s] (gyro).
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    p_base_W: np.ndarray
    quat_base_xyzw: np.ndarray
    R_base_to_world: np.ndarray
    v_base_W: np.ndarray
    w_base_B: np.ndarray


@dataclass
class GroundTruth:
    """Plant quantities no sensor gives, for metrics: whole-body CoM, contacts, payload."""

    t: float
    com_W: np.ndarray
    p_base_W: np.ndarray
    R_base_to_world: np.ndarray
    feet_W: np.ndarray  # (4, 3) foot centres
    payload_kg: float
    trunk_on_ground: bool
