"""Experiment C (Section VI-C, Fig. 10): a point mass is attached to the arm tip while the
robot stands and the arm holds its pose; eq. (20) estimates it online and the estimate updates
the whole-body CoM the platform controller balances."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from quadarm.errors import check_range
from quadarm.experiments.base import Experiment, Log, Setup
from quadarm.experiments.common import RobotSetup, describe, rated_payload_kg, require_arm
from quadarm.experiments.paper import CaseResult, PaperCase, PaperSection

if TYPE_CHECKING:
    from quadarm.experiments.loop import LoopStats


#: Experiment C's mass in the paper (Fig. 10) [kg]
PAPER_MASS_KG = 5.0

#: The tare averages the estimate over ``TARE_WINDOW_S`` ending ``TARE_BEFORE_S`` before the
#: attachment [s] (the arm holds the pose it then holds the payload in).
TARE_WINDOW_S = 1.0
TARE_BEFORE_S = 0.25


@dataclass(frozen=True)
class PayloadExperimentConfig:
    """Experiment C.

    Attributes:
        mass_kg: attached point mass [kg], 0 … the arm's rating (HyArm: 10 kg); None: the
            paper's 5 kg where the arm is rated for it, else the arm's rating (Z1 2 kg,
            Jaco² 1.6 kg, Panda 3 kg).
        attach_time_s: when it is attached [s] (paper: 3.75 s).
        duration_s: simulated time [s].
        seed: sensor-noise seed (and the model-error draw's).
        tare: tare the estimator with the arm unloaded, at the pose it then holds, over the
            1 s ending 0.25 s before the attachment (the estimate the controller uses is
            then the tared one; ``abs_error_untared_kg`` reports the raw one beside it);
            default: the world's (realistic: on, oracle: off).
        setup: robot, plant and controller settings.
    """

    mass_kg: float | None = None
    attach_time_s: float = 3.75
    duration_s: float = 10.0
    seed: int = 0
    tare: bool | None = None
    setup: RobotSetup = field(default_factory=RobotSetup)

    def __post_init__(self) -> None:
        require_arm(self.setup, "payload")
        rated = rated_payload_kg(describe(self.setup))
        if self.mass_kg is None:  # the paper's 5 kg, or what the robot's arm is rated for
            object.__setattr__(self, "mass_kg", min(PAPER_MASS_KG, rated))
        check_range("mass_kg (--mass-kg)", self.mass, 0.0, rated, "kg")
        check_range("attach_time_s (--attach-time-s)", self.attach_time_s, 1.0, 3600.0, "s")
        check_range(
            "duration_s (--duration-s)", self.duration_s, self.attach_time_s + 2.0, 7200.0, "s"
        )

    @property
    def mass(self) -> float:
        """The attached mass [kg] (``mass_kg`` once the default is resolved)."""
        return float(self.mass_kg if self.mass_kg is not None else PAPER_MASS_KG)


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


class Payload(Experiment):
    """Experiment C: a point mass attached at the arm tip is estimated online (eq. 20) and the
    estimate enters the CoM the platform balances."""

    name = "payload"
    needs_arm = True
    description = (
        "Experiment C: a point mass attached at the arm tip is estimated online (Fig. 10)."
    )
    Config = PayloadExperimentConfig
    main_metric = "abs_error_kg"
    deprecated_flags: ClassVar[Mapping[str, str]] = {
        "--mass": "mass_kg", "--attach-time": "attach_time_s", "--duration": "duration_s",
    }  # fmt: skip
    paper = PaperSection(
        key="C",
        title="Experiment C — payload estimation (Fig. 10)",
        paper_text="Fig. 10 shows the estimate of a 5 kg mass attached at the arm tip at 3.75 s, "
        "filtered by a first-order 1 Hz Butterworth; the estimation error is about 0.5 kg.",
        figures=("C-payload/fig10_payload.png",),
    )

    @staticmethod
    def tares(config: PayloadExperimentConfig) -> bool:
        """Whether this run tares the estimator (the config's choice, else the world's)."""
        return config.setup.defaults.tare if config.tare is None else config.tare

    def build(self, config: PayloadExperimentConfig) -> Setup:
        from quadarm.estimation.online_payload import OnlinePayloadEstimator
        from quadarm.experiments.common import StandingReference, build_system, home_arm
        from quadarm.experiments.events import PayloadAttach
        from quadarm.planning.arm_trajectories import ArmTrajectory

        t = config.attach_time_s
        # after the start's first 0.25 s (the filter settling) where the attachment is early
        window = (max(t - TARE_BEFORE_S - TARE_WINDOW_S, 0.25), t - TARE_BEFORE_S)
        tare = window if self.tares(config) else None
        estimator = OnlinePayloadEstimator(describe(config.setup), tare=tare)
        plant, robot, controller = build_system(
            config.setup, True, "tde", config.seed, payload_estimator=estimator
        )
        reference = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
        return Setup(
            plant, robot, controller, reference, config.duration_s,
            events=(PayloadAttach(config.attach_time_s, config.mass),),
            label=f"payload {config.mass} kg", extras={"estimator": estimator},
        )  # fmt: skip

    def metrics(
        self, config: PayloadExperimentConfig, log: Log, stats: LoopStats, setup: Setup
    ) -> dict[str, Any]:
        robot = setup.robot
        t, est = log["t"], log["payload_est_kg"]
        last = t >= t[-1] - 2.0
        pre = (t >= config.attach_time_s - 1.0) & (t < config.attach_time_s)
        estimated = float(np.mean(est[last]))
        bias = float(setup.extras["estimator"].bias_kg)  # 0 without the tare
        # the CoM the platform balances includes the estimate: model CoM vs plant ground truth
        com_gap = np.linalg.norm(log["com_model_W"][last] - log["com_W"][last], axis=1)
        robot_no_payload = type(robot)(robot.desc)
        q_final = robot.q_from(log["q"][-1], log["base_pos_W"][-1])
        com_shift = np.linalg.norm(robot.com(q_final)[0] - robot_no_payload.com(q_final)[0])
        return {
            "experiment": "payload",
            "true_mass_kg": config.mass,
            "estimated_mass_kg": estimated,
            "abs_error_kg": abs(estimated - config.mass),
            "abs_error_untared_kg": abs(estimated + bias - config.mass),
            "tare": self.tares(config),
            "tare_bias_kg": bias,
            "settling_time_s": settling_time(t, est, config.mass, config.attach_time_s),
            "pre_attach_abs_error_kg": float(np.mean(np.abs(est[pre])))
            if pre.any()
            else float("nan"),
            "com_updated": bool(robot.payload_kg > 0.5 * config.mass and com_shift > 1e-3)
            if config.mass > 0
            else bool(robot.payload_kg < 0.5),
            "model_com_shift_m": float(com_shift),
            "model_vs_true_com_gap_m": float(com_gap.mean()),
            "attach_time_s": config.attach_time_s,
            **stats.metrics(),
            "seed": config.seed,
        }

    def figures(
        self, config: PayloadExperimentConfig, log: Log, setup: Setup, out_dir: Path
    ) -> None:
        from quadarm.report.figures import payload_figure

        estimator = setup.extras["estimator"]
        payload_figure(
            log, config.mass, out_dir / "fig10_payload", estimator.tare,
            float(estimator.bias_kg),
        )  # fmt: skip

    # ------------------------------------------------------------------ the paper
    def paper_cases(self, quick: bool) -> tuple[PaperCase, ...]:
        overrides = (
            ("mass_kg", 5.0), ("attach_time_s", 2.0 if quick else 3.75),
            ("duration_s", 5.5 if quick else 10.0),
        )  # fmt: skip
        return (PaperCase("C", overrides, "C-payload", "5 kg payload"),)

    def paper_goals(self, results: Sequence[CaseResult]) -> list[dict[str, Any]]:
        from quadarm.report.goals import payload_goals

        return [row for r in results if r.ok for row in payload_goals(r.metrics)]


EXPERIMENT = Payload()
