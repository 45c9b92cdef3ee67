"""Experiment C (Section VI-C, Fig. 10): a point mass is attached to the arm tip while the
robot stands and the arm holds its pose; eq. (20) estimates it online and the estimate updates
the whole-body CoM the platform controller balances."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadarm.errors import check_range
from quadarm.estimation.online_payload import OnlinePayloadEstimator
from quadarm.experiments.common import RobotSetup, StandingReference, build_system, home_arm
from quadarm.experiments.loop import run_closed_loop
from quadarm.io.recorder import read_log
from quadarm.io.results import run_dir, write_config, write_metrics
from quadarm.planning.arm_trajectories import ArmTrajectory
from quadarm.robots.description import build_description
from quadarm.sim.plant import RATED_PAYLOAD_KG


@dataclass(frozen=True)
class PayloadExperimentConfig:
    """Experiment C.

    Attributes:
        mass_kg: attached point mass [kg], 0 … 10 (the arm's rating).
        attach_time_s: when it is attached [s] (paper: 3.75 s).
        duration_s: simulated time [s].
        seed: sensor-noise seed.
        setup: robot, plant and controller settings.
    """

    mass_kg: float = 5.0
    attach_time_s: float = 3.75
    duration_s: float = 10.0
    seed: int = 0
    setup: RobotSetup = field(default_factory=RobotSetup)

    def __post_init__(self) -> None:
        check_range("mass_kg (--mass)", self.mass_kg, 0.0, RATED_PAYLOAD_KG, "kg")
        check_range("attach_time_s (--attach-time)", self.attach_time_s, 1.0, 3600.0, "s")
        check_range(
            "duration_s (--duration)", self.duration_s, self.attach_time_s + 2.0, 7200.0, "s"
        )


def settling_time(t: np.ndarray, est: np.ndarray, true_mass: float, t_attach: float) -> float:
    """Time from attachment until the estimate stays within 10 % of the true mass [s]."""
    sel = t >= t_attach
    tt, ee = t[sel], est[sel]
    tol = 0.1 * max(true_mass, 1e-9)
    outside = np.flatnonzero(np.abs(ee - true_mass) > tol)
    if outside.size == 0:
        return 0.0
    if outside[-1] == ee.size - 1:
        return float("nan")  # never settled
    return float(tt[outside[-1] + 1] - t_attach)


def run(
    config: PayloadExperimentConfig, out: Path | None = None, progress: bool | None = None
) -> dict[str, Any]:
    """Run experiment C; writes config.toml, log.h5, metrics.json and fig10_payload.png."""
    out_dir = run_dir("payload", out)
    write_config(out_dir / "config.toml", config)
    estimator = OnlinePayloadEstimator(build_description(config.setup.mount))
    plant, robot, controller = build_system(
        config.setup, True, "tde", config.seed, payload_estimator=estimator
    )
    reference = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    attached = [False]

    def attach(t: float, plant_, _controller) -> None:  # type: ignore[no-untyped-def]
        if not attached[0] and t >= config.attach_time_s:
            plant_.set_payload(config.mass_kg)
            attached[0] = True

    stats = run_closed_loop(
        plant, controller, reference, config.duration_s, out_dir / "log.h5", hook=attach,
        label=f"payload {config.mass_kg} kg", progress=progress, attrs={"experiment": "payload"},
    )  # fmt: skip
    log = read_log(out_dir / "log.h5")
    t, est = log["t"], log["payload_est_kg"]
    last = t >= t[-1] - 2.0
    pre = (t >= config.attach_time_s - 1.0) & (t < config.attach_time_s)
    estimated = float(np.mean(est[last]))
    # the CoM the platform balances includes the estimate: model CoM vs plant ground truth
    com_gap = np.linalg.norm(log["com_model_W"][last] - log["com_W"][last], axis=1)
    robot_no_payload = type(robot)(robot.desc)
    q_final = robot.q_from(log["q"][-1], log["base_pos_W"][-1])
    com_shift = np.linalg.norm(robot.com(q_final)[0] - robot_no_payload.com(q_final)[0])
    metrics: dict[str, Any] = {
        "experiment": "payload",
        "true_mass_kg": config.mass_kg,
        "estimated_mass_kg": estimated,
        "abs_error_kg": abs(estimated - config.mass_kg),
        "settling_time_s": settling_time(t, est, config.mass_kg, config.attach_time_s),
        "pre_attach_abs_error_kg": float(np.mean(np.abs(est[pre]))) if pre.any() else float("nan"),
        "com_updated": bool(robot.payload_kg > 0.5 * config.mass_kg and com_shift > 1e-3)
        if config.mass_kg > 0
        else bool(robot.payload_kg < 0.5),
        "model_com_shift_m": float(com_shift),
        "model_vs_true_com_gap_m": float(com_gap.mean()),
        "attach_time_s": config.attach_time_s,
        **stats.metrics(),
        "seed": config.seed,
    }
    write_metrics(out_dir / "metrics.json", metrics)
    from quadarm.report.figures import payload_figure

    payload_figure(log, config.mass_kg, out_dir / "fig10_payload")
    metrics["out_dir"] = str(out_dir)
    return metrics
