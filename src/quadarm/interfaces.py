"""The values that cross layers, and the roles that produce and consume them.

Everything the plant hands the controller, the controller hands the plant, the planner hands the
controller and the plant hands the metrics is defined here, in one module both sides import:

* :class:`Measurement` — what the robot's sensors give at one tick (plant or real robot);
* :class:`GroundTruth` — plant quantities no sensor gives, for metrics only;
* :class:`Reference` — what the controllers should do at one tick (planner → controller);
* :class:`ControlOutput` — torque commands and the diagnostics a run logs.

Joint vectors are in *actuated order* (legs LF RF LH RH × HAA HFE KFE, then the arm joints in
chain order); their lengths come from the robot description (``n_leg_joints``, ``n_arm``).

The roles are :class:`typing.Protocol` classes: a new leg controller, arm controller, estimator
or reference source is any class with these methods, nothing to inherit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:  # imported for annotations only: no import cycle at run time
    from quadarm.control.platform import PlatformOutput
    from quadarm.control.state import ModelState
    from quadarm.model.robot_model import RobotModel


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
    feet_W: np.ndarray  # (n_legs, 3) foot centres
    payload_kg: float
    trunk_on_ground: bool | None  # None: not checked at this tick (Plant.ground_truth)


@dataclass
class Reference:
    """What the controllers should do at one tick.

    Attributes:
        com_W, com_vel_W: desired whole-body CoM position [m] and velocity [m/s].
        R_base_W: desired R_base_to_world; w_base_W: desired angular velocity [rad/s].
        arm_q, arm_qd, arm_qdd: desired arm joint angles [rad], rates, accelerations.
        stance: which legs (LF RF LH RH) are in stance.
        feet_W: desired foot positions (n_legs, 3) [m]: the stance foot holds, swing targets.
        feet_vel_W: desired foot velocities (n_legs, 3) [m/s].
        feet_acc_W: desired foot accelerations (n_legs, 3) [m/s²] (swing feet; ``None``: not
            given, and the platform controller adds no swing inertia feed-forward).
        hand_contact: the hand is a contact of the GRF QP this tick (a fifth limb, see
            :mod:`quadarm.control.hand_contact`); default False (the paper's four feet).
        hand_f_max_N: upper bound of the hand's normal force this tick [N] (a planner ramps it
            to load the hand gradually); ``None``: the controller's own bound.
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
    feet_acc_W: np.ndarray | None = None
    hand_contact: bool = False
    hand_f_max_N: float | None = None


@dataclass
class ControlOutput:
    """Torque commands (actuated order) and the diagnostics a run logs."""

    tau: np.ndarray
    forces_W: np.ndarray  # (n_legs, 3) desired GRFs, zero for swing legs
    qp_ok: bool = True
    qp_fallback: bool = False
    qp_time_s: float = 0.0
    cone_margin_N: float = np.nan
    com_W: np.ndarray = field(default_factory=lambda: np.zeros(3))


# ---------------------------------------------------------------------------- roles


@runtime_checkable
class LegController(Protocol):
    """Torques of the leg joints from the model state (the platform controller's role).

    The whole-body controller hands the same ``ModelState`` every tick, its arrays overwritten
    in place (:class:`~quadarm.control.state.StateBuffers`): copy what is kept past the tick."""

    def reset(self, q_legs: np.ndarray) -> None: ...

    def compute(
        self, s: ModelState, ref: Reference, q_legs: np.ndarray, qd_legs: np.ndarray
    ) -> PlatformOutput: ...


@runtime_checkable
class ArmController(Protocol):
    """Torques of the arm joints from their measured state and the previous measured torques."""

    def reset(self, q: np.ndarray, tau0: np.ndarray) -> None: ...

    def compute(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        tau_prev: np.ndarray,
        q_des: np.ndarray,
        qd_des: np.ndarray,
        qdd_des: np.ndarray,
    ) -> np.ndarray: ...


@runtime_checkable
class PayloadEstimatorRole(Protocol):
    """A payload mass estimate [kg] from each tick's measurement (eq. 20 or another method)."""

    def reset(self, mass_kg: float = 0.0) -> None: ...

    def update(self, robot: RobotModel, meas: Measurement) -> float: ...


@runtime_checkable
class BaseStateEstimator(Protocol):
    """The trunk's pose and velocity from proprioception: returns the measurement with
    ``p_base_W``, ``quat_base_xyzw``, ``R_base_to_world``, ``v_base_W`` replaced by estimates."""

    def reset(self, meas: Measurement) -> None: ...

    def update(self, meas: Measurement) -> Measurement: ...


@runtime_checkable
class ReferenceSource(Protocol):
    """``(t, measurement) → Reference``: a planner or a fixed pose."""

    def __call__(self, t: float, meas: Measurement) -> Reference: ...


# ---------------------------------------------------------------------------- sensor values
# (added for the real-sensor world: what an IMU gives, and a measurement that carries it)


@dataclass
class ImuSample:
    """One IMU sample in the IMU frame (the trunk frame: the IMU sits at the trunk origin).

    The sample describes the last physics step ``[t − dt, t]``, as an integrating IMU's
    delta-angle / delta-velocity output divided by ``dt`` does: ``gyro_B`` is the angular rate
    the trunk turned with over the step, ``acc_B`` the specific force ``Rᵀ(a − g)`` over it.

    Attributes:
        t: time at the end of the step the sample describes [s].
        dt: the step [s].
        gyro_B: measured angular rate [rad/s] (biases and noise included).
        acc_B: measured specific force [m/s²] (at rest and level: ``(0, 0, +9.81)``).
    """

    t: float
    dt: float
    gyro_B: np.ndarray
    acc_B: np.ndarray


@dataclass
class ImuMeasurement(Measurement):
    """A :class:`Measurement` from real sensors plus the raw IMU sample a base-state estimator
    needs. Before an estimator fills them, ``p_base_W``, ``v_base_W``, ``quat_base_xyzw`` and
    ``R_base_to_world`` are NaN (no sensor gives them) and ``w_base_B`` is the raw gyro."""

    imu: ImuSample


__all__ = [
    "ArmController",
    "BaseStateEstimator",
    "ControlOutput",
    "GroundTruth",
    "ImuMeasurement",
    "ImuSample",
    "LegController",
    "Measurement",
    "PayloadEstimatorRole",
    "Reference",
    "ReferenceSource",
]
