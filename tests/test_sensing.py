"""The realistic sensing (quadarm.sim.sensing): the compiled tick against its NumPy/Pinocchio
reference, the kernel's leg kinematics against Pinocchio, and the estimator's accuracy in a
short crawl against the plant's ground truth (the issue's walking goals)."""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from conftest import heap_allocations_per_call
from quadarm.estimation.ekf_kernel import _legs, leg_chains
from quadarm.estimation.legs import LWA, LegKinematics
from quadarm.experiments.common import RobotSetup, StandingReference, build_system, home_arm
from quadarm.experiments.walk import Walk, WalkConfig
from quadarm.planning.arm_trajectories import ArmTrajectory
from quadarm.sim.sensing import SensingConfig, make_estimated_sensing
from quadarm.sim.sensors import RealSensorConfig

TICKS = 600


@functools.cache
def _standing_run():  # type: ignore[no-untyped-def]
    """A standing HyQ + HyArm (controllers on the truth, settled 0.3 s); ``TICKS`` raw readings
    of HyQ's sensors and the start state."""
    plant, robot, ctrl = build_system(RobotSetup())
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    ctrl.reset(plant.measure())

    def tick() -> None:
        meas = plant.measure()
        plant.apply(ctrl.compute(meas, ref(plant.time, meas)).tau)
        plant.step()

    for _ in range(300):
        tick()
    sensing = make_estimated_sensing(plant, SensingConfig(fast=False))
    sensing.reset(plant)
    gt = plant.ground_truth()
    start = (sensing.last, gt.R_base_to_world, plant.data.qvel[:3].copy(), gt.p_base_W)
    raws = []
    for _ in range(TICKS):
        tick()
        raws.append(sensing.sensors.measure(plant))
    return plant, start, raws


def _schedule() -> np.ndarray:
    """Stance flags with lift-offs and touchdowns of single feet and pairs (bool, TICKS × 4)."""
    s = np.ones((TICKS, 4), dtype=bool)
    s[50:150, 2] = False
    s[200:260, 0] = False
    s[300:380, [1, 3]] = False
    s[380:420, 1] = False
    s[450:455, :] = False  # all feet off: propagation alone
    s[500:560, 3] = False
    return s


@pytest.mark.parametrize(
    "config",
    [
        SensingConfig(),
        SensingConfig(force_contact=False, rolling=False, slip_speed_mps=0.0),
        SensingConfig(contact_fraction=0.95),  # the force check rejects loaded feet too
        SensingConfig(slip_speed_mps=0.003),  # the slide check drops feet (all, some, none)
    ],
    ids=["default", "schedule-only", "high-threshold", "slide-check"],
)
def test_fast_tick_equals_reference(config: SensingConfig) -> None:
    """Over 600 ticks of HyQ's sensors with stance changes: the compiled tick gives the
    reference's contact at every tick and its state (R, v, p, feet, biases, P) and output
    measurement within 1e-9."""
    plant, (raw0, R0, v0, p0), raws = _standing_run()
    ref = make_estimated_sensing(plant, replace(config, fast=False))
    fast = make_estimated_sensing(plant, config)
    assert fast._kernel is not None and ref._kernel is None
    for s in (ref, fast):
        s.start(raw0, R0, v0, p0)
    changes = 0
    for raw, stance in zip(raws, _schedule(), strict=True):
        a, b = ref.update(raw, stance), fast.update(raw, stance)
        np.testing.assert_array_equal(ref.contact, fast.contact)
        changes += int(not np.array_equal(ref.ekf.contact, stance))
        for name in ("p_base_W", "v_base_W", "R_base_to_world", "quat_base_xyzw", "w_base_B"):
            np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.ekf.T, ref.ekf.T, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.ekf.b, ref.ekf.b, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.ekf.P, ref.ekf.P, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.ekf.P, ref.ekf.P, rtol=1e-6, atol=0)
    # standing, the default checks follow the schedule; the strict ones drop feet
    strict = config.contact_fraction > 0.5 or 0.0 < config.slip_speed_mps < 0.01
    assert (changes > 0) == strict


def test_fast_tick_allocates_nothing() -> None:
    """The compiled tick's work arrays live on its stack (quadarm.scratch): a tick on four
    and on three stance feet (propagation, the batch update of the measured feet) makes no
    heap array."""
    from quadarm.estimation.ekf_kernel import tick_packed

    plant, (raw0, R0, v0, p0), raws = _standing_run()
    fast = make_estimated_sensing(plant, SensingConfig())
    assert fast._kernel is not None
    fast.start(raw0, R0, v0, p0)
    raw, imu = raws[0], raws[0].imu
    contact = np.empty(4, dtype=bool)
    for sched in (np.ones(4, dtype=bool), np.array([True, False, True, True])):
        n = heap_allocations_per_call(
            tick_packed, fast._kernel.slots(), raw.q, raw.qd, raw.tau, imu.gyro_B, imu.acc_B,
            raw.w_base_B, imu.dt, sched, contact,
        )  # fmt: skip
        assert n == 0


