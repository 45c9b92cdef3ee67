"""Experiment B (Section VI-B, Fig. 9): SAA, SFE and HR track sinusoids of different
frequencies and amplitudes while the robot stands under the platform controller; the other
arm joints hold. No gravity compensation: the time-delay estimate has to reject it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from quadarm.errors import ConfigError, UnknownNameError, check_range
from quadarm.experiments.base import Experiment, Log, Setup
from quadarm.experiments.common import RobotSetup, describe, require_arm
from quadarm.experiments.paper import CaseResult, PaperCase, PaperSection

if TYPE_CHECKING:
    from quadarm.experiments.loop import LoopStats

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
        motions: (arm joint index, amplitude [rad], frequency [Hz]) of the tracked sinusoids.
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
        require_arm(self.setup, "arm-tracking")
        if self.controller not in ("tde", "pd"):
            raise UnknownNameError(
                f"unknown controller {self.controller!r} (--controller); valid: tde, pd"
            )
        check_range("motion_start_s (--motion-start-s)", self.motion_start_s, 0.0, 60.0, "s")
        check_range("settle_s (--settle-s)", self.settle_s, 0.0, 60.0, "s")
        check_range(
            "duration_s (--duration-s)", self.duration_s, self.motion_start_s + self.settle_s + 1,
            3600.0, "s",
        )  # fmt: skip
        n_arm = len(describe(self.setup).arm_joints)
        for j, a, f in self.motions:
            check_range("motion joint", j, 0, n_arm - 1)
            check_range("motion amplitude", abs(a), 0.0, 1.5, "rad")
            check_range("motion frequency", f, 0.01, 3.0, "Hz")


def joint_label(name: str) -> str:
    """A joint's short upper-case label: ``arm_saa`` → ``SAA``."""
    return name.removeprefix("arm_").upper()


class ArmTracking(Experiment):
    """Experiment B: shoulder and humerus joints track sinusoids while the robot stands."""

    name = "arm-tracking"
    needs_arm = True
    description = "Experiment B: SAA, SFE, HR track sinusoids while the robot stands (Fig. 9)."
    Config = ArmTrackingConfig
    deprecated_flags: ClassVar[Mapping[str, str]] = {"--duration": "duration_s"}
    paper = PaperSection(
        key="B",
        title="Experiment B — arm tracking (Fig. 9)",
        paper_text="Fig. 9 shows SAA, SFE and HR tracking sinusoids of different frequencies with "
        "the time-delay controller and no gravity compensation; the paper states that gravity is "
        "rejected and tracking is not disturbed (no number is given).",
        figures=("B-tracking-tde/fig9_tracking.png", "B-tracking-pd/fig9_tracking.png"),
    )

    def build(self, config: ArmTrackingConfig) -> Setup:
        from quadarm.experiments.common import StandingReference, build_system, home_arm
        from quadarm.planning.arm_trajectories import ArmTrajectory, JointSine, fit_sines

        plant, robot, controller = build_system(config.setup, True, config.controller, config.seed)
        q_hold = home_arm(robot)
        sines = fit_sines(
            tuple(JointSine(j, a, f, config.motion_start_s) for j, a, f in config.motions),
            plant.desc,
        )
        lo, hi = robot.lower[robot.arm_slice], robot.upper[robot.arm_slice]
        for s in sines:
            ends = q_hold[s.joint] + np.array([0.0, 2 * s.amplitude])
            if ends.min() < lo[s.joint] or ends.max() > hi[s.joint]:
                raise ConfigError(
                    f"motion of {robot.desc.arm_joints[s.joint]} spans {ends.round(3).tolist()} "
                    f"rad, outside the joint's range [{lo[s.joint]}, {hi[s.joint]}]"
                )
        reference = StandingReference(robot, plant.measure(), ArmTrajectory(q_hold, sines))
        label = f"arm-tracking ({config.controller})"
        return Setup(plant, robot, controller, reference, config.duration_s, label=label)

    def metrics(
        self, config: ArmTrackingConfig, log: Log, stats: LoopStats, setup: Setup
    ) -> dict[str, Any]:
        robot = setup.robot
        t = log["t"]
        sel = t >= config.motion_start_s + config.settle_s
        err = log["arm_q_des"][sel] - log["q"][sel, robot.arm_slice]
        names = [joint_label(n) for n in robot.desc.arm_joints]
        measured = bool(sel.any())  # a run that fell before the settling ends measures nothing
        nan = float("nan")
        return {
            "experiment": "arm-tracking",
            "controller": config.controller,
            "rms_error_rad": {
                n: float(np.sqrt(np.mean(err[:, k] ** 2))) if measured else nan
                for k, n in enumerate(names)
            },
            "max_error_rad": {
                n: float(np.abs(err[:, k]).max()) if measured else nan for k, n in enumerate(names)
            },
            "motions": [
                {"joint": names[j], "amplitude_rad": a, "freq_hz": f} for j, a, f in config.motions
            ],
            **stats.metrics(),
            "seed": config.seed,
        }

    def figures(self, config: ArmTrackingConfig, log: Log, setup: Setup, out_dir: Path) -> None:
        from quadarm.report.figures import tracking_figure

        robot = setup.robot
        names = [joint_label(n) for n in robot.desc.arm_joints]
        tracking_figure(
            log, [j for j, _, _ in config.motions], names, out_dir / "fig9_tracking",
            arm_start=robot.arm_slice.start,
        )  # fmt: skip

    # ------------------------------------------------------------------ the paper
    def paper_cases(self, quick: bool) -> tuple[PaperCase, ...]:
        duration = 5.0 if quick else 12.0
        return tuple(
            PaperCase(f"B-{c}", (("controller", c), ("duration_s", duration)),
                      f"B-tracking-{c}", f"{c.upper()} arm controller")
            for c in ("tde", "pd")
        )  # fmt: skip

    def paper_goals(self, results: Sequence[CaseResult]) -> list[dict[str, Any]]:
        from quadarm.report.goals import tracking_goals

        by_controller = {r.metrics["controller"]: r.metrics for r in results if r.ok}
        if set(by_controller) != {"tde", "pd"}:
            return []
        return tracking_goals(by_controller["tde"], by_controller["pd"])


EXPERIMENT = ArmTracking()
