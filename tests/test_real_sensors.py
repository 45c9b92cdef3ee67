"""Real sensors read off the plant (quadarm.sim.sensors): encoder quantisation, joint rates
against scipy, torque offsets and noise, the IMU's true values, delay and seeds."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy import signal

from conftest import desc
from quadarm.errors import ConfigError, UnknownNameError
from quadarm.sim.config import PlantConfig
from quadarm.sim.plant import Plant
from quadarm.sim.sensors import RealSensorConfig, RealSensors, torque_sensor_scale

TICKS = 300


@functools.cache
def _plant() -> Plant:
    return Plant(desc(), PlantConfig(meshes=False))


def _record(*configs: RealSensorConfig) -> tuple[list[list], np.ndarray, np.ndarray, list]:
    """Zero torques for TICKS ticks (the legs fold: every joint moves); readings of each
    sensor set, the true angles (n_ticks, n), the actuator torques and (v, R) before steps."""
    plant = _plant()
    plant.reset()
    sensors = [RealSensors(plant, c) for c in configs]
    out: list[list] = [[] for _ in configs]
    q_true, tau_true, states = [], [], []
    zero = np.zeros(plant.n)
    for _ in range(TICKS):
        plant.apply(zero)
        states.append(
            (plant.data.qvel[:3].copy(), plant.data.xmat[plant.trunk_id].reshape(3, 3).copy())
        )
        plant.step()
        q_true.append(plant.data.qpos[plant.map.mj_q_idx].copy())
        tau_true.append(plant.actuator.output - plant.torque_error)  # the joints' torque
        for s, o in zip(sensors, out, strict=True):
            o.append(s.measure(plant))
    return out, np.array(q_true), np.array(tau_true), states


def test_encoders_are_quantised_and_rates_are_the_filtered_differences() -> None:
    cfg = RealSensorConfig(counts_per_rev=4096, velocity_cutoff_hz=50.0, seed=1)
    (reads,), q_true, _, _ = _record(cfg)
    step = 2 * np.pi / 4096
    q = np.array([m.q for m in reads])
    np.testing.assert_allclose(q / step, np.round(q / step), atol=1e-9)  # whole counts
    assert np.abs(q - q_true).max() <= step / 2 + 1e-12
    assert np.ptp(q_true, axis=0).min() > 10 * step  # every joint moved
    # joint rates: scipy's lfilter of butter(2, 50 Hz) on the backward differences
    q0 = np.round(_plant().robot.joints_of(_plant().robot.home_q()) / step) * step
    raw = np.diff(np.vstack([q0, q]), axis=0) / 1e-3
    b, a = signal.butter(2, 50.0, btype="low", fs=1000.0)
    expected = signal.lfilter(b, a, raw, axis=0)
    np.testing.assert_allclose(np.array([m.qd for m in reads]), expected, rtol=1e-9, atol=1e-9)


def test_torque_sensors_have_a_constant_offset_and_white_noise() -> None:
    cfg = RealSensorConfig(torque_noise_std_legs_nm=0.5, torque_offset_std_legs_nm=2.0, seed=2)
    plant = _plant()
    (reads,), _, tau_true, _ = _record(cfg)
    err = np.array([m.tau for m in reads]) - tau_true
    offset = RealSensors(plant, cfg).torque_offset  # the same seed draws the same offsets
    np.testing.assert_allclose(err.mean(axis=0), offset, atol=4 * 0.5 / np.sqrt(TICKS))
    np.testing.assert_allclose((err - offset)[:, :12].std(), 0.5, rtol=0.1)
    # the torque loop is closed on the reading: the joint is off by −offset, the reading
    # follows the loop's output
    np.testing.assert_array_equal(plant.torque_error, offset)


def test_offset_in_the_reading_only_when_the_loop_tracks_the_true_torque() -> None:
    cfg = RealSensorConfig(
        torque_noise_std_legs_nm=0.5, torque_offset_std_legs_nm=2.0, seed=2,
        torque_loop_on_sensor=False,
    )  # fmt: skip
    plant = _plant()
    (reads,), _, tau_true, _ = _record(cfg)
    assert not plant.torque_error.any()
    err = np.array([m.tau for m in reads]) - tau_true
    offset = RealSensors(plant, cfg).torque_offset
    np.testing.assert_allclose(err.mean(axis=0), offset, atol=4 * 0.5 / np.sqrt(TICKS))


def test_imu_true_values_are_the_plants() -> None:
    """Perfect IMU: gyro = the trunk rate the step integrated with; acc = Rᵀ(Δv/dt − g)."""
    (reads,), _, _, states = _record(RealSensorConfig.ideal())
    plant = _plant()
    assert np.all(np.isnan(reads[-1].p_base_W)) and np.all(np.isnan(reads[-1].R_base_to_world))
    v_next = [s[0] for s in states[1:]] + [plant.data.qvel[:3].copy()]
    g = np.array([0.0, 0.0, -9.81])
    errs = []
    for k in range(10, TICKS):
        v, R = states[k]
        acc = R.T @ ((v_next[k] - v) / plant.dt - g)
        # the accelerometer reads the step's acceleration (qacc); the step's velocity change
        # integrates the joints' damping implicitly, which differs most just after the folding
        # legs strike the floor: measured up to 0.044 m/s² at 4.5 m/s² (1 %) and 0.11 m/s² at
        # an impact's 190 m/s², median 0.004 m/s²; a frame or sign error would be metres per s²
        err = np.abs(reads[k].imu.acc_B - acc).max()
        assert err <= 0.02 + 0.01 * np.linalg.norm(acc), (k, err)
        errs.append(err)
    assert np.median(errs) <= 0.01
    np.testing.assert_array_equal(reads[-1].imu.gyro_B, plant.data.qvel[3:6])
    np.testing.assert_array_equal(reads[-1].w_base_B, reads[-1].imu.gyro_B)


def test_delay_and_seeds() -> None:
    base = RealSensorConfig(seed=4)
    (a, b, c, d), _, _, _ = _record(
        base,
        RealSensorConfig(seed=4),
        RealSensorConfig(seed=5),
        RealSensorConfig(seed=4, delay_samples=3),
    )
    for x, y in zip(a, b, strict=True):  # the same seed: the same readings
        np.testing.assert_array_equal(x.tau, y.tau)
        np.testing.assert_array_equal(x.imu.acc_B, y.imu.acc_B)
    assert not np.allclose(a[-1].tau, c[-1].tau)
    for k in range(3, TICKS):  # delayed by 3 ticks, every channel
        np.testing.assert_array_equal(d[k].q, a[k - 3].q)
        np.testing.assert_array_equal(d[k].tau, a[k - 3].tau)
        np.testing.assert_array_equal(d[k].imu.gyro_B, a[k - 3].imu.gyro_B)
        assert d[k].imu.t == a[k - 3].imu.t and d[k].t == a[k].t


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ConfigError, match="counts_per_rev=2 is out of range"):
        RealSensorConfig(counts_per_rev=2)
    with pytest.raises(ConfigError, match="delay_samples=-1"):
        RealSensorConfig(delay_samples=-1)
    with pytest.raises(UnknownNameError, match="imu='adxl'"):
        RealSensorConfig(imu="adxl")


def test_torque_sensor_errors_scale_with_the_joints_range() -> None:
    """The default torque sensor errors are HyQ's as a fraction of the joints' torque limits:
    exactly HyQ's on hyq-hyarm, ANYmal's 80 Nm legs get 80/150 of them, the Jaco²'s joints
    the ratio of its mean limit to the HyArm's; an explicit value is kept."""
    from quadarm.model.robot_model import RobotModel
    from quadarm.robots.registry import load_robot
    from quadarm.sim.sensors import torque_sensor_stds

    hyq = RobotModel(load_robot("hyq-hyarm"))
    std, off = torque_sensor_stds(RealSensorConfig(), hyq.effort, hyq.n_legs)
    assert np.array_equal(off, np.r_[np.full(12, 1.0), np.full(6, 0.3)])
    assert np.array_equal(std, np.r_[np.full(12, 0.5), np.full(6, 0.2)])
    any_ = RobotModel(load_robot("anymal-kinova"))
    std, off = torque_sensor_stds(RealSensorConfig(), any_.effort, any_.n_legs)
    arm_mean = float(np.mean(any_.effort[12:]))
    np.testing.assert_allclose(off[:12], 80.0 / 150.0, rtol=1e-12)
    np.testing.assert_allclose(off[12:], 0.3 * arm_mean / np.mean([126, 120, 120, 225, 60, 100]))
    np.testing.assert_allclose(std[:12], 0.5 * 80.0 / 150.0, rtol=1e-12)
    std, off = torque_sensor_stds(
        RealSensorConfig(torque_offset_std_legs_nm=2.0), any_.effort, any_.n_legs
    )
    assert np.all(off[:12] == 2.0)


