"""The hand as a fifth contact of the GRF QP (beyond the paper; Section VII's "fifth leg").

When the reference puts the hand in contact (``Reference.hand_contact``), the platform
controller appends it to the stance feet (:func:`~quadarm.control.contacts.append_contact`)
with its own friction pyramid and normal-force bounds (:class:`HandContactConfig`, eq. 6's
blocks) and gives it an :class:`~quadarm.control.grf_constraints.ArmTorqueLimits` block:
``τ_arm = g_arm − J_handᵀ f_hand`` within ``±torque_limit_ratio · effort`` of the arm joints,
with ``g_arm`` the arm's gravity torques and ``J_hand`` (3 × n_arm) the arm columns of the
end-effector Jacobian (world-aligned). The QP of eqs. (5)–(6) then distributes the trunk's
wrench over the stance feet and the hand. The hand's force maps to the arm joints as eq. (7)
maps the feet's to the legs, ``τ_ff,arm = −J_handᵀ f_hand`` (:func:`hand_jacobian` gives the
rows; the whole-body controller adds the torque beside the TDE term).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from quadarm.errors import ConfigError, check_range
from quadarm.model.robot_model import RobotModel


@dataclass(frozen=True)
class HandContactConfig:
    """The hand contact's limits in the GRF QP.

    Attributes:
        mu: friction coefficient of the hand's square pyramid [-]. Default 0.5: below the feet's
            0.6, since the hand's tip is a hard capsule, not a rubber foot.
        f_min: lower bound of the hand's normal force [N] (default 0: the QP may unload it).
        f_max: upper bound of the hand's normal force [N] (default 300 N; the arm torque block
            below limits it further where the pose needs, ≈ 300–550 N for HyArm's hand on the
            ground 0.8–1.0 m ahead of the trunk).
        torque_limit_ratio: the arm joints' torques ``g_arm − J_handᵀ f_hand`` stay within this
            fraction of their limits (as the legs' ``PlatformConfig.torque_limit_ratio``).
        tip_E: centre of the hand's tip sphere in the end-effector frame [m] (default: the
            end-effector origin); the contact point is ``tip − tip_radius_m · z_W`` (flat floor).
        tip_radius_m: radius of the hand's tip sphere [m] (default 0: a point).
    """

    mu: float = 0.5
    f_min: float = 0.0
    f_max: float = 300.0
    torque_limit_ratio: float = 0.9
    tip_E: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tip_radius_m: float = 0.0

    def __post_init__(self) -> None:
        check_range("hand mu", self.mu, 1e-3, 2.0)
        check_range("hand f_min", self.f_min, 0.0, 1e4, "N")
        if not self.f_min < self.f_max < 1e5:
            raise ConfigError(
                f"hand f_max={self.f_max!r} N is out of range; valid: f_min={self.f_min} N < "
                "f_max < 1e5 N"
            )
        check_range("hand torque_limit_ratio", self.torque_limit_ratio, 0.1, 1.0)
        if len(self.tip_E) != 3:
            raise ConfigError(f"hand tip_E={self.tip_E!r}; valid: 3 numbers [m]")
        check_range("hand tip_radius_m", self.tip_radius_m, 0.0, 0.5, "m")


def hand_jacobian(
    robot: RobotModel, config: HandContactConfig | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The hand's contact point ``p_W`` (3,) [m] on a flat floor and the Jacobian (3, nv)
    [m/rad] of the hand-fixed point that is there now, world-aligned, from the model's data of
    this tick (after :func:`~quadarm.control.state.model_state`, which computed the joint
    Jacobians and frame placements): ``p = p_ee + R_ee tip_E − r z_W`` and
    ``J_p = J_v − [p − p_ee]× J_ω``."""
    m, d = robot.model, robot.data
    fid = robot.ee_frame_id
    J6 = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    T = d.oMf[fid]
    p_ee = T.translation
    if config is None or (config.tip_radius_m == 0.0 and not any(config.tip_E)):
        return p_ee.copy(), J6[:3]
    r = T.rotation @ np.asarray(config.tip_E) - np.array([0.0, 0.0, config.tip_radius_m])
    rx = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    return p_ee + r, J6[:3] - rx @ J6[3:]
