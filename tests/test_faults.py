"""The plant's faults (sim/faults.py, sim/fault_runtime.py), each against an independent
reference: the loop's push events, MuJoCo's contact records, a reading's own history, binomial
bounds; the defaults leave the plant exactly as it was."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quadarm.errors import ConfigError
from quadarm.experiments.events import EventQueue, push_events
from quadarm.sim.config import ActuatorConfig, PlantConfig, Push, SensorConfig
from quadarm.sim.fault_runtime import SensorFaultStage
from quadarm.sim.faults import FaultConfig
from quadarm.sim.plant import Plant
from quadarm.sim.sensors import RealSensorConfig, RealSensors


def _plant(**faults: object) -> Plant:
    cfg = PlantConfig(meshes=False, faults=FaultConfig(**faults))  # type: ignore[arg-type]
    return Plant(config=cfg)


def _hold(plant: Plant, ticks: int, tau: np.ndarray | None = None) -> None:
    """Step ``ticks`` with a constant command (the standing plant's gravity torques)."""
    for _ in range(ticks):
        plant.apply(np.zeros(plant.n) if tau is None else tau)
        plant.step()


def test_defaults_build_no_fault_stage() -> None:
    plant = _plant()
    assert plant._pushes is None and plant._commands is None
    assert plant._sensor_faults is None and plant._drop_t is None
    floor = plant.model.geom("floor").id
    assert np.all(plant.model.geom_priority == plant.model.geom_priority[floor])


def test_fault_push_moves_the_robot_as_the_loop_events_do() -> None:
    """A fault push gives the trajectory of the same push as two loop events (events.py)."""
    faulted = _plant(push="0.05:0,300,0:0.1")
    reference = _plant()
    queue = EventQueue(push_events(Push(0.05, 0.1, (0.0, 300.0, 0.0))))
    for _ in range(250):
        queue.apply_due(reference.time, reference)
        for p in (faulted, reference):
            p.apply(np.zeros(p.n))
            p.step()
    assert np.abs(faulted.data.qvel[1]) > 0.1  # it was pushed sideways
    np.testing.assert_allclose(faulted.data.qpos, reference.data.qpos, atol=1e-12)


def test_push_on_another_body_and_the_trunk_pushes_together() -> None:
    cfg = PlantConfig(
        meshes=False,
        pushes=(Push(0.0, 1.0, (0.0, 0.0, 5.0)),),
        faults=FaultConfig(push="0:1,2,3:0.5; 0.2:1,0,0:0.5", push_body="arm_base"),
    )
    plant = Plant(config=cfg)
    arm = plant.model.body("arm_base").id
    plant.step()
    np.testing.assert_allclose(plant.data.xfrc_applied[arm], [1, 2, 3, 0, 0, 0])
    np.testing.assert_allclose(plant.data.xfrc_applied[plant.trunk_id], [0, 0, 5, 0, 0, 0])
    while plant.time < 0.3:
        plant.step()
    np.testing.assert_allclose(plant.data.xfrc_applied[arm], [2, 2, 3, 0, 0, 0])
    while plant.time < 0.6:
        plant.step()
    np.testing.assert_allclose(plant.data.xfrc_applied[arm], [1, 0, 0, 0, 0, 0])


def test_random_pushes_are_seeded_horizontal_of_the_given_force() -> None:
    f = FaultConfig(push_random_count=20, push_random_force_n=150.0, push_random_seed=4,
                    push_random_start_s=2.0, push_random_end_s=8.0)  # fmt: skip
    rows = f.pushes()
    assert rows.shape == (20, 5)
    np.testing.assert_allclose(np.hypot(rows[:, 1], rows[:, 2]), 150.0)
    assert np.all(rows[:, 3] == 0.0) and np.all(rows[:, 4] == 0.1)
    assert np.all((rows[:, 0] >= 2.0) & (rows[:, 0] <= 8.0)) and np.all(np.diff(rows[:, 0]) >= 0)
    np.testing.assert_array_equal(rows, dataclasses.replace(f).pushes())
    assert not np.array_equal(rows, dataclasses.replace(f, push_random_seed=5).pushes())


def test_foot_friction_is_what_mujoco_uses_for_that_foot() -> None:
    plant = _plant(foot_friction_lf=0.3, foot_friction_rh=1.7)
    d, m = plant.data, plant.model
    seen: dict[str, set[float]] = {}
    for _ in range(60):  # every contact of 60 ticks: a foot may leave the floor at one tick
        _hold(plant, 1)
        for i in range(d.ncon):
            for g in d.contact.geom[i]:
                body = m.body(m.geom_bodyid[g]).name
                seen.setdefault(body, set()).add(round(float(d.contact.friction[i][0]), 9))
    feet = plant.desc.foot_frames
    assert seen[feet["LF"]] == {0.3}
    assert seen[feet["RH"]] == {1.7}
    assert seen[feet["RF"]] == {1.0}  # the floor's


def test_sensor_delay_returns_the_reading_of_d_ticks_before() -> None:
    cfg = PlantConfig(meshes=False, sensors=SensorConfig(enabled=False))
    plain = Plant(config=cfg)
    late = Plant(config=dataclasses.replace(cfg, faults=FaultConfig(sensor_delay_s=0.005)))
    history = []
    for _ in range(40):
        history.append(plain.measure())
        got = late.measure()
        want = history[max(len(history) - 1 - 5, 0)]
        np.testing.assert_array_equal(got.q, want.q)
        np.testing.assert_array_equal(got.p_base_W, want.p_base_W)
        np.testing.assert_array_equal(got.w_base_B, want.w_base_B)
        for p in (plain, late):
            _hold(p, 1)


def test_dropout_window_holds_the_chosen_sensors_only() -> None:
    cfg = PlantConfig(
        meshes=False,
        sensors=SensorConfig(enabled=False),
        faults=FaultConfig(sensor_dropout_windows="0.01:0.02", sensor_dropout_sensors="encoders"),
    )
    plant = Plant(config=cfg)
    readings = []
    for _ in range(40):
        readings.append((plant.time, plant.measure(), plant.data.qpos[plant.map.mj_q_idx].copy()))
        _hold(plant, 1)
    before = [r for t, r, _ in readings if t < 0.01 - 1e-9][-1]
    for t, r, q_true in readings:
        if 0.01 - 1e-9 <= t < 0.03 - 1e-9:
            np.testing.assert_array_equal(r.q, before.q)  # held
        else:
            np.testing.assert_array_equal(r.q, q_true)
    moving = [r.p_base_W for t, r, _ in readings if 0.01 <= t < 0.03]
    assert not np.array_equal(moving[0], moving[-1])  # the base state goes on


def test_dropout_probability_holds_that_fraction_of_ticks() -> None:
    p, n = 0.3, 4000
    stage = SensorFaultStage(["a", "b"], 0, p, np.empty((0, 2)), ["a"], seed=1)
    held = np.zeros((n, 2), dtype=bool)
    last = stage(np.zeros(2), 0.0).copy()
    for k in range(1, n + 1):
        out = stage(np.array([k, k], dtype=float), k * 1e-3)
        held[k - 1] = out == last
        last = out.copy()
    frac = held[:, 0].mean()
    assert abs(frac - p) < 4 * np.sqrt(p * (1 - p) / n), frac  # binomial, 4σ
    assert not held[:, 1].any()  # "b" does not drop out


def test_actuator_delay_and_joint_failure_on_an_ideal_actuator() -> None:
    joint = "lf_kfe_joint"
    cfg = PlantConfig(meshes=False, actuator=ActuatorConfig(enabled=False),
                      faults=FaultConfig(actuator_delay_s=0.003, joint_failure=joint,
                                         joint_failure_time_s=0.01))  # fmt: skip
    plant = Plant(config=cfg)
    j = plant.desc.actuated_joints.index(joint)
    commands = [np.full(plant.n, 1.0 + k) for k in range(20)]
    for k, u in enumerate(commands):
        t = plant.time
        out = plant.apply(u)
        expected = commands[max(k - 3, 0)].copy()
        if t >= 0.01 - 1e-12:
            expected[j] = 0.0
        np.testing.assert_allclose(out, np.clip(expected, -plant.effort, plant.effort))
        plant.step()


def test_failed_joint_torque_decays_through_the_hydraulic_loop() -> None:
    plant = _plant(joint_failure="lf_kfe_joint", joint_failure_time_s=0.0)
    j = plant.desc.actuated_joints.index("lf_kfe_joint")
    out = np.zeros(plant.n)
    for _ in range(100):
        out = plant.apply(np.full(plant.n, 20.0))
        plant.step()
    assert abs(out[j]) < 1e-9 and np.all(np.abs(np.delete(out, j) - 20.0) < 1e-6)


def test_payload_drop_detaches_the_payload() -> None:
    plant = _plant(payload_drop_time_s=0.02)
    plant.set_payload(4.0)
    mass = plant.total_mass
    while plant.time < 0.02 - 1e-9:
        assert plant.payload_kg == 4.0
        plant.step()
    plant.step()
    assert plant.payload_kg == 0.0 and plant.total_mass == pytest.approx(mass - 4.0)


def test_noise_multiple_scales_the_oracle_noise() -> None:
    base = _plant()
    noisy = _plant(sensor_noise_scale=3.0)
    q_true = base.data.qpos[base.map.mj_q_idx]
    e1 = base.measure().q - q_true
    e3 = noisy.measure().q - q_true
    np.testing.assert_allclose(e3, 3.0 * e1, rtol=1e-9, atol=1e-15)


def test_noise_multiple_scales_the_real_sensors_but_not_the_datasheet() -> None:
    cfg = RealSensorConfig(counts_per_rev=None, encoder_noise_std_rad=1e-3, seed=2)
    plain, noisy = _plant(), _plant(sensor_noise_scale=2.0)
    s1, s2 = RealSensors(plain, cfg), RealSensors(noisy, cfg)
    np.testing.assert_allclose(s2.torque_offset, 2.0 * s1.torque_offset)
    assert s2.imu_spec == s1.imu_spec  # the estimator is told the datasheet
    r1, r2 = s1.measure(plain), s2.measure(noisy)
    q = plain.data.qpos[plain.map.mj_q_idx]
    np.testing.assert_allclose(r2.q - q, 2.0 * (r1.q - q), rtol=1e-9, atol=1e-15)


def test_real_sensor_delay_and_dropout() -> None:
    cfg = RealSensorConfig.ideal(seed=1)
    plain = _plant()
    late = _plant(sensor_delay_s=0.004, sensor_dropout_windows="0.02:0.01",
                  sensor_dropout_sensors="imu")  # fmt: skip
    s1, s2 = RealSensors(plain, cfg), RealSensors(late, cfg)
    history = []
    for k in range(40):
        history.append(s1.measure(plain))
        r = s2.measure(late)
        want = history[max(k - 4, 0)]
        np.testing.assert_array_equal(r.q, want.q)
        if not 0.02 - 1e-9 <= late.time < 0.03 - 1e-9:
            np.testing.assert_array_equal(r.imu.acc_B, want.imu.acc_B)
            assert r.imu.t == want.imu.t
        else:  # held: the last sample before the window
            assert r.imu.t == pytest.approx(0.019 - 0.004)
        for p in (plain, late):
            _hold(p, 1)


@pytest.mark.parametrize(
    ("kw", "text"),
    [
        ({"push": "1:0,1:0.1"}, "t:fx,fy,fz:duration"),
        ({"push": "1:0,1,0:0"}, "push duration"),
        ({"push": "-1:0,1,0:0.1"}, "push start"),
        ({"push": "1:0,1e9,0:0.1"}, "push fy"),
        ({"push_random_count": -1}, "push_random_count"),
        ({"push_random_start_s": 5.0, "push_random_end_s": 1.0}, "push_random_end_s"),
        ({"foot_friction_lh": 0.0}, "foot_friction_lh"),
        ({"sensor_noise_scale": -1.0}, "sensor_noise_scale"),
        ({"sensor_delay_s": 1.0}, "sensor_delay_s=1.0 s is out of range; valid: 0.0 … 0.1 s"),
        ({"actuator_delay_s": float("nan")}, "actuator_delay_s"),
        ({"sensor_dropout_prob": 1.5}, "sensor_dropout_prob"),
        ({"sensor_dropout_windows": "3-4"}, "t:duration"),
        ({"sensor_dropout_sensors": "lidar"}, "valid: all, encoders, torque, imu"),
        ({"payload_drop_time_s": -2.0}, "payload_drop_time_s"),
    ],
)
def test_bad_fault_values_refused_in_one_line(kw: dict[str, object], text: str) -> None:
    with pytest.raises(ConfigError) as exc:
        FaultConfig(**kw)  # type: ignore[arg-type]
    assert text in str(exc.value) and "\n" not in str(exc.value)


def test_unknown_joint_and_body_are_refused_listing_the_valid() -> None:
    with pytest.raises(ConfigError, match="valid: lf_haa_joint"):
        _plant(joint_failure="knee")
    with pytest.raises(ConfigError, match="valid: trunk"):
        _plant(push_body="nose")
