"""Static standing torques: can the legs hold the robot (and a payload) at its home pose?"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from quadarm.robots.description import RobotDescription

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def standing_torque_ratios(desc: RobotDescription, payload_kg: float) -> dict[str, float]:
    """|τ| / limit of each leg joint standing still at home with ``payload_kg`` at the hand.

    The feet share the weight as the minimum-norm force distribution that balances gravity
    about the CoM (the GRF QP's static solution), and ``τ = g(q) − J_cᵀ f`` (eq. 7).
    """
    robot, q, com = _at_home(desc, payload_kg)
    m, d = robot.model, robot.data
    feet = robot.foot_positions(q)
    Jc = robot.foot_jacobians(q)
    g = pin.computeGeneralizedGravity(m, d, q)
    weight = robot.total_mass * 9.81
    # A f = (0, 0, W, 0, 0, 0): forces (z only) whose moments about the CoM vanish
    r = feet - com
    A = np.vstack([np.ones(len(feet)), r[:, 1], r[:, 0]])
    fz = np.linalg.lstsq(A, np.array([weight, 0.0, 0.0]), rcond=None)[0]
    f = np.zeros((len(feet), 3))
    f[:, 2] = fz
    tau = (g - Jc.T @ f.ravel())[robot.v_idx]
    names = desc.actuated_joints[: desc.n_leg_joints]
    effort = robot.effort[: desc.n_leg_joints]
    ratio = np.abs(tau[: desc.n_leg_joints]) / effort
    return {n: float(r) for n, r in zip(names, ratio, strict=True)}


def standing_com_margin(desc: RobotDescription, payload_kg: float) -> float:
    """Signed distance [m] of the CoM's ground projection inside the feet's support polygon at
    home with ``payload_kg`` at the hand (negative: outside, the robot tips over)."""
    from quadarm.planning.support import stability_margin

    robot, q, com = _at_home(desc, payload_kg)
    return stability_margin(com[:2], robot.foot_positions(q)[:, :2])


def _at_home(desc: RobotDescription, payload_kg: float) -> tuple[Any, np.ndarray, np.ndarray]:
    """The robot's model with ``payload_kg`` at the hand, its home configuration and CoM."""
    from quadarm.model.robot_model import RobotModel

    robot = RobotModel(desc)
    robot.set_payload(min(payload_kg, robot.max_payload_kg))
    q = robot.home_q()
    com, _ = robot.com(q)
    return robot, q, com
