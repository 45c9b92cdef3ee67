"""Small value objects between planner, estimators and controllers (SI units, world frame W)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Reference:
    """What the controllers should do at one tick.

    Attributes:
        com_W, com_vel_W: desired whole-body CoM position [m] and velocity [m/s].
        R_base_W: desired R_base_to_world; w_base_W: desired angular velocity [rad/s].
        arm_q, arm_qd, arm_qdd: desired arm joint angles [rad], rates, accelerations.
        stance: which legs (LF RF LH RH) are in stance.
        feet_W: desired foot positions (4, 3) [m]: the stance foot holds, swing targets.
        feet_vel_W: desired foot velocities (4, 3) [m/s].
    """

    com_W: np.ndarray
    com_vel_W: np.ndarray
    R_base_W: np.ndarray
    w_base_W: np.ndarray
    arm_q: np.ndarray
    arm_qd: np.ndarray
    arm_qdd: np.ndarray
    stance: np.ndarray = field(default_factory=lambda: np.ones(4, dtype=bool))
    feet_W: np.ndarray | None = None
    feet_vel_W: np.ndarray | None = None


@dataclass
class ControlOutput:
    """Torque commands (actuated order) and the diagnostics a run logs."""

    tau: np.ndarray
    forces_W: np.ndarray  # (4, 3) desired GRFs, zero for swing legs
    qp_ok: bool = True
    qp_fallback: bool = False
    qp_time_s: float = 0.0
    cone_margin_N: float = np.nan
    com_W: np.ndarray = field(default_factory=lambda: np.zeros(3))
