"""The controller's view of the robot state, assembled once per tick from a Measurement."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from quadarm.interfaces import Measurement
from quadarm.model.frame_jacobian import frame_jacobians
from quadarm.model.robot_model import RobotModel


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


def model_state(robot: RobotModel, meas: Measurement) -> ModelState:
    """Compute every model quantity of the tick with one kinematics pass (``ccrba``'s)."""
    R = meas.R_base_to_world
    q, v = robot.qv_from(meas)  # q_from and v_from (with Rᵀ v_W) in one call
    kernel = robot.state_kernel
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
