"""Accuracy of the base-state estimator in the crawl and standing, open loop.

    python benchmarks/ekf_walk_accuracy.py [--duration 60] [--speed 0.10] [--stand]
        [--cache DIR] [--seed 0] [--robot hyq-hyarm] [--json out.json]
        [--no-rolling] [--slip-speed 0.1] [--no-force]

The walk experiment's crawl (hyq-hyarm, arm moving, :class:`~quadarm.experiments.walk.Walk`)
runs with its controller on the oracle measurement (``plant.measure()``); HyQ's real sensors
(:class:`~quadarm.sim.sensors.RealSensors`) read the same plant every tick and the estimator of
:func:`~quadarm.sim.sensing.make_estimated_sensing` runs alongside with the schedule's stance
flags (the last reference's, as the integrated loop passes them). Because the estimate does not
feed back, the sensor readings are recorded once (``--cache``: kept as ``.npz`` and reused) and
the estimator replays them (:meth:`EstimatedSensing.update`; the same numbers as calling
``measure(plant, stance)`` in the loop). ``--no-rolling --slip-speed 0`` is the estimator
before the foot model and the slide check (schedule and force contact, fixed feet).

Printed metrics (the issue's goals in brackets):

* ``velocity_rmse_mps``: RMS over the run of ``‖v̂ − v‖`` (3-D) [≤ 0.02 m/s];
* ``drift_ratio``: horizontal ``‖p̂ − p‖`` at the end over the distance walked (the truth's
  horizontal displacement from the start) [≤ 2 %];
* ``yaw_drift_rad_per_min``: ``|yaw(R̂ Rᵀ)|`` at the end per minute of the run [≤ 0.02];
* standing (``--stand``, the standing reference with the arm held): ``horizontal_drift_m``
  [≤ 0.01 m over 60 s].
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from quadarm.interfaces import ImuMeasurement, ImuSample
from quadarm.sim.sensing import SensingConfig, make_estimated_sensing


def _simulate(
    duration: float, speed: float, stand: bool, seed: int, robot: str
) -> dict[str, np.ndarray]:
    """Run the loop once; every tick's raw reading, schedule stance and ground truth."""
    from quadarm.experiments.common import (
        RobotSetup,
        StandingReference,
        build_system,
        home_arm,
    )
    from quadarm.experiments.walk import Walk, WalkConfig
    from quadarm.planning.arm_trajectories import ArmTrajectory

    if stand:
        plant, model, controller = build_system(RobotSetup(robot=robot), seed=seed)
        reference = StandingReference(model, plant.measure(), ArmTrajectory(home_arm(model)))
    else:
        cfg = WalkConfig(
            speed_mps=speed, duration_s=duration, arm_motion="sine", seed=seed,
            setup=RobotSetup(robot=robot),
        )  # fmt: skip
        s = Walk().build(cfg)
        plant, controller, reference = s.plant, s.controller, s.reference
    sensing = make_estimated_sensing(plant, SensingConfig())
    keys = ("q", "qd", "tau", "imu", "stance", "R", "v", "p", "feet")
    rec: dict[str, list] = {k: [] for k in keys}
    raw = (sensing.reset(plant), sensing.last)[1]
    assert raw is not None
    gt = plant.ground_truth()
    start = {"raw": raw, "R": gt.R_base_to_world, "v": plant.data.qvel[:3].copy(), "p": gt.p_base_W}
    meas = plant.measure()
    controller.reset(meas)
    stance = np.ones(4, dtype=bool)
    for _ in range(round(duration / plant.dt)):
        raw = sensing.sensors.measure(plant)  # what sensing.measure(plant, stance) reads
        rec["q"].append(raw.q)
        rec["qd"].append(raw.qd)
        rec["tau"].append(raw.tau)
        rec["imu"].append(np.r_[raw.imu.t, raw.imu.dt, raw.imu.gyro_B, raw.imu.acc_B])
        rec["stance"].append(stance.copy())
        gt = plant.ground_truth()
        rec["R"].append(gt.R_base_to_world)
        rec["v"].append(plant.data.qvel[:3].copy())
        rec["p"].append(gt.p_base_W)
        rec["feet"].append(gt.feet_W)
        meas = plant.measure()
        ref = reference(plant.time, meas)
        stance = np.asarray(ref.stance, dtype=bool)
        plant.apply(controller.compute(meas, ref).tau)
        plant.step()
    out = {k: np.array(v) for k, v in rec.items()}
    r0 = start["raw"]
    out["start_raw"] = np.r_[r0.t, r0.imu.t, r0.imu.dt, r0.imu.gyro_B, r0.imu.acc_B]
    out["start_q"], out["start_qd"], out["start_tau"] = r0.q, r0.qd, r0.tau
    out["start_R"], out["start_v"], out["start_p"] = start["R"], start["v"], start["p"]
    return out