def test_the_oracle_worlds_torque_noise_scales_as_the_realistic_one() -> None:
    """The plain measurement's torque noise (``SensorConfig``, the oracle world) is HyQ's
    0.5 / 0.2 Nm times the same factors: exactly those on hyq-hyarm, 80/150 of the legs' on
    ANYmal; an explicit value is kept. With HyQ's absolute 0.2 Nm the TDE integrated the noise
    on the Z1's lightly loaded joints (m̄/m ≈ 0.25) and the impedance's hand rang laterally at
    ≈ 1.6 Hz (b1-z1, 500 N/m: stiffness 23 % off along y; scaled, 4.7 %)."""
    from quadarm.robots.registry import load_robot
    from quadarm.sim.config import PlantConfig, SensorConfig
    from quadarm.sim.plant import Plant

    hyq = Plant(load_robot("hyq-hyarm"), PlantConfig(meshes=False))
    assert np.array_equal(hyq._torque_std, np.r_[np.full(12, 0.5), np.full(6, 0.2)])
    any_ = Plant(load_robot("anymal-kinova"), PlantConfig(meshes=False))
    _, k_arm = torque_sensor_scale(any_.effort, 12)
    np.testing.assert_allclose(any_._torque_std[:12], 0.5 * 80.0 / 150.0, rtol=1e-12)
    np.testing.assert_allclose(any_._torque_std[12:], 0.2 * k_arm, rtol=1e-12)
    assert k_arm < 0.5
    fixed = PlantConfig(meshes=False, sensors=SensorConfig(torque_std_arm_nm=0.2))
    assert np.all(Plant(load_robot("anymal-kinova"), fixed)._torque_std[12:] == 0.2)


