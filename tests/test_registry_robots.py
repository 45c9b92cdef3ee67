"""Every registered robot (built-ins and tested compositions) with the same code and no hand
tuning: it stands, walks a few steps, meets the TDE stability condition and estimates its arm's
rated payload. A robot is tested by being registered (:func:`registry_robots`)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ARM_ROBOTS, ROBOTS, robot_system, run_ticks
from quadarm.control.state import model_state
from quadarm.control.tde import weighted_stability_norm
from quadarm.control.tuning import arm_envelope, m22_samples, tuning
from quadarm.experiments.common import StandingReference, home_arm
from quadarm.planning.arm_trajectories import ArmTrajectory
from quadarm.robots.registry import load_robot
from quadarm.sim.plant import Plant


@pytest.mark.parametrize("name", ROBOTS)
def test_stands_with_the_arm_forward(name: str) -> None:
    """CoM error ≤ 2 mm after 2 s standing (the goal), trunk at its standing height."""
    _, tu, plant, robot, ctrl = robot_system(name)
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    run_ticks(plant, ctrl, ref, 2.0)
    gt = plant.ground_truth()
    err = float(np.linalg.norm(gt.com_W - ref.ref.com_W))
    assert err <= 2e-3, f"{name}: CoM error {err * 1e3:.2f} mm after 2 s (goal ≤ 2 mm)"
    assert abs(gt.p_base_W[2] - tu.standing_height_m) < 0.02


@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_tde_stability_condition(name: str) -> None:
    """The weighted norm of the TDE condition < 1 where the arm operates (the experiments'
    envelope, where the derived M̄ is chosen), payloads 0 … rated, fresh samples (seed 1)."""
    desc = load_robot(name)
    m_bar = np.array(tuning(desc).tde.m_bar)
    samples = m22_samples(desc, n=200, seed=1, envelope=arm_envelope(desc))
    worst = max(weighted_stability_norm(m, m_bar) for m in samples)
    assert worst < 1.0, f"{name}: TDE stability norm {worst:.3f} (valid < 1)"


@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_estimates_the_rated_payload(name: str) -> None:
    """Rated payload attached at 1 s: estimate within 3 % of the rating 1.5 s later (goal)."""
    desc, _, plant, robot, ctrl = robot_system(name, estimator=True)
    rated = desc.rated_payload_kg
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))

    def attach(p: Plant) -> None:
        if p.time >= 1.0 and p.payload_kg == 0.0:
            p.set_payload(rated)

    run_ticks(plant, ctrl, ref, 2.5 + 1.0, attach)
    err = abs(ctrl.payload_estimate_kg - rated)
    assert err <= 0.03 * rated, f"{name}: estimate {ctrl.payload_estimate_kg:.3f} kg of {rated}"


@pytest.mark.parametrize("name", ROBOTS)
def test_walks_a_few_steps(name: str) -> None:
    """6 s of crawl at the robot's derived default speed: no fall, feet advanced."""
    from quadarm.control.leg_ik import LegIK
    from quadarm.experiments.walk import WalkReference
    from quadarm.planning.crawl import CrawlPlanner

    desc, tu, plant, robot, ctrl = robot_system(name)
    meas0 = plant.measure()
    s0 = model_state(robot, meas0)
    yaw0 = float(np.arctan2(s0.R[1, 0], s0.R[0, 0]))
    arm = ArmTrajectory(home_arm(robot))
    planner = CrawlPlanner(tu.crawl, s0.com_W, s0.feet_W, yaw0, desc.foot_radius, arm)
    reference = WalkReference(planner, LegIK(desc), plant.dt)
    x0 = plant.ground_truth().p_base_W[0]
    run_ticks(plant, ctrl, reference, 6.0)
    gt = plant.ground_truth()
    assert not gt.trunk_on_ground
    assert gt.p_base_W[2] > 0.7 * tu.standing_height_m, f"{name}: trunk sank to {gt.p_base_W[2]}"
    assert planner.steps >= 4, f"{name}: {planner.steps} steps"
    travelled = gt.p_base_W[0] - x0
    expected = tu.crawl.speed_mps * (6.0 - tu.crawl.start_s)
    assert travelled > 0.5 * expected, f"{name}: {travelled:.3f} m of {expected:.3f} m"