def _reading(t: float, q, qd, tau, imu: np.ndarray) -> ImuMeasurement:  # type: ignore[no-untyped-def]
    sample = ImuSample(float(imu[0]), float(imu[1]), imu[2:5], imu[5:8])
    nan3 = np.full(3, np.nan)
    return ImuMeasurement(
        t=t, q=q, qd=qd, tau=tau, p_base_W=nan3, quat_base_xyzw=np.full(4, np.nan),
        R_base_to_world=np.full((3, 3), np.nan), v_base_W=nan3, w_base_B=sample.gyro_B,
        imu=sample,
    )  # fmt: skip


def recording(
    duration: float,
    speed: float,
    stand: bool,
    seed: int,
    cache: Path | None,
    robot: str = "hyq-hyarm",
) -> dict[str, np.ndarray]:
    """The recorded run (from ``cache`` when it holds one with these settings)."""
    kind = "stand" if stand else "walk"
    tag = "" if robot == "hyq-hyarm" else f"{robot}_"
    name = f"ekf_{tag}{kind}_{duration:g}s_{speed:g}_{seed}.npz"
    if cache is not None and (cache / name).exists():
        with np.load(cache / name) as f:
            return dict(f)
    rec = _simulate(duration, speed, stand, seed, robot)
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
        np.savez(cache / name, **rec)
    return rec


def evaluate(
    rec: dict[str, np.ndarray], config: SensingConfig | None = None, robot: str = "hyq-hyarm"
) -> dict[str, float]:
    """Replay the estimator on a recording; the metrics of the module docstring."""
    from quadarm.experiments.common import RobotSetup, build_system

    plant = build_system(RobotSetup(robot=robot))[0]  # for the sensing's description
    sensing = make_estimated_sensing(plant, config or SensingConfig())
    s = rec["start_raw"]
    raw0 = _reading(float(s[0]), rec["start_q"], rec["start_qd"], rec["start_tau"], s[1:])
    sensing.start(raw0, rec["start_R"], rec["start_v"], rec["start_p"])
    n = len(rec["q"])
    ev = np.empty((n, 3))
    ep = np.empty((n, 3))
    yaw = np.empty(n)
    t0 = time.perf_counter()
    for k in range(n):
        raw = _reading(float(rec["imu"][k, 0]), rec["q"][k], rec["qd"][k], rec["tau"][k],
                       rec["imu"][k])  # fmt: skip
        est = sensing.update(raw, rec["stance"][k])
        ev[k] = est.v_base_W - rec["v"][k]
        ep[k] = est.p_base_W - rec["p"][k]
        E = est.R_base_to_world @ rec["R"][k].T
        yaw[k] = np.arctan2(E[1, 0] - E[0, 1], E[0, 0] + E[1, 1])
    wall = time.perf_counter() - t0
    dt = float(rec["imu"][0, 1])
    minutes = n * dt / 60.0
    dist = float(np.linalg.norm(rec["p"][-1, :2] - rec["p"][0, :2]))
    return {
        "ticks": n,
        "velocity_rmse_mps": float(np.sqrt(np.mean(np.sum(ev**2, axis=1)))),
        "horizontal_drift_m": float(np.linalg.norm(ep[-1, :2])),
        "distance_m": dist,
        "drift_ratio": float(np.linalg.norm(ep[-1, :2]) / max(dist, 1e-9)),
        "yaw_drift_rad_per_min": float(abs(yaw[-1]) / minutes),
        "height_error_rms_m": float(np.sqrt(np.mean(ep[:, 2] ** 2))),
        "estimator_us_per_tick": 1e6 * wall / n,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--speed", type=float, default=0.10)
    ap.add_argument("--stand", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--robot", default="hyq-hyarm")
    ap.add_argument("--no-rolling", action="store_true", help="SensingConfig(rolling=False)")
    ap.add_argument("--slip-speed", type=float, default=None, help="slip_speed_mps (0: off)")
    ap.add_argument("--no-force", action="store_true", help="force_contact=False")
    ap.add_argument("--cache", type=Path, default=None)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    rec = recording(a.duration, a.speed, a.stand, a.seed, a.cache, a.robot)
    kw: dict[str, object] = {"rolling": not a.no_rolling, "force_contact": not a.no_force}
    if a.slip_speed is not None:
        kw["slip_speed_mps"] = a.slip_speed
    res = evaluate(rec, SensingConfig(**kw), robot=a.robot)  # type: ignore[arg-type]
    for k, v in res.items():
        print(f"{k:24s} {v:.6g}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=2)


if __name__ == "__main__":
    main()
