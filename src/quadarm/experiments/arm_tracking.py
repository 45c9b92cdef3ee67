"""Experiment B (Section VI-B, Fig. 9): SAA, SFE and HR track sinusoids of different
frequencies and amplitudes while the robot stands under the platform controller; the other
arm joints hold. No gravity compensation: the time-delay estimate has to reject it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from quadarm.errors import UnknownNameError, check_range
from quadarm.experiments.common import RobotSetup, StandingReference, build_system, home_arm
from quadarm.experiments.loop import run_closed_loop
from quadarm.io.recorder import read_log
from quadarm.io.results import run_dir, write_config, write_metrics
from quadarm.planning.arm_trajectories import ArmTrajectory, JointSine
from quadarm.robots.hyarm import ARM_JOINTS

#: (joint index, amplitude [rad], frequency [Hz]): SAA swings 0.4 rad to the side at 0.3 Hz,
#: SFE raises/lowers the upper arm by 0.3 rad at 0.5 Hz, HR rolls 0.4 rad at 0.4 Hz. From the
#: home pose every motion stays inside Table I's ranges.
DEFAULT_MOTIONS: tuple[tuple[int, float, float], ...] = (
    (0, 0.4, 0.3),
    (1, 0.3, 0.5),
    (2, -0.4, 0.4),
)


@dataclass(frozen=True)
class ArmTrackingConfig:
    """Experiment B.

    Attributes:
        duration_s: simulated time [s].
        controller: ``tde`` (eqs. 17–19) or ``pd`` (the same gains and M̄ without Ĥ).
        motions: (joint, amplitude [rad], frequency [Hz]) of the tracked sinusoids.
        motion_start_s: the arm starts moving at this time [s].
        settle_s: errors are measured from ``motion_start_s + settle_s`` [s].
        seed: sensor-noise seed.
        setup: robot, plant and controller settings.
    """

    duration_s: float = 12.0
    controller: Literal["tde", "pd"] = "tde"
    motions: tuple[tuple[int, float, float], ...] = DEFAULT_MOTIONS
    motion_start_s: float = 1.0
    settle_s: float = 1.0
    seed: int = 0
    setup: RobotSetup = field(default_factory=RobotSetup)

    def __post_init__(self) -> None:
        if self.controller not in ("tde", "pd"):
            raise UnknownNameError(
                f"unknown controller {self.controller!r} (--controller); valid: tde, pd"
            )
        check_range(
            "duration_s (--duration)", self.duration_s, self.motion_start_s + self.settle_s + 1,
            3600.0, "s",
        )  # fmt: skip
        for j, a, f in self.motions:
            check_range("motion joint", j, 0, 5)
            check_range("motion amplitude", abs(a), 0.0, 1.5, "rad")
            check_range("motion frequency", f, 0.01, 3.0, "Hz")


def run(
    config: ArmTrackingConfig, out: Path | None = None, progress: bool | None = None
) -> dict[str, Any]:
    """Run experiment B; writes config.toml, log.h5, metrics.json and fig9_tracking.png."""
    out_dir = run_dir("arm-tracking", out)
    write_config(out_dir / "config.toml", config)
    plant, robot, controller = build_system(config.setup, True, config.controller, config.seed)
    q_hold = home_arm(robot)
    sines = tuple(JointSine(j, a, f, config.motion_start_s) for j, a, f in config.motions)
    trajectory = ArmTrajectory(q_hold, sines)
    lo, hi = robot.lower[robot.arm_slice], robot.upper[robot.arm_slice]
    for s in sines:
        ends = q_hold[s.joint] + np.array([0.0, 2 * s.amplitude])
        if ends.min() < lo[s.joint] or ends.max() > hi[s.joint]:
            raise UnknownNameError(
                f"motion of {ARM_JOINTS[s.joint]} spans {ends.round(3).tolist()} rad, outside "
                f"Table I's range [{lo[s.joint]}, {hi[s.joint]}]"
            )
    reference = StandingReference(robot, plant.measure(), trajectory)
    stats = run_closed_loop(
        plant, controller, reference, config.duration_s, out_dir / "log.h5",
        label=f"arm-tracking ({config.controller})", progress=progress,
        attrs={"experiment": "arm-tracking"},
    )  # fmt: skip
    log = read_log(out_dir / "log.h5")
    t = log["t"]
    sel = t >= config.motion_start_s + config.settle_s
    err = log["arm_q_des"][sel] - log["q"][sel, 12:]
    names = [n.upper() for n in ARM_JOINTS]
    metrics: dict[str, Any] = {
        "experiment": "arm-tracking",
        "controller": config.controller,
        "rms_error_rad": {n: float(np.sqrt(np.mean(err[:, k] ** 2))) for k, n in enumerate(names)},
        "max_error_rad": {n: float(np.abs(err[:, k]).max()) for k, n in enumerate(names)},
        "motions": [
            {"joint": names[j], "amplitude_rad": a, "freq_hz": f} for j, a, f in config.motions
        ],
        **stats.metrics(),
        "seed": config.seed,
    }
    write_metrics(out_dir / "metrics.json", metrics)
    from quadarm.report.figures import tracking_figure

    tracking_figure(log, [j for j, _, _ in config.motions], names, out_dir / "fig9_tracking")
    metrics["out_dir"] = str(out_dir)
    return metrics
