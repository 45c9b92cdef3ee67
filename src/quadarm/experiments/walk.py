"""Experiment D (Section VI-D): static walking (crawl) with the arm moving and, optionally, a
payload attached during the walk and estimated online."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from quadarm.errors import ConfigError, UnknownNameError, check_range
from quadarm.experiments.base import Experiment, Log, Setup
from quadarm.experiments.common import RobotSetup, describe, rated_payload_kg
from quadarm.experiments.paper import CaseResult, PaperCase, PaperSection, PaperVideo
from quadarm.planning.crawl import CrawlConfig

if TYPE_CHECKING:
    from quadarm.control.leg_ik import LegIK
    from quadarm.experiments.loop import LoopStats
    from quadarm.interfaces import Measurement, Reference
    from quadarm.planning.crawl import CrawlPlanner


@dataclass(frozen=True)
class WalkConfig:
    """Experiment D.

    Attributes:
        speed_mps: commanded forward speed [m/s]; None: the gait's, the robot's derived
            crawl speed (hyq-hyarm 0.12, anymal-kinova 0.101; `quadarm model --robot NAME`).
        yaw_rate_rps: commanded yaw rate [rad/s] (turning is not tuned: expect higher torques).
        duration_s: simulated time [s].
        arm_motion: ``none`` (arm held) or ``sine`` (SAA 0.5 rad at 0.5 Hz from the home pose,
            as experiment A's ``--arm-pose home``).
        payload_kg: point mass attached at the arm tip at ``attach_time_s`` (0: none) [kg].
        attach_time_s: attachment time [s].
        estimate_payload: run the online payload estimator (eq. 20) and balance with it.
        seed: sensor-noise seed.
        gait: crawl parameters (its ``speed_mps`` and ``yaw_rate_rps`` are set from the two
            fields above when the config is made; left at the defaults, its step length,
            clearance and margin are the robot's derived ones, :mod:`quadarm.control.tuning`).
        setup: robot, plant and controller settings.
    """

    speed_mps: float | None = None
    yaw_rate_rps: float = 0.0
    duration_s: float = 60.0
    arm_motion: Literal["none", "sine"] = "sine"
    payload_kg: float = 0.0
    attach_time_s: float = 5.0
    estimate_payload: bool = True
    seed: int = 0
    gait: CrawlConfig = field(default_factory=CrawlConfig)
    setup: RobotSetup = field(default_factory=RobotSetup)

    def __post_init__(self) -> None:
        if self.arm_motion not in ("none", "sine"):
            raise UnknownNameError(
                f"unknown arm motion {self.arm_motion!r} (--arm-motion); valid: none, sine"
            )
        desc = describe(self.setup)
        if desc.n_arm == 0:  # a base alone walks with no arm motion and no payload estimator
            object.__setattr__(self, "arm_motion", "none")
            object.__setattr__(self, "estimate_payload", False)
        rated = rated_payload_kg(desc)
        check_range("payload_kg (--payload-kg)", self.payload_kg, 0.0, rated, "kg")
        check_range("duration_s (--duration-s)", self.duration_s, 1.0, 3600.0, "s")
        check_range("attach_time_s (--attach-time-s)", self.attach_time_s, 0.0, 3600.0, "s")
        gait = self.gait
        derived = gait == CrawlConfig()  # the robot's own (hyq-hyarm's is the default)
        if derived:
            from quadarm.control.tuning import tuning

            gait = tuning(describe(self.setup), self.setup.plant.armature).crawl
        speed = gait.speed_mps if self.speed_mps is None else self.speed_mps
        object.__setattr__(self, "speed_mps", speed)  # None: the gait's (the robot's, derived)
        try:  # validates speed and yaw rate with the gait
            gait = replace(gait, speed_mps=speed, yaw_rate_rps=self.yaw_rate_rps)
        except ConfigError as exc:
            if not derived:
                raise
            raise ConfigError(
                f"{exc}; {self.setup.robot}'s own gait: --speed-mps {gait.speed_mps:.3g}"
            ) from exc
        object.__setattr__(self, "gait", gait)

    @property
    def crawl(self) -> CrawlConfig:
        """The gait that runs (the same as ``gait``)."""
        return self.gait


class WalkReference:
    """Adapter: measured feet from the encoders and the base pose, then the crawl planner."""

    def __init__(self, planner: CrawlPlanner, ik: LegIK, dt: float) -> None:
        self.planner = planner
        self.ik = ik
        self.dt = dt
        self.leg_shape = ik.q_idx.shape  # (feet, joints per leg); leg joints come first in q
        self.n_leg_joints = ik.q_idx.size

    def __call__(self, t: float, meas: Measurement) -> Reference:
        leg_q = meas.q[: self.n_leg_joints].reshape(self.leg_shape)
        feet_W = self.ik.foot_positions_W(leg_q, meas.R_base_to_world, meas.p_base_W)
        return self.planner.reference(t, feet_W, self.dt)


class Walk(Experiment):
    """Experiment D: static walking (crawl) with the arm moving and an optional payload."""

    name = "walk"
    description = (
        "Experiment D: static walking (crawl) with the arm moving and an optional payload."
    )
    Config = WalkConfig
    main_metric = "mean_speed_mps"
    deprecated_flags: ClassVar[Mapping[str, str]] = {
        "--speed": "speed_mps", "--yaw-rate": "yaw_rate_rps", "--duration": "duration_s",
        "--attach-time": "attach_time_s",
    }  # fmt: skip
    paper = PaperSection(
        key="D",
        title="Experiment D — walking with the arm moving",
        paper_text="Walking (static crawl) with the arm moving is shown only in the video; the "
        "paper had to walk slowly because the hip joints came very close to their torque limits "
        "under the arm's unbalanced load.",
        figures=("D-walk/fig_walk.png", "D-walk-payload/fig_walk.png"),
    )

    def build(self, config: WalkConfig) -> Setup:
        from quadarm.control.leg_ik import LegIK
        from quadarm.control.state import model_state
        from quadarm.estimation.online_payload import OnlinePayloadEstimator
        from quadarm.experiments.common import build_system, home_arm
        from quadarm.experiments.events import PayloadAttach
        from quadarm.experiments.loop import stance_stability_margin
        from quadarm.planning.arm_trajectories import ArmTrajectory, JointSine, fit_sines
        from quadarm.planning.crawl import CrawlPlanner

        desc = describe(config.setup)
        estimator = OnlinePayloadEstimator(desc) if config.estimate_payload else None
        plant, robot, controller = build_system(
            config.setup, True, "tde", config.seed, payload_estimator=estimator
        )
        gait = config.crawl
        saa = 0  # the first arm joint
        wanted = (JointSine(saa, 0.5, 0.5, gait.start_s),) if config.arm_motion == "sine" else ()
        sines = fit_sines(wanted, desc)
        arm = ArmTrajectory(home_arm(robot), sines)
        s0 = model_state(robot, plant.measure())
        yaw0 = float(np.arctan2(s0.R[1, 0], s0.R[0, 0]))
        planner = CrawlPlanner(gait, s0.com_W, s0.feet_W, yaw0, desc.foot_radius, arm)
        reference = WalkReference(planner, LegIK(desc), plant.dt)
        events = (
            (PayloadAttach(config.attach_time_s, config.payload_kg),)
            if config.payload_kg > 0
            else ()
        )

        return Setup(
            plant, robot, controller, reference, config.duration_s, events=events,
            stability_margin=stance_stability_margin, label=f"walk {config.speed_mps} m/s",
            extras={"planner": planner, "yaw0": yaw0},
        )  # fmt: skip

    def metrics(
        self, config: WalkConfig, log: Log, stats: LoopStats, setup: Setup
    ) -> dict[str, Any]:
        return walk_metrics(config, log, stats, setup.extras["planner"], setup.extras["yaw0"])

    def figures(self, config: WalkConfig, log: Log, setup: Setup, out_dir: Path) -> None:
        from quadarm.report.figures import walk_figure

        legs = setup.robot.leg_slice
        walk_figure(
            log, setup.extras["planner"], setup.plant.effort[legs], out_dir / "fig_walk",
            leg_joints=setup.robot.desc.leg_joints,
        )  # fmt: skip

    # ------------------------------------------------------------------ the paper
    def paper_cases(self, quick: bool) -> tuple[PaperCase, ...]:
        return (
            PaperCase("D", (("duration_s", 10.0 if quick else 60.0), ("arm_motion", "sine")),
                      "D-walk", "arm moving"),
            PaperCase("D-payload",
                      (("duration_s", 12.0 if quick else 60.0), ("arm_motion", "sine"),
                       ("payload_kg", 5.0), ("attach_time_s", 4.0 if quick else 5.0)),
                      "D-walk-payload", "arm moving, 5 kg payload"),
        )  # fmt: skip

    def paper_goals(self, results: Sequence[CaseResult]) -> list[dict[str, Any]]:
        from quadarm.report.goals import walk_goals

        return [row for r in results if r.ok for row in walk_goals(r.metrics, f"({r.case.label})")]

    def paper_videos(self) -> tuple[PaperVideo, ...]:
        return (PaperVideo("video-D", "D_walk.mp4", ("D",)),)


def walk_metrics(
    config: WalkConfig, log: Log, stats: LoopStats, planner: CrawlPlanner, yaw0: float
) -> dict[str, Any]:
    """Distance, speed, drifts, torques and stability margin of a walk (docs/metrics.md)."""
    t = log["t"]
    start = config.crawl.start_s
    walking = t >= start
    base = log["base_pos_W"]
    i0 = int(np.argmax(walking)) if walking.any() else 0
    heading = np.array([np.cos(yaw0), np.sin(yaw0)])
    disp = base[-1, :2] - base[i0, :2]
    distance = float(disp @ heading)
    # drift, not sway: the trunk sways sideways within each cycle (the CoM shifts), so the
    # lateral offset is averaged over the last whole gait cycle
    last_cycle = t >= t[-1] - config.crawl.cycle_s
    side = np.array([-heading[1], heading[0]])
    lateral = float(abs((base[last_cycle, :2] - base[i0, :2]).mean(axis=0) @ side))
    yaw_des = yaw0 + config.crawl.yaw_rate_rps * (t[-1] - start)
    yaw_err = float(np.angle(np.exp(1j * (log["base_rpy"][-1, 2] - yaw_des))))
    walk_time = max(float(t[-1] - t[i0]), 1e-9)
    margins = log["stability_margin_m"][walking]
    est = log["payload_est_kg"]
    last = t >= t[-1] - 2.0
    return {
        "experiment": "walk",
        "speed_cmd_mps": config.speed_mps,
        "arm_motion": config.arm_motion,
        "payload_kg": config.payload_kg,
        "distance_m": distance,
        "mean_speed_mps": distance / walk_time,
        "lateral_drift_m": lateral,
        "heading_drift_rad": abs(yaw_err),
        **stats.metrics(),
        "max_leg_torque_ratio": stats.max_torque_ratio_legs,
        "min_stability_margin_m": float(np.nanmin(margins)) if margins.size else float("nan"),
        "steps": planner.steps,
        "estimated_payload_kg": float(np.mean(est[last])),
        "seed": config.seed,
    }


EXPERIMENT = Walk()
