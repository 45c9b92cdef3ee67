"""Slip detection (control/slip.py): a synthetic slip lowers μ once per cooldown down to its
floor, hysteresis ends it, recovery raises μ in steps, unloaded and settling feet are not
judged; in the platform controller the QP then admits no force outside the lowered cone."""

from __future__ import annotations

import numpy as np
import pytest

from quadarm.control.grf import GrfConfig
from quadarm.control.slip import RISE_STEP, SlipConfig, SlipDetector
from quadarm.errors import ConfigError

LOADS = np.array([250.0, 250.0, 250.0, 250.0])
STANCE = np.ones(4, dtype=bool)


def _run(det: SlipDetector, ticks: int, speed_lf: float, loads: np.ndarray = LOADS) -> None:
    v = np.zeros((4, 3))
    v[0, :2] = speed_lf / np.sqrt(2.0)
    for _ in range(ticks):
        det.update(STANCE, v, loads)


def _detector(**kw: object) -> SlipDetector:
    det = SlipDetector(SlipConfig(enabled=True, **kw), GrfConfig(mu=0.6), 4)  # type: ignore[arg-type]
    _run(det, 100, 0.0)  # past the touchdown grace
    return det


def test_a_slip_lowers_mu_after_the_confirmation_time_once_per_cooldown() -> None:
    det = _detector()
    c = det.config
    _run(det, round(c.confirm_s / c.period_s) - 1, 0.3)
    assert det.mu == 0.6 and not det.slipping  # not confirmed yet
    _run(det, 1, 0.3)
    assert det.slipping and det.mu == pytest.approx(0.48) and det.grf.mu == det.mu
    _run(det, round(c.cooldown_s / c.period_s) - 1, 0.3)
    assert det.mu == pytest.approx(0.48)
    _run(det, 1, 0.3)
    assert det.mu == pytest.approx(0.384)
    _run(det, 20000, 0.3)
    assert det.mu == c.mu_min  # never below its floor
    assert [round(m, 4) for _, m in det.lowerings[:3]] == [0.48, 0.384, 0.3072]


def test_hysteresis_band_and_recovery_in_steps() -> None:
    det = _detector()
    _run(det, 30, 0.3)
    assert det.slipping
    _run(det, 50, 0.1)  # between the thresholds: still slipping
    assert det.slipping
    _run(det, 1, 0.01)
    assert not det.slipping
    mu_low = det.mu
    c = det.config
    _run(det, round(c.recover_s / c.period_s) - 10, 0.1)  # below speed_on: no new slip
    assert det.mu == mu_low  # recovery waits recover_s
    seen = set()
    for _ in range(round(0.2 / c.recover_rate / c.period_s)):
        _run(det, 1, 0.0)
        seen.add(det.mu)
    assert det.mu == 0.6 and det.grf is not None
    steps = np.diff(sorted(seen))
    assert np.all(steps >= RISE_STEP - 1e-12)  # the QP's rows change in steps, not each tick


def test_unloaded_settling_and_swing_feet_are_not_judged() -> None:
    det = _detector()
    light = np.array([20.0, 330.0, 330.0, 320.0])  # LF unloading for its lift-off
    _run(det, 200, 2.0, loads=light)
    assert det.mu == 0.6
    swing = STANCE.copy()
    swing[0] = False
    v = np.zeros((4, 3))
    v[0, 0] = 2.0
    for _ in range(200):
        det.update(swing, v, LOADS)
    assert det.mu == 0.6
    # it touches down moving: within the grace time it is not judged, after it it is
    for _ in range(round(det.config.grace_s / det.config.period_s)):
        det.update(STANCE, v, LOADS)
    assert det.mu == 0.6
    _run(det, 30, 2.0)
    assert det.mu < 0.6


def test_reset_forgets_and_bad_settings_refused() -> None:
    det = _detector()
    _run(det, 30, 0.3)
    det.reset()
    assert det.mu == 0.6 and not det.lowerings and det.grf.mu == 0.6
    with pytest.raises(ConfigError, match="speed_off_mps"):
        SlipConfig(speed_on_mps=0.1, speed_off_mps=0.2)
    with pytest.raises(ConfigError, match="factor"):
        SlipConfig(factor=1.5)


def test_platform_qp_uses_the_lowered_mu() -> None:
    """With the detector's μ lowered, the stance forces the QP returns satisfy |f_t| ≤ μ f_n
    for the lowered μ (the friction rows were rebuilt), where the nominal μ's solution does
    not."""
    from quadarm.control.platform import PlatformConfig, PlatformController
    from quadarm.control.state import ModelState
    from quadarm.interfaces import Reference
    from quadarm.model.robot_model import RobotModel
    from quadarm.robots.description import build_description

    robot = RobotModel(build_description())
    q = robot.home_q()
    v = np.zeros(robot.nv)
    import pinocchio as pin

    pin.ccrba(robot.model, robot.data, q, v)
    pin.computeJointJacobians(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    feet = np.array([robot.data.oMf[f].translation for f in robot.foot_frame_ids])
    Jc = np.vstack([
        pin.getFrameJacobian(robot.model, robot.data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        for f in robot.foot_frame_ids
    ])  # fmt: skip
    s = ModelState(q, v, robot.data.com[0].copy(), np.zeros(3), np.eye(3), np.zeros(3), feet, Jc,
                   robot.data.Ig.inertia.copy(), robot.total_mass)  # fmt: skip
    # a desired lateral acceleration of 4 m/s²: the unconstrained forces lean ≈ 0.41 : 1
    ref = Reference(
        com_W=s.com_W + np.array([0.0, 0.4, 0.0]), com_vel_W=np.zeros(3), R_base_W=np.eye(3),
        w_base_W=np.zeros(3), arm_q=np.zeros(robot.desc.n_arm), arm_qd=np.zeros(robot.desc.n_arm),
        arm_qdd=np.zeros(robot.desc.n_arm), stance=STANCE.copy(), feet_W=feet,
    )  # fmt: skip
    ratios = {}
    for lowered in (False, True):
        pc = PlatformController(robot, PlatformConfig(slip=SlipConfig(enabled=True)))
        pc.reset(q[7 : 7 + robot.n_legs])
        if lowered:
            pc.slip._set_mu(0.3)  # as after slips
        out = pc.compute(s, ref, q[7 : 7 + robot.n_legs], np.zeros(robot.n_legs))
        f = out.forces_W
        ratios[lowered] = float((np.hypot(f[:, 0], f[:, 1]) / f[:, 2]).max())
    assert ratios[True] <= 0.3 + 1e-6 < ratios[False]


def test_on_a_walk_slip_is_found_on_ice_and_not_on_the_lab_floor() -> None:
    """3 s walks (realistic world, seed 0): on a μ = 0.3 floor the QP's 0.6 is lowered and the
    robot stays up; on the 0.9 floor nothing is lowered (no false slip)."""
    from quadarm.stress.probes import Conditions, Probe, simulate

    lowered = {}
    for mu in (0.3, 0.9):
        run = simulate(Probe("walk", (("duration_s", 3.0), ("floor_friction", mu)), slip=True),
                       Conditions())  # fmt: skip
        assert not run["stats"].fell
        lowered[mu] = run["lowerings"]
    assert lowered[0.9] == []
    assert lowered[0.3] and lowered[0.3][0][0] < 2.0 and lowered[0.3][-1][1] < 0.4