@pytest.mark.parametrize("robot", ["hyq-hyarm", "b1-z1"])
def test_kernel_legs_match_pinocchio(robot: str) -> None:
    """The kernel's feet, linear and angular Jacobians and gravity torques equal Pinocchio's
    (``LegKinematics.update``) at random leg angles and gravity directions to 1e-12."""
    from quadarm.experiments.common import describe

    kin = LegKinematics(describe(RobotSetup(robot=robot)))
    chain = leg_chains(kin)
    assert chain is not None
    rng = np.random.default_rng(3)
    feet, J, Jw, g = np.empty((4, 3)), np.empty((4, 3, 3)), np.empty((4, 3, 3)), np.empty(12)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, 12)
        g_B = rng.normal(size=3)
        g_B *= 9.81 / np.linalg.norm(g_B)
        kin.update(q, g_B)
        _legs(chain, q, g_B, feet, J, Jw, g)
        np.testing.assert_allclose(feet, kin.feet_B, rtol=0, atol=1e-12)
        np.testing.assert_allclose(J, kin.J, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Jw, kin.Jw, rtol=0, atol=1e-12)
        np.testing.assert_allclose(g, kin.g_leg, rtol=0, atol=1e-10)
    # the angular Jacobian of the reference itself against Pinocchio's frame velocity
    qd = rng.normal(size=12)
    m, d = kin.model, kin.data
    qm, vm = pin.neutral(m), np.zeros(m.nv)
    qm[kin.q_idx], vm[kin.v_idx] = q, qd
    pin.forwardKinematics(m, d, qm, vm)
    pin.updateFramePlacements(m, d)
    kin.update(q, g_B)
    v_rel, w_foot = kin.foot_velocities_B(qd, np.zeros(3))
    for k, f in enumerate(kin.frame_ids):
        nu = pin.getFrameVelocity(m, d, f, LWA)
        np.testing.assert_allclose(v_rel[k], nu.linear, atol=1e-12)
        np.testing.assert_allclose(w_foot[k], nu.angular, atol=1e-12)


@pytest.mark.parametrize("delay", [0, 2])
def test_fused_measure_equals_reading_then_update(delay: int) -> None:
    """measure's one compiled call (the reading and the estimator's tick) against the two
    calls it fuses, sensors.measure then update, on twin estimators of one standing plant
    with the stance schedule's changes, without and with a sensor delay: every field of the
    estimate and of the raw reading (``last``, made when read) and the contact, bit for bit,
    at every tick."""
    plant, robot, ctrl = build_system(RobotSetup())
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    ctrl.reset(plant.measure())
    cfg = SensingConfig(sensors=RealSensorConfig(seed=3, delay_samples=delay))
    fused, calls = make_estimated_sensing(plant, cfg), make_estimated_sensing(plant, cfg)
    fused.reset(plant)
    calls.reset(plant)
    fields = ("q", "qd", "tau", "p_base_W", "quat_base_xyzw", "R_base_to_world", "v_base_W",
              "w_base_B")  # fmt: skip
    sched = _schedule()
    for k in range(TICKS):
        a = fused.measure(plant, sched[k])
        assert fused._pending is not None  # the fused call ran
        b = calls.update(calls.sensors.measure(plant), sched[k])
        assert a.t == b.t
        for name in fields:
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), (k, name)
        assert fused.contact.tobytes() == calls.contact.tobytes(), k
        if k % 7 == 0:  # the raw reading, made when read (not every tick)
            ra, rb = fused.last, calls.last
            assert ra is not None and rb is not None
            assert (ra.t, ra.imu.t, ra.imu.dt) == (rb.t, rb.imu.t, rb.imu.dt)
            for name in fields:
                assert getattr(ra, name).tobytes() == getattr(rb, name).tobytes(), (k, name)
            assert ra.imu.gyro_B.tobytes() == rb.imu.gyro_B.tobytes()
            assert ra.imu.acc_B.tobytes() == rb.imu.acc_B.tobytes()
        meas = plant.measure()
        plant.apply(ctrl.compute(meas, ref(plant.time, meas)).tau)
        plant.step()


def test_crawl_estimate_meets_the_walking_goals() -> None:
    """hyq-hyarm crawling at 0.10 m/s for 8 s with the arm moving (controller on the truth,
    HyQ's sensors, the estimator alongside, schedule stance): velocity RMSE ≤ 0.02 m/s,
    horizontal drift ≤ 2 % of the distance walked, yaw drift ≤ 0.02 rad/min (the issue's
    goals; the schedule-and-force contact with a fixed-foot model drifted 10 %)."""
    setup = Walk().build(WalkConfig(speed_mps=0.10, duration_s=8.0, arm_motion="sine"))
    plant, ctrl, reference = setup.plant, setup.controller, setup.reference
    sensing = make_estimated_sensing(plant)
    sensing.reset(plant)
    meas = plant.measure()
    ctrl.reset(meas)
    stance = np.ones(4, dtype=bool)
    p_start = plant.data.qpos[:2].copy()
    n = round(8.0 / plant.dt)
    ev = np.empty((n, 3))
    for k in range(n):
        est = sensing.measure(plant, stance)
        ev[k] = est.v_base_W - plant.data.qvel[:3]
        meas = plant.measure()
        ref = reference(plant.time, meas)
        stance = ref.stance
        plant.apply(ctrl.compute(meas, ref).tau)
        plant.step()
    est = sensing.measure(plant, stance)
    gt = plant.ground_truth()
    distance = float(np.linalg.norm(gt.p_base_W[:2] - p_start))
    drift = float(np.linalg.norm(est.p_base_W[:2] - gt.p_base_W[:2]))
    E = est.R_base_to_world @ gt.R_base_to_world.T
    yaw = abs(float(np.arctan2(E[1, 0] - E[0, 1], E[0, 0] + E[1, 1])))
    rmse = float(np.sqrt(np.mean(np.sum(ev**2, axis=1))))
    assert distance > 0.4, f"walked {distance:.3f} m"
    assert rmse <= 0.02, f"velocity RMSE {rmse * 1e3:.1f} mm/s"
    assert drift <= 0.02 * distance, f"drift {drift * 1e3:.1f} mm over {distance:.3f} m"
    assert yaw <= 0.02 * 8.0 / 60.0, f"yaw drift {yaw:.2e} rad in 8 s"
