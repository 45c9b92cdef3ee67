"""Per-tick cost of the control loop, as medians and as ratios to bare MuJoCo stepping.

    python benchmarks/bench_tick.py [--ticks 2000] [--repeats 7] [--json out.json]

Each figure is the median over ``repeats`` blocks of ``ticks`` ticks of the time per tick, on a
standing robot under the platform controller with the TDE arm controller (experiment A's
setup, arm held). "bare MuJoCo" is ``mj_step`` on the same model with constant controls.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import mujoco
import numpy as np

from quadarm.control.contacts import flat_ground_contacts
from quadarm.control.grf import build_grf_qp, solve_grf
from quadarm.control.state import model_state
from quadarm.experiments.common import RobotSetup, StandingReference, build_system, home_arm
from quadarm.planning.arm_trajectories import ArmTrajectory


def _median_per_tick(fn, ticks: int, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(ticks):
            fn()
        times.append((time.perf_counter() - t0) / ticks)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()

    plant, robot, wbc = build_system(RobotSetup(world="oracle"))
    ref_fn = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    wbc.reset(plant.measure())

    def tick() -> None:
        meas = plant.measure()
        out = wbc.compute(meas, ref_fn(plant.time, meas))
        plant.apply(out.tau)
        plant.step()

    for _ in range(500):  # settle
        tick()
    bare_model = plant.model
    bare_data = mujoco.MjData(bare_model)
    bare_data.qpos[:] = plant.data.qpos
    bare_data.ctrl[:] = plant.data.ctrl

    meas = plant.measure()
    ref = ref_fn(plant.time, meas)
    s = model_state(robot, meas)
    platform = wbc.platform
    results = {
        "bare_mj_step_s": _median_per_tick(
            lambda: mujoco.mj_step(bare_model, bare_data), a.ticks, a.repeats
        ),
        "plant_measure_apply_step_s": _median_per_tick(
            lambda: (
                plant.measure(),
                plant.apply(plant.data.ctrl[plant.map.mj_u_idx]),
                plant.step(),
            ),
            a.ticks,
            a.repeats,
        ),
        "model_state_s": _median_per_tick(lambda: model_state(robot, meas), a.ticks, a.repeats),
        "grf_build_solve_s": _median_per_tick(
            lambda: solve_grf(
                build_grf_qp(
                    flat_ground_contacts(robot.desc.legs, s.feet_W, platform.config.grf),
                    s.com_W,
                    s.mass,
                    s.I_G,
                    np.zeros(3),
                    np.zeros(3),
                    platform.config.grf,
                )
            ),
            a.ticks,
            a.repeats,
        ),
        "leg_ik_s": _median_per_tick(
            lambda: platform.ik.solve((s.feet_W - s.q[:3]) @ s.R, platform._q_des),
            a.ticks,
            a.repeats,
        ),
        "controller_compute_s": _median_per_tick(
            lambda: wbc.compute(meas, ref), a.ticks, a.repeats
        ),
        "closed_loop_tick_s": _median_per_tick(tick, a.ticks, a.repeats),
    }
    bare = results["bare_mj_step_s"]
    print(f"{'component':32s} {'median [µs]':>12s} {'× bare mj_step':>15s}")
    for k, v in results.items():
        print(f"{k:32s} {v * 1e6:12.1f} {v / bare:15.1f}")
    rt = 1e-3 / results["closed_loop_tick_s"]
    print(f"closed loop: {rt:.1f}× faster than real time (1 kHz)")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({**results, "realtime_factor": rt}, fh, indent=2)


if __name__ == "__main__":
    main()
