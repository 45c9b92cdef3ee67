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


def test_the_plants_compiled_apply_gives_the_python_paths_bits() -> None:
    """``Plant.apply`` with the hydraulic loop's compiled update-and-write (``apply_into``)
    against the update and NumPy's write into MuJoCo's controls, on two plants fed the same
    commands (saturating ones, and a torque-sensor offset under the loop): the same outputs,
    loop states and controls to the bit; a command of another length takes the Python path
    (which broadcasts it)."""
    from quadarm.sim.plant import Plant

    plants = [Plant(), Plant()]
    plants[1].compiled_apply = False  # the reference: actuator.update, then the write
    rng = np.random.default_rng(3)
    for p in plants:
        p.torque_error = np.linspace(-2.0, 2.0, p.n)
    calls = 0
    apply_into = plants[0].actuator.apply_into

    def counted(*args):  # type: ignore[no-untyped-def]
        nonlocal calls
        done = apply_into(*args)
        calls += int(done)
        return done

    plants[0].actuator.apply_into = counted  # type: ignore[method-assign]
    saturated = 0
    for k in range(500):
        command = rng.normal(0.0, 1.5, plants[0].n) * plants[0].effort
        if k == 250:
            command = np.full(1, 30.0)  # one value for every joint
        got, want = (p.apply(command.copy()) for p in plants)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(plants[0].data.ctrl, plants[1].data.ctrl)
        a, b = plants[0].actuator, plants[1].actuator
        for name in ("tau", "tau_dot", "_buffer", "_head"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
        saturated += int((np.abs(want) == plants[0].effort).any())
    assert calls == 499  # every tick but the broadcast one was the compiled call
    assert saturated > 50  # the limit was reached on many ticks
