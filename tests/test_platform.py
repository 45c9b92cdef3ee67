"""The platform controller in closed loop on the plant (Section IV)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from quadarm.experiments.common import RobotSetup, StandingReference, build_system, home_arm
from quadarm.experiments.static_arm import rms_peak_to_peak
from quadarm.planning.arm_trajectories import ArmTrajectory


def _standing(seconds: float, step_at: float | None = None, step=(0.0, 0.02, 0.0)):
    plant, robot, wbc = build_system(RobotSetup(world="oracle"))
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    wbc.reset(plant.measure())
    c0 = ref.ref.com_W.copy()
    com, out = [], None
    for k in range(round(seconds / plant.dt)):
        if step_at is not None and k == round(step_at / plant.dt):
            ref.ref.com_W = c0 + np.asarray(step)
        meas = plant.measure()
        out = wbc.compute(meas, ref(plant.time, meas))
        plant.apply(out.tau)
        plant.step()
        com.append(plant.ground_truth().com_W)
    return plant, robot, np.array(com), c0, out


def test_standing_com_error_below_2mm_after_2s() -> None:
    _, _, com, c0, _ = _standing(3.0)
    err = np.linalg.norm(com[2000:] - c0, axis=1)
    assert err.max() < 2e-3


def test_com_step_follows_the_gains_second_order_response() -> None:
    """A 2 cm step of the CoM-Y reference against e(t) = e0 (1 + ωt) e^{−ωt}, ω = 10 rad/s
    (kp 100 1/s², kd 20 1/s: critically damped). The loop runs through the QP, the leg torque
    mapping and the 40 Hz torque loops, so it is not exact; the tolerance is 10 % of the step."""
    plant, _, com, c0, _ = _standing(2.5, step_at=0.5)
    e = 0.02 - (com[500:, 1] - c0[1])
    t = np.arange(e.size) * plant.dt
    closed_form = 0.02 * (1 + 10 * t) * np.exp(-10 * t)
    assert np.abs(e - closed_form).max() < 0.1 * 0.02
    assert e.min() > -0.1 * 0.02  # no overshoot beyond 10 %
    late = np.abs(e[t > 1.0])
    assert late.max() < 0.1 * 0.02  # settled, and no oscillation growth:
    assert np.abs(e[t > 1.5]).max() <= np.abs(e[(t > 1.0) & (t <= 1.5)]).max() + 1e-4


def test_contact_forces_match_the_qp_forces() -> None:
    """Eq. (7) maps the QP forces to torques; in steady stance the plant's contact forces per
    foot must then be close to the QP's."""
    plant, robot, _, _, out = _standing(2.0)
    m, d = plant.model, plant.data
    foot_bodies = [m.body(robot.desc.foot_frames[leg]).id for leg in robot.desc.legs]
    measured = np.zeros((4, 3))
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        mujoco.mj_contactForce(m, d, i, f6)
        f_W = c.frame.reshape(3, 3).T @ f6[:3]  # force on geom2 in world (floor is geom1)
        for k, b in enumerate(foot_bodies):
            if m.geom_bodyid[c.geom2] == b:
                measured[k] += f_W
            elif m.geom_bodyid[c.geom1] == b:
                measured[k] -= f_W
    assert out is not None
    assert np.allclose(measured[:, 2], out.forces_W[:, 2], rtol=0.1, atol=10.0)
    assert measured[:, 2].sum() == pytest.approx(robot.total_mass * 9.81, rel=0.02)
    # the arm in front loads the front legs more
    assert measured[:2, 2].sum() > measured[2:, 2].sum()


def test_rms_peak_to_peak_of_a_sine() -> None:
    t = np.arange(0, 10, 1e-3)
    y = 0.003 * np.sin(2 * np.pi * 0.5 * t) + 0.1
    assert rms_peak_to_peak(t, y, 2.0, 2.0) == pytest.approx(0.006, rel=1e-4)


@pytest.mark.parametrize("compensate", [True, False])
def test_stance_ik_targets_follow_the_arm_only_when_compensating(compensate: bool) -> None:
    """The stance legs' PD references are the IK of the trunk pose that puts the CoM at its
    reference: with the arm turned 0.5 rad the CoM offset in the trunk frame changes, so the
    compensated targets move; with ``stance_ik_compensation=False`` the offset is the first
    tick's and the targets stay (the same IK problem: only the warm-started IK's iterations
    move them, by micro-radians)."""
    from dataclasses import replace

    from quadarm.control.platform import PlatformController
    from quadarm.control.state import model_state
    from quadarm.experiments.common import robot_configs

    setup = RobotSetup()
    _, cfg, _ = robot_configs(setup)
    plant, robot, _ = build_system(setup)
    ctrl = PlatformController(robot, replace(cfg, stance_ik_compensation=compensate))
    meas = plant.measure()
    ref = StandingReference(robot, meas, ArmTrajectory(home_arm(robot))).ref
    legs = robot.leg_slice
    ctrl.reset(meas.q[legs])
    first = ctrl.compute(model_state(robot, meas), ref, meas.q[legs], meas.qd[legs]).q_legs_des
    q = meas.q.copy()
    q[robot.arm_slice.start] += 0.5  # SAA: the arm's CoM moves, the trunk and feet do not
    moved = replace(meas, q=q)
    s = model_state(robot, moved)
    again = ctrl.compute(s, ref, q[legs], meas.qd[legs]).q_legs_des
    shift = np.abs(again - first).max()
    if compensate:
        assert shift > 1e-3, shift
    else:
        assert shift < 1e-4, shift


@pytest.mark.parametrize("fast", [True, False])
def test_torque_limit_rows_bound_the_whole_command(fast: bool) -> None:
    """With ``torque_limits_include_pd`` the QP keeps feed-forward + joint PD of every stance
    joint within ``torque_limit_ratio`` of its limit. A joint-rate error puts a PD torque of 5 %
    of the limit on top of the most loaded joint's load; the ratio leaves 2 % headroom above
    that load, so the feed-forward-only rows (the setting off) let the command exceed it."""
    from quadarm.control.platform import PlatformConfig, PlatformController
    from quadarm.control.state import model_state

    plant, robot, _ = build_system(RobotSetup(world="oracle"))
    meas = plant.measure()
    s = model_state(robot, meas)
    ref = StandingReference(robot, meas, ArmTrajectory(home_arm(robot))).ref
    legs = robot.leg_slice
    q, qd = meas.q[legs], meas.qd[legs].copy()
    effort = robot.effort[legs]

    def command(cfg: PlatformConfig, qd_legs: np.ndarray) -> np.ndarray:
        ctrl = PlatformController(robot, cfg)
        ctrl.fast_grf = fast
        ctrl.reset(q)
        return ctrl.compute(s, ref, q, qd_legs).tau_legs

    free = command(PlatformConfig(torque_limit_ratio=None), qd)
    j = int(np.argmax(np.abs(free) / effort))
    ratio = float(abs(free[j]) / effort[j]) + 0.02
    kd = PlatformConfig().kd_stance
    qd[j] -= np.sign(free[j]) * 0.05 * effort[j] / kd  # τ_pd,j = −kd q̇_j: +5 % along the load
    bounded = command(PlatformConfig(torque_limit_ratio=ratio), qd)
    assert np.all(np.abs(bounded) <= ratio * effort + 1e-6), np.abs(bounded) / effort
    old = command(PlatformConfig(torque_limit_ratio=ratio, torque_limits_include_pd=False), qd)
    assert abs(old[j]) / effort[j] > ratio + 0.02, abs(old[j]) / effort[j]
