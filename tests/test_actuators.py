"""The hydraulic torque loop against the closed-form second-order step response."""

from __future__ import annotations

import numpy as np
from scipy import signal

from quadarm.sim.actuators import HydraulicTorqueLoop
from quadarm.sim.config import ActuatorConfig


def test_step_response_matches_continuous_system_with_delay() -> None:
    cfg = ActuatorConfig(bandwidth_hz=40.0, zeta=0.7, delay_s=2e-3)
    dt = 1e-3
    loop = HydraulicTorqueLoop(np.array([1e3, 1e3]), dt, cfg)
    n = 200
    out = np.array([loop.update(np.array([10.0, -5.0])).copy() for _ in range(n)])
    w, z = 2 * np.pi * cfg.bandwidth_hz, cfg.zeta
    t = np.arange(1, n + 1) * dt - cfg.delay_s  # output k is at t = (k+1) dt, input delayed
    tp = np.clip(t, 0, None)
    wd = w * np.sqrt(1 - z**2)  # closed-form underdamped step response
    y = 1 - np.exp(-z * w * tp) / np.sqrt(1 - z**2) * np.sin(wd * tp + np.arccos(z))
    y[t <= 0] = 0.0
    # and scipy's response of the same transfer function agrees (its time axis starts at 0)
    _, y_scipy = signal.step(signal.lti([w**2], [1, 2 * z * w, w**2]), T=np.arange(0, 0.1, dt))
    assert np.allclose(y[t >= 0][: y_scipy.size], y_scipy, atol=1e-9)
    assert np.allclose(out[:, 0], 10 * y, atol=1e-6)
    assert np.allclose(out[:, 1], -5 * y, atol=1e-6)
    # overshoot of a ζ = 0.7 second-order system ≈ 4.6 %
    assert 0.04 < out[:, 0].max() / 10 - 1 < 0.05


def test_saturation_at_the_limit_and_ideal_mode() -> None:
    loop = HydraulicTorqueLoop(np.array([50.0]), 1e-3, ActuatorConfig())
    out = [loop.update(np.array([80.0]))[0] for _ in range(300)]
    assert max(out) == 50.0 and out[-1] == 50.0
    ideal = HydraulicTorqueLoop(np.array([50.0]), 1e-3, ActuatorConfig(enabled=False))
    assert ideal.update(np.array([30.0]))[0] == 30.0
    assert ideal.update(np.array([-70.0]))[0] == -50.0


def test_compiled_step_gives_the_numpy_expressions_bits() -> None:
    """The compiled period against the element-wise NumPy expressions it replaced, to the last
    bit: random commands beyond the limits (saturation, the state clipped), with the delay."""
    effort = np.array([150.0, 150.0, 150.0, 80.0, 40.0, 5.0])
    loop = HydraulicTorqueLoop(effort, 1e-3, ActuatorConfig())
    loop.reset(np.linspace(-10.0, 10.0, 6))
    tau, tau_dot = loop.tau.copy(), loop.tau_dot.copy()
    buffer, head = loop._buffer.copy(), 0
    saturated = 0
    rng = np.random.default_rng(4)
    for command in rng.standard_normal((3000, 6)) * 120.0:
        if loop.delay_steps > 0:
            u = buffer[head].copy()
            buffer[head] = command
            head = (head + 1) % loop.delay_steps
        else:
            u = command
        new = loop._a11 * tau + loop._a12 * tau_dot + loop._b1 * u
        tau_dot = loop._a21 * tau + loop._a22 * tau_dot + loop._b2 * u
        tau = np.clip(new, -effort, effort)
        out = loop.update(command)
        assert np.array_equal(out, tau) and np.array_equal(loop.tau_dot, tau_dot)
        saturated += int(np.any(np.abs(tau) == effort))
    assert saturated > 100  # the limits were reached, and left again
