"""The tick's records made with positional arguments (keywords cost ≈ 0.5 µs a call there):
each field holds what its name says, checked against the values it is made of."""

from __future__ import annotations

import numpy as np

from conftest import ROBOTS
from quadarm.bench import run_scenario, walk_scenario


def test_walk_tick_records_name_their_fields() -> None:
    sc = walk_scenario(ROBOTS[0], "realistic")
    run_scenario(sc, 25, 0)  # the crawl under way (its wait, then 3 × 25 ticks)
    plant, ctrl, reference = sc.plant, sc.controller, sc.reference
    planner = reference.planner
    meas = sc.sensing.measure(plant, planner.stance)
    # the EKF's estimate (ekf_kernel.FastTick.estimate)
    o = sc.sensing._kernel.out
    assert np.array_equal(meas.p_base_W, o[0:3]) and np.array_equal(meas.quat_base_xyzw, o[3:7])
    assert np.array_equal(meas.R_base_to_world, o[7:16].reshape(3, 3))
    assert np.array_equal(meas.v_base_W, o[16:19]) and np.array_equal(meas.w_base_B, o[19:22])
    # the crawl planner's reference (CrawlPlanner._reference)
    ref = reference(plant.time, meas)
    assert np.array_equal(ref.com_W, planner.com) and np.array_equal(ref.com_vel_W, planner.com_vel)
    assert np.array_equal(ref.stance, planner.stance) and ref.stance.dtype == bool
    assert ref.R_base_W.shape == (3, 3) and ref.w_base_W.shape == (3,)
    arm_q, arm_qd, arm_qdd = planner.arm(plant.time)
    assert np.array_equal(ref.arm_q, arm_q) and np.array_equal(ref.arm_qd, arm_qd)
    assert np.array_equal(ref.arm_qdd, arm_qdd)
    feet = planner.feet.shape  # (legs, 3)
    assert ref.feet_W.shape == ref.feet_vel_W.shape == ref.feet_acc_W.shape == feet
    assert np.array_equal(ref.feet_W[ref.stance], planner.feet[ref.stance])
    # the controller's output (WholeBodyController.compute)
    out = ctrl.compute(meas, ref)
    sol = ctrl.platform._previous
    assert sol is not None and out.qp_ok == sol.ok and out.qp_fallback == sol.fallback_used
    assert out.qp_time_s == sol.solve_time_s and out.cone_margin_N == sol.min_cone_margin
    assert np.array_equal(out.com_W, ctrl.state.com_W) and out.com_W is not ctrl.state.com_W
    assert out.tau.shape == (ctrl.robot.n_joints,) and out.forces_W.shape == feet
    # the plant's ground truth (compiled gather) and oracle reading
    gt = plant.ground_truth(contacts=True)
    d = plant.data
    assert gt.t == d.time and gt.payload_kg == plant.payload_kg
    assert np.array_equal(gt.com_W, d.subtree_com[plant.trunk_id])
    assert np.array_equal(gt.p_base_W, d.qpos[:3]) and gt.trunk_on_ground is False
    assert np.array_equal(gt.R_base_to_world, d.xmat[plant.trunk_id].reshape(3, 3))
    assert np.array_equal(gt.feet_W, d.site_xpos[plant.foot_site_ids])
