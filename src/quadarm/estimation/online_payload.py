"""Eq. (20) on the running robot: the payload estimator fed from each tick's measurement.

It keeps its own model of the robot *without* payload for ``τ_ID`` (the torques the model
predicts to hold the current state), takes the arm's end-effector Jacobian from it, and hands
the 6×6 arm block, the measured arm torques and the trunk orientation to
:class:`~quadarm.estimation.payload.PayloadEstimator` (1 Hz Butterworth on the mass).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from quadarm.errors import ConfigError
from quadarm.estimation.payload import PayloadConfig, PayloadEstimate, PayloadEstimator
from quadarm.interfaces import Measurement
from quadarm.model import native
from quadarm.model.robot_model import RobotModel
from quadarm.robots.description import RobotDescription

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class OnlinePayloadEstimator:
    """Per-tick payload estimate from encoders, torque sensors and the IMU."""

    def __init__(
        self,
        desc: RobotDescription,
        config: PayloadConfig | None = None,
        tare: tuple[float, float] | None = None,
    ) -> None:
        if tare is not None and not (0.0 <= tare[0] < tare[1]):
            raise ConfigError(f"tare window {tare!r} must be 0 ≤ start < end [s]")
        self.tare = tare
        self._clear_tare()
        self.model = RobotModel(desc)  # payload 0: τ_ID is "the arm without payload"
        self.estimator = PayloadEstimator(
            config if config is not None else PayloadConfig(rated_payload_kg=desc.rated_payload_kg)
        )
        self.arm_v = self.model.v_idx[self.model.arm_slice]
        self.arm = self.model.arm_slice
        self.last: PayloadEstimate | None = None
        self._J_B = np.zeros((6, len(self.arm_v)))
        self._zero_a = np.zeros(self.model.nv)  # rnea's joint accelerations (read only)
        self._zero_a.flags.writeable = False
        #: τ_ID and the Jacobian in one compiled call (None: the bindings; model/native.py)
        self.kernel = native.payload_kernel(
            self.model.model, self.model.data, self.model.ee_frame_id, self.arm_v
        )

    def reset(self, mass_kg: float = 0.0) -> None:
        self.estimator.reset(mass_kg)
        self._clear_tare()

    def _clear_tare(self) -> None:
        self.bias_kg = 0.0  # subtracted once the tare window has ended
        self._tare_sum = 0.0
        self._tare_n = 0
        self._tared = False

    @property
    def tared(self) -> bool:
        """Whether the tare's bias is being subtracted."""
        return self._tared

    def update(self, _robot: RobotModel, meas: Measurement) -> float:
        """New filtered estimate [kg] (the controller's model is updated by the caller)."""
        r = self.model
        R = meas.R_base_to_world
        q, v = r.qv_from(meas)  # q_from and v_from (with Rᵀ v_W) in one call
        if self.kernel is not None:  # the same Pinocchio calls, in one C++ call
            tau_id, J_W = np.empty(len(self.arm_v)), np.empty((6, len(self.arm_v)))
            self.kernel.run(q, v, tau_id, J_W)
        else:
            tau_id = pin.rnea(r.model, r.data, q, v, self._zero_a)[self.arm_v]
            pin.computeJointJacobians(r.model, r.data, q)
            pin.updateFramePlacements(r.model, r.data)
            # the arm's columns, C-ordered (take: a third of fancy indexing's cost, whose
            # result is F-ordered and would make the compiled products copy their rows first)
            J_W = pin.getFrameJacobian(r.model, r.data, r.ee_frame_id, LWA).take(self.arm_v, axis=1)
        # the arm-base-frame Jacobian (into _J_B), eq. (20) and its filter
        self.last = self.estimator.update_world(
            J_W[:3], J_W[3:], R, tau_id, meas.tau[self.arm], self._J_B
        )
        mass = float(self.last.mass_kg)
        if self.tare is not None and not self._tared:
            if meas.t >= self.tare[1] and self._tare_n > 0:
                self.bias_kg = self._tare_sum / self._tare_n
                self._tared = True
            elif meas.t >= self.tare[0]:
                self._tare_sum += mass
                self._tare_n += 1
        return mass - self.bias_kg
