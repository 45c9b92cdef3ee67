"""The control framework of Fig. 6: platform controller for the legs + arm controller, with the
payload estimate fed back into the model the platform balances (arm and legs as one system)."""

from __future__ import annotations

from typing import Any

import numpy as np

from quadarm.control.state import ModelState, StateBuffers
from quadarm.errors import ConfigError
from quadarm.interfaces import (
    ArmController,
    ControlOutput,
    LegController,
    Measurement,
    PayloadEstimatorRole,
    Reference,
)
from quadarm.model.robot_model import RobotModel


class WholeBodyController:
    """One tick: model state → (payload estimate) → leg torques and arm torques.

    Args:
        robot: the controller's model (its payload point mass is the current estimate).
        platform: leg controller (:class:`PlatformController` or the :class:`JointPdStance`
            baseline).
        arm: arm controller.
        payload_estimator: optional; when given its estimate updates ``robot``'s payload every
            tick, so the CoM, the total mass and the inverse dynamics include it.
    """

    def __init__(
        self,
        robot: RobotModel,
        platform: LegController,
        arm: ArmController,
        payload_estimator: PayloadEstimatorRole | None = None,
    ) -> None:
        n = getattr(arm, "n", robot.desc.n_arm)
        if n != robot.desc.n_arm:
            raise ConfigError(
                f"the arm controller has m_bar for {n} joints; valid: {robot.desc.n_arm} "
                f"(the joints of {robot.desc.arm_title})"
            )
        self.robot = robot
        self.platform = platform
        self.arm = arm
        self.payload_estimator = payload_estimator
        self.legs = robot.leg_slice
        self.arm_sl = robot.arm_slice
        self.payload_estimate_kg = 0.0
        #: the last tick's model state: its arrays are this controller's buffers, overwritten
        #: every tick (:class:`~quadarm.control.state.StateBuffers`; copy what is kept)
        self.state: ModelState | None = None
        self.model_state = StateBuffers(robot)
        #: whether the platform controller makes the model state's call (``compute``'s
        #: ``state``: :class:`~quadarm.control.platform.PlatformController`, inside its fused
        #: tick's compiled call); False: the state first, then the platform (the reference)
        self.state_in_platform = bool(getattr(platform, "takes_state_call", False))
        #: The hand's GRF-QP force of the last tick [N] on the robot, W (None: not a contact).
        self.hand_force_W: np.ndarray | None = None
        self._tau_arm_ff: np.ndarray | None = None  # the arm's feed-forward of the last tick

    def reset(self, meas: Measurement) -> None:
        self.platform.reset(meas.q[self.legs])
        self.arm.reset(meas.q[self.arm_sl], meas.tau[self.arm_sl])
        self.hand_force_W = None
        self._tau_arm_ff = None

    def update_payload(self, mass_kg: float) -> None:
        """Use an estimate [kg]; the model takes it clipped to its valid range."""
        self.payload_estimate_kg = float(mass_kg)
        # min/max on floats: np.clip's value for a float (NaN passes through to set_payload's
        # check either way), without its ≈ 5 µs of dispatch
        self.robot.set_payload(min(max(float(mass_kg), 0.0), self.robot.max_payload_kg))

    def tick_state(self, meas: Measurement) -> tuple[ModelState, tuple[Any, ...] | None]:
        """This tick's model state and, where the platform makes its call
        (``state_in_platform``), that call's arguments (then the state's arrays are written
        by the platform's call); otherwise the state computed, and None."""
        pending = self.model_state.pending(meas) if self.state_in_platform else None
        return (self.model_state(meas), None) if pending is None else pending

    def platform_compute(
        self, s: ModelState, ref: Reference, meas: Measurement, call: tuple[Any, ...] | None
    ) -> Any:
        """The platform controller's output for the state ``s`` (and its pending ``call``,
        :meth:`tick_state`)."""
        q, qd = meas.q[self.legs], meas.qd[self.legs]
        if call is None:
            return self.platform.compute(s, ref, q, qd)
        return self.platform.compute(s, ref, q, qd, call)  # type: ignore[call-arg]

    def compute(self, meas: Measurement, ref: Reference) -> ControlOutput:
        if self.payload_estimator is not None:
            est = self.payload_estimator.update(self.robot, meas)
            self.update_payload(est)
        s, call = self.tick_state(meas)
        self.state = s
        return self.finish(meas, ref, s, self.platform_compute(s, ref, meas, call))

    def finish(self, meas: Measurement, ref: Reference, s: ModelState, legs: Any) -> ControlOutput:
        """:meth:`compute` after the platform controller's output ``legs`` for the model state
        ``s``: the arm's torques and the tick's output."""
        a = self.arm_sl
        tau_prev = meas.tau[a]
        if self._tau_arm_ff is not None:
            # the hand's feed-forward is known: the TDE's estimate (eq. 19) leaves it out, so it
            # is neither counted twice nor turned into a joint acceleration
            tau_prev = tau_prev - self._tau_arm_ff
        tau_arm = self.arm.compute(
            meas.q[a], meas.qd[a], tau_prev, ref.arm_q, ref.arm_qd, ref.arm_qdd
        )
        tau_ff = getattr(legs, "tau_arm_ff", None)
        if tau_ff is not None:
            tau_arm = tau_arm + tau_ff  # −J_handᵀ f_hand beside the TDE term
        self._tau_arm_ff = tau_ff
        self.hand_force_W = getattr(legs, "hand_force_W", None)
        return control_output(legs, tau_arm, s)


def control_output(legs: Any, tau_arm: np.ndarray, s: ModelState) -> ControlOutput:
    """The tick's :class:`ControlOutput` from the platform's output ``legs``, the arm's
    torques and the model state (its CoM copied: the state's buffer is the next tick's)."""
    sol = legs.solution
    # positional, in the fields' order (interfaces.py): keywords cost ≈ 0.4 µs more a call
    return ControlOutput(
        np.concatenate([legs.tau_legs, tau_arm]),  # tau
        legs.forces_W,  # forces_W
        True if sol is None else sol.ok,  # qp_ok
        False if sol is None else sol.fallback_used,  # qp_fallback
        0.0 if sol is None else sol.solve_time_s,  # qp_time_s
        np.nan if sol is None else sol.min_cone_margin,  # cone_margin_N
        s.com_W.copy(),  # com_W
    )
