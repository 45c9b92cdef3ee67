"""The hydraulic joint-torque loop of the plant, vectorised over joints.

Each joint's torque follows a second-order low-pass of the commanded torque, delayed by a
transport delay and saturated at the joint's torque limit (``hyarm-parameters.md``):

    τ̈ = ω² (u(t − d) − τ) − 2 ζ ω τ̇,   ω = 2π f_bw,   τ_out = clip(τ, −τ_max, τ_max)

The continuous system is discretised exactly for a zero-order-hold input (matrix exponential,
computed once), so the response does not depend on the period beyond sampling.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from quadarm.sim.config import ActuatorConfig


class HydraulicTorqueLoop:
    """Second-order torque loop with delay and saturation for ``n`` joints.

    Args:
        effort: torque limits per joint [Nm] (n,).
        dt: update period [s].
        config: bandwidth, damping and delay; ``enabled=False``: ideal (saturating) actuator.
    """

    def __init__(self, effort: np.ndarray, dt: float, config: ActuatorConfig) -> None:
        self.effort = np.asarray(effort, dtype=float)
        self.n = self.effort.size
        self.dt = dt
        self.config = config
        w = 2 * np.pi * config.bandwidth_hz
        A = np.array([[0.0, 1.0], [-(w**2), -2 * config.zeta * w]])
        B = np.array([0.0, w**2])
        big = np.zeros((3, 3))
        big[:2, :2] = A * dt
        big[:2, 2] = B * dt
        E = expm(big)
        self._a11, self._a12, self._b1 = E[0, 0], E[0, 1], E[0, 2]
        self._a21, self._a22, self._b2 = E[1, 0], E[1, 1], E[1, 2]
        self.delay_steps = round(config.delay_s / dt) if config.enabled else 0
        self._buffer = np.zeros((max(self.delay_steps, 1), self.n))
        self._head = 0
        self.tau = np.zeros(self.n)
        self.tau_dot = np.zeros(self.n)
        self.output = np.zeros(self.n)

    def reset(self, tau0: np.ndarray | None = None) -> None:
        """Steady state at ``tau0`` (commanded = output)."""
        t0 = np.zeros(self.n) if tau0 is None else np.asarray(tau0, dtype=float)
        self._buffer[:] = t0
        self.tau[:] = t0
        self.tau_dot[:] = 0.0
        self.output[:] = np.clip(t0, -self.effort, self.effort)

    def update(self, command: np.ndarray) -> np.ndarray:
        """Advance one period with the new command [Nm]; returns the saturated output torque."""
        if not self.config.enabled:
            np.clip(command, -self.effort, self.effort, out=self.output)
            return self.output
        if self.delay_steps > 0:
            u = self._buffer[self._head].copy()
            self._buffer[self._head] = command
            self._head = (self._head + 1) % self.delay_steps
        else:
            u = command
        tau = self._a11 * self.tau + self._a12 * self.tau_dot + self._b1 * u
        self.tau_dot = self._a21 * self.tau + self._a22 * self.tau_dot + self._b2 * u
        # the pressure limit saturates the torque itself: clip the state too (no wind-up)
        np.clip(tau, -self.effort, self.effort, out=self.tau)
        self.output[:] = self.tau
        return self.output