@pytest.mark.parametrize(
    "cfg",
    [
        RealSensorConfig(seed=3),
        RealSensorConfig(seed=4, velocity_cutoff_hz=None, torque_loop_on_sensor=False),
        RealSensorConfig(seed=5, counts_per_rev=None, encoder_noise_std_rad=1e-4),
    ],
)
def test_compiled_joint_readings_give_the_numpy_expressions_bits(cfg: RealSensorConfig) -> None:
    """The encoders, their rates and the torque readings of one compiled call against the
    element-wise NumPy expressions they replaced, to the last bit, tick by tick."""
    plant = _plant()
    plant.reset()
    sensors = RealSensors(plant, cfg)
    lp = sensors._lp
    z = None if lp is None else lp._z.copy()
    q_prev = sensors._q_prev.copy()
    zero = np.zeros(plant.n)
    for _ in range(300):
        plant.apply(zero)
        plant.step()
        m = sensors.measure(plant)
        k = sensors._k - 1
        tau_noise, enc_noise = sensors._blk_tau[k], sensors._blk_enc[k]
        q = plant.data.qpos[sensors._q_idx] + sensors._enc_std * enc_noise
        if sensors._step > 0.0:
            q = np.round(q / sensors._step) * sensors._step
        raw = (q - q_prev) * (1.0 / sensors.dt)
        q_prev = q
        if lp is None or z is None:
            qd = raw
        else:  # DF-II-T, as in tests/test_filters.py
            y = z[0] + lp.b[0] * raw
            if len(lp.a) == 2:
                z[0] = raw * lp.b[1] - y * lp.a[1]
            else:
                z[0] = z[1] + raw * lp.b[1] - y * lp.a[1]
                z[1] = raw * lp.b[2] - y * lp.a[2]
            qd = y
        tau = plant.actuator.output + sensors._reading_offset + tau_noise
        assert np.array_equal(m.q, q) and np.array_equal(m.qd, qd) and np.array_equal(m.tau, tau)


@pytest.mark.parametrize(
    "cfg",
    [
        RealSensorConfig(seed=3),
        RealSensorConfig(seed=6, delay_samples=3),
        RealSensorConfig(seed=4, velocity_cutoff_hz=None, torque_loop_on_sensor=False, block=7),
    ],
)
def test_compiled_measure_gives_the_python_paths_bits(cfg: RealSensorConfig) -> None:
    """RealSensors.measure in one compiled call against its Python path: two sensor sets on one
    plant, one compiled and one not, read every field to the bit, tick by tick (delay line,
    noise blocks, the IMU's stream included)."""
    from dataclasses import fields

    plant = _plant()
    plant.reset()
    fast, ref = RealSensors(plant, cfg), RealSensors(plant, cfg)
    ref.compiled = False
    rng = np.random.default_rng(1)
    for _ in range(1100):
        a, b = fast.measure(plant), ref.measure(plant)
        for f in fields(b):
            if f.name == "imu":
                continue
            x, y = np.asarray(getattr(a, f.name)), np.asarray(getattr(b, f.name))
            assert x.shape == y.shape and x.tobytes() == y.tobytes(), f.name
        for f in fields(b.imu):
            x, y = np.asarray(getattr(a.imu, f.name)), np.asarray(getattr(b.imu, f.name))
            assert x.shape == y.shape and x.tobytes() == y.tobytes(), f"imu.{f.name}"
        plant.apply(rng.normal(0.0, 5.0, plant.n))
        plant.step()
    assert fast.imu.bias.tobytes() == ref.imu.bias.tobytes()
