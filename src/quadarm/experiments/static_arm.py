"""Experiment A (paper Section VI-A, Fig. 8, Table II): the robot stands while the arm's SAA
joint follows a sinusoid; the CoM-Y oscillation is measured with and without the platform
controller's GRF optimization."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadarm.errors import check_range
from quadarm.experiments.common import RobotSetup, StandingReference, build_system, home_arm
from quadarm.experiments.loop import run_closed_loop
from quadarm.io.recorder import read_log
from quadarm.io.results import run_dir, write_config, write_metrics
from quadarm.planning.arm_trajectories import ArmTrajectory, JointSine

#: The paper's Table II [m]: RMS of the peak-to-peak CoM-Y oscillation.
PAPER_TABLE_II = {0.5: (0.0058, 0.0141), 0.6: (0.0060, 0.0142), 0.7: (0.0070, 0.0144)}


@dataclass(frozen=True)
class StaticArmConfig:
    """Experiment A.

    Attributes:
        freq_hz: SAA sinusoid frequency [Hz] (paper: 0.5, 0.6, 0.7).
        amplitude_rad: SAA sinusoid amplitude [rad] (paper: 0.5).
        duration_s: simulated time [s].
        motion_start_s: the arm starts moving at this time [s].
        settle_s: metrics ignore this long after the motion starts [s].
        optimization: the platform controller (True) or the joint-PD-only baseline (False).
        seed: sensor-noise seed.
        setup: robot, plant and controller settings.
    """

    freq_hz: float = 0.7
    amplitude_rad: float = 0.5
    duration_s: float = 12.0
    motion_start_s: float = 1.0
    settle_s: float = 2.0
    optimization: bool = True
    seed: int = 0
    setup: RobotSetup = field(default_factory=RobotSetup)

    def __post_init__(self) -> None:
        check_range("freq_hz (--freq)", self.freq_hz, 0.05, 2.0, "Hz")
        # SAA swings from home (−1.55) to home + 2A; Table I's upper limit is 0.52 rad
        check_range("amplitude_rad (--amplitude)", self.amplitude_rad, 0.0, 1.0, "rad")
        check_range("motion_start_s", self.motion_start_s, 0.0, 60.0, "s")
        check_range("settle_s", self.settle_s, 0.0, 60.0, "s")
        min_duration = self.motion_start_s + self.settle_s + 1.0 / self.freq_hz
        check_range("duration_s (--duration)", self.duration_s, min_duration, 3600.0, "s")


def rms_peak_to_peak(t: np.ndarray, y: np.ndarray, t_from: float, period: float) -> float:
    """RMS over whole periods (from ``t_from``) of each period's peak-to-peak value of ``y``."""
    n = int((t[-1] - t_from) // period)
    if n < 1:
        return float("nan")
    p2p = []
    for k in range(n):
        sel = (t >= t_from + k * period) & (t < t_from + (k + 1) * period)
        p2p.append(np.ptp(y[sel]))
    return float(np.sqrt(np.mean(np.square(p2p))))


def run(
    config: StaticArmConfig, out: Path | None = None, progress: bool | None = None
) -> dict[str, Any]:
    """Run experiment A; writes config.toml, log.h5, metrics.json and fig_com_y.png in ``out``."""
    out_dir = run_dir("static-arm", out)
    write_config(out_dir / "config.toml", config)
    plant, robot, controller = build_system(config.setup, config.optimization, "tde", config.seed)
    arm = ArmTrajectory(
        home_arm(robot),
        (JointSine(0, config.amplitude_rad, config.freq_hz, config.motion_start_s),),
    )
    reference = StandingReference(robot, plant.measure(), arm)
    label = f"static-arm {config.freq_hz} Hz {'with' if config.optimization else 'without'} opt."
    stats = run_closed_loop(
        plant, controller, reference, config.duration_s, out_dir / "log.h5", label=label,
        progress=progress, attrs={"experiment": "static-arm"},
    )  # fmt: skip
    log = read_log(out_dir / "log.h5")
    metrics = static_arm_metrics(config, log, stats)
    write_metrics(out_dir / "metrics.json", metrics)
    from quadarm.report.figures import com_y_figure

    com_y_figure([(log, label)], out_dir / "fig_com_y")
    metrics["out_dir"] = str(out_dir)
    return metrics


def static_arm_metrics(
    config: StaticArmConfig, log: dict[str, np.ndarray], stats
) -> dict[str, Any]:  # type: ignore[no-untyped-def]
    t = log["t"]
    t_from = config.motion_start_s + config.settle_s
    sel = t >= t_from
    rp = log["base_rpy"][sel, :2]
    return {
        "experiment": "static-arm",
        "freq_hz": config.freq_hz,
        "amplitude_rad": config.amplitude_rad,
        "optimization": config.optimization,
        "com_y_rms_p2p_m": rms_peak_to_peak(t, log["com_W"][:, 1], t_from, 1.0 / config.freq_hz),
        "com_y_rms_p2p_desired_m": rms_peak_to_peak(
            t, log["com_des_W"][:, 1], t_from, 1.0 / config.freq_hz
        ),
        "base_roll_pitch_rms_rad": float(np.sqrt(np.mean(np.sum(rp**2, axis=1))))
        if rp.size
        else float("nan"),
        **stats.metrics(),
        "settle_from_s": t_from,
        "seed": config.seed,
    }
