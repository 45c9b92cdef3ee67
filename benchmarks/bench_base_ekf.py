"""Per-tick cost of the real sensors and the base-state EKF, as medians.

    python benchmarks/bench_base_ekf.py [--ticks 2000] [--repeats 7] [--json out.json]

A standing HyQ + HyArm (platform + TDE controllers on ground truth) is settled for 0.5 s; then
``ticks`` sensor readings (HyQ's sensors: KVH IMU, 80 000-count encoders, torque noise) are
recorded with the schedule's stance (all feet: four measured feet, the correction's largest
case). Each figure is the median over ``repeats`` passes of the time per tick of:

* ``sensing_fast_us``: :meth:`EstimatedSensing.update` with the compiled kernel — the
  estimator's whole per-tick cost, ``EstimatedSensing.measure`` minus ``RealSensors.measure``
  (kinematics, contact, foot model, propagate, correct, the output ``Measurement``; the goal is
  ≤ 20 µs);
* ``sensing_reference_us``: the same with the NumPy/Pinocchio reference (``fast=False``);
* ``…_cpu_us``: the same two as this thread's CPU time (``time.thread_time``): on a machine
  shared with other jobs the wall-clock figures include the time the thread waits for a core;
  the CPU times do not (they vary less, not at all with the load's waits);
* the reference's parts: ``InvariantEkf.update`` (leg FK + propagate + correct + estimate),
  ``propagate``, leg FK, ``correct``, ``estimate``, ``ContactEstimator.update`` (leg Jacobians,
  gravity torques and foot forces), and ``RealSensors.measure``.

The first call of the kernel loads (or, after a change, compiles) it: one warm-up pass runs
before the timed ones.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from dataclasses import replace

import numpy as np

from quadarm.estimation.base_ekf import EkfConfig, InvariantEkf
from quadarm.estimation.legs import ContactEstimator
from quadarm.experiments.common import RobotSetup, StandingReference, build_system, home_arm
from quadarm.planning.arm_trajectories import ArmTrajectory
from quadarm.sim.sensing import SensingConfig, make_estimated_sensing
from quadarm.sim.sensors import RealSensors


def _median_us(fn, items, repeats: int, clock=time.perf_counter) -> float:
    times = []
    for _ in range(repeats):
        t0 = clock()
        for it in items:
            fn(it)
        times.append((clock() - t0) / len(items))
    return 1e6 * statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()

    plant, robot, wbc = build_system(RobotSetup())
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    wbc.reset(plant.measure())

    def tick() -> None:
        meas = plant.measure()
        plant.apply(wbc.compute(meas, ref(plant.time, meas)).tau)
        plant.step()

    for _ in range(500):
        tick()
    sensors = RealSensors(plant)
    spec = sensors.imu_spec
    cfg = EkfConfig.for_imu(spec.gyro, spec.acc, encoder_std_rad=sensors.config.encoder_std_rad)
    ekf = InvariantEkf(plant.desc, cfg)
    contact = ContactEstimator(plant.desc)
    raws = []
    for _ in range(a.ticks):
        tick()
        raws.append(sensors.measure(plant))
    gt = plant.ground_truth()
    start = replace(raws[0], p_base_W=gt.p_base_W, R_base_to_world=gt.R_base_to_world,
                    v_base_W=np.zeros(3))  # fmt: skip
    stance = np.ones(4, dtype=bool)
    n = plant.desc.n_leg_joints

    def reset() -> None:
        ekf.reset(start)

    reset()
    res: dict[str, float] = {}
    for fast in (True, False):
        sensing = make_estimated_sensing(plant, SensingConfig(fast=fast))
        sensing.start(start, gt.R_base_to_world, np.zeros(3), gt.p_base_W)
        for m in raws[:10]:  # warm-up: loads the compiled kernel
            sensing.update(m, stance)
        sensing.start(start, gt.R_base_to_world, np.zeros(3), gt.p_base_W)
        key = "sensing_fast" if fast else "sensing_reference"
        res[f"{key}_us"] = _median_us(lambda m, s=sensing: s.update(m, stance), raws, a.repeats)
        res[f"{key}_cpu_us"] = _median_us(
            lambda m, s=sensing: s.update(m, stance), raws, a.repeats, time.thread_time
        )
    res["ekf_update_us"] = _median_us(lambda m: ekf.update(m, stance), raws, a.repeats)
    reset()
    res["propagate_us"] = _median_us(lambda m: ekf.propagate(m.imu), raws, a.repeats)
    res["leg_fk_us"] = _median_us(lambda m: ekf.legs.feet(m.q[:n]), raws, a.repeats)
    reset()
    feet = [ekf.legs.feet(m.q[:n]).copy() for m in raws]
    res["correct_us"] = _median_us(lambda s: ekf.correct(s, stance), feet, a.repeats)
    res["estimate_us"] = _median_us(ekf.estimate, raws, a.repeats)
    R = gt.R_base_to_world
    res["contact_estimator_us"] = _median_us(
        lambda m: contact.update(m.q[:n], m.tau[:n], R, stance), raws, a.repeats
    )
    res["real_sensors_us"] = _median_us(lambda _: sensors.measure(plant), raws, a.repeats)
    res["load_average_1min"] = os.getloadavg()[0]
    for k, v in res.items():
        print(f"{k:24s} {v:8.1f}" + ("" if k.startswith("load") else " µs"))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=2)


if __name__ == "__main__":
    main()
