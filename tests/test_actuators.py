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
