"""Swing legs: the reference acceleration, the legs' inertia against MuJoCo's, and the swing
foot's tracking in closed loop with and without the inertia feed-forward
(``PlatformConfig.swing_feedforward``, ``swing_in_measured_trunk``)."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from conftest import ROBOTS
from quadarm.control.arm import NoArm, make_arm_controller
from quadarm.control.leg_ik import LegIK
from quadarm.control.platform import PlatformController, swing_leg_inertia
from quadarm.control.state import model_state
from quadarm.control.tuning import tuning
from quadarm.control.wholebody import WholeBodyController
from quadarm.experiments.common import home_arm
from quadarm.experiments.walk import WalkReference
from quadarm.model.robot_model import RobotModel
from quadarm.planning.arm_trajectories import ArmTrajectory
from quadarm.planning.crawl import CrawlPlanner, swing_point
from quadarm.robots.registry import load_robot
from quadarm.sim.plant import Plant


def test_swing_acceleration_is_the_derivative_of_its_velocity() -> None:
    """Central differences of the swing's position and velocity give its velocity and
    acceleration (min-jerk plus the clearance bump), everywhere in the swing."""
    rng = np.random.default_rng(0)
    p0, p1 = rng.normal(size=3), rng.normal(size=3)
    T, h, d = 0.2, 0.08, 1e-6
    for tau in np.linspace(0.02, 0.98, 25):
        _, v, a = swing_point(p0, p1, h, tau, T)
        pp, vp, _ = swing_point(p0, p1, h, tau + d / T, T)
        pm, vm, _ = swing_point(p0, p1, h, tau - d / T, T)
        np.testing.assert_allclose((pp - pm) / (2 * d), v, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose((vp - vm) / (2 * d), a, rtol=1e-5, atol=1e-4)
    for tau in (0.0, 1.0):  # at rest at lift-off and touchdown
        _, v, a = swing_point(p0, p1, h, tau, T)
        np.testing.assert_allclose(np.r_[v, a], 0.0, atol=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_swing_leg_inertia_is_mujocos(name: str) -> None:
    """Each leg's 3×3 inertia block (Pinocchio's crba at home + the actuators' armature)
    equals the plant's MuJoCo mass matrix at the same pose, armature included."""
    desc = load_robot(name)
    robot = RobotModel(desc)
    plant = Plant(desc)
    m, d = plant.model, plant.data
    q = robot.home_q()
    d.qpos[:3] = q[:3]
    d.qpos[3:7] = q[[6, 3, 4, 5]]  # xyzw → wxyz
    for j in desc.actuated_joints:
        d.qpos[m.jnt_qposadr[m.joint(j).id]] = desc.home[j]
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    blocks = swing_leg_inertia(robot)
    for k, leg in enumerate(desc.legs):
        dofs = [m.jnt_dofadr[m.joint(j).id] for j in desc.leg_joints[leg]]
        np.testing.assert_allclose(blocks[k], M[np.ix_(dofs, dofs)], rtol=1e-6, atol=1e-9)


def _walk(name: str, **platform: bool) -> tuple[float, float]:
    """4.5 s of crawl (ground-truth base state, the plant's own model): the largest swing-foot
    position error [m] and the longest wait for a late touchdown [s]."""
    desc = load_robot(name)
    tu = tuning(desc)
    plant = Plant(desc)
    robot = RobotModel(desc)
    arm = make_arm_controller("tde", tu.tde) if desc.n_arm else NoArm()
    pc = PlatformController(robot, replace(tu.platform, **platform))
    ctrl = WholeBodyController(robot, pc, arm, None)
    s0 = model_state(robot, plant.measure())
    yaw0 = float(np.arctan2(s0.R[1, 0], s0.R[0, 0]))
    planner = CrawlPlanner(
        tu.crawl, s0.com_W, s0.feet_W, yaw0, desc.foot_radius, ArmTrajectory(home_arm(robot))
    )
    reference = WalkReference(planner, LegIK(desc), plant.dt)
    ctrl.reset(plant.measure())
    worst, late = 0.0, 0.0
    for _ in range(round(4.5 / plant.dt)):
        meas = plant.measure()
        ref = reference(plant.time, meas)
        plant.apply(ctrl.compute(meas, ref).tau)
        plant.step()
        swing = ~ref.stance
        if swing.any():
            assert ref.feet_W is not None
            err = np.linalg.norm(plant.ground_truth().feet_W[swing] - ref.feet_W[swing], axis=1)
            worst = max(worst, float(err.max()))
            late = max(late, planner._phase.late)
    assert planner.steps >= 6
    return worst, late


def test_swing_feedforward_tracks_the_swing() -> None:
    """HyQ: with the swing legs' inertia fed forward and their targets seen from the measured
    trunk, no swing foot leaves its path by more than 2.5 cm and no touchdown waits more than
    10 ms; with the PD alone (the first release) the feet left it by more than 5 cm and landed
    up to 40 ms late (measured: 1.6 cm and 1 ms against 8.3 cm and 47 ms; the feed-forward
    alone 2.0 cm and 29 ms, the measured trunk alone 8.5 cm and 45 ms)."""
    err, late = _walk("hyq-hyarm")
    assert err <= 0.025, f"swing error {err * 1e3:.1f} mm"
    assert late <= 0.010, f"late touchdown {late * 1e3:.0f} ms"
    err_pd, late_pd = _walk("hyq-hyarm", swing_feedforward=False, swing_in_measured_trunk=False)
    assert err_pd > 0.05 and late_pd > 0.02, (err_pd, late_pd)


def test_anymal_swing_lands_on_time() -> None:
    """ANYmal + Kinova with its derived per-joint swing gains: the swing goal HyQ's test holds
    (≤ 2.5 cm off the path, no touchdown more than 10 ms late). With one gain for every joint
    scaled by (m l) / (m l)_HyQ its hind feet landed late (measured: 30 mm and 35 ms; per
    joint 19 mm and 0 ms)."""
    err, late = _walk("anymal-kinova")
    assert err <= 0.025, f"swing error {err * 1e3:.1f} mm"
    assert late <= 0.010, f"late touchdown {late * 1e3:.0f} ms"


@pytest.mark.parametrize("name", ROBOTS)
def test_swing_gains_keep_the_reference_bandwidth(name: str) -> None:
    """Every robot's swing PD gives each leg joint the reference robot's (HyQ's) natural
    frequency √(kp/I) and damping ratio kd / (2√(kp I)) on the home-pose inertia."""
    ref = swing_leg_inertia(RobotModel(load_robot("hyq-hyarm")))
    own = swing_leg_inertia(RobotModel(load_robot(name)))
    i_ref = np.diagonal(ref, axis1=1, axis2=2).ravel()
    i_own = np.diagonal(own, axis1=1, axis2=2).ravel()
    p_ref = tuning(load_robot("hyq-hyarm")).platform
    p = tuning(load_robot(name)).platform
    kp, kd = np.broadcast_to(p.kp_swing, i_own.shape), np.broadcast_to(p.kd_swing, i_own.shape)
    np.testing.assert_allclose(np.sqrt(kp / i_own), np.sqrt(p_ref.kp_swing / i_ref), rtol=1e-12)
    np.testing.assert_allclose(
        kd / np.sqrt(kp * i_own), p_ref.kd_swing / np.sqrt(p_ref.kp_swing * i_ref), rtol=1e-12
    )
