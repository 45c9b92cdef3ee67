"""Experiment A (paper Section VI-A, Fig. 8, Table II): the robot stands while the arm's SAA
joint follows a sinusoid; the CoM-Y oscillation is measured with and without the platform
controller's GRF optimization."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from quadarm.errors import ConfigError, UnknownNameError, check_range
from quadarm.experiments.base import Experiment, Log, Setup
from quadarm.experiments.common import RobotSetup
from quadarm.experiments.paper import CaseResult, PaperCase, PaperSection, PaperTable, PaperVideo

if TYPE_CHECKING:
    from quadarm.experiments.loop import LoopStats
    from quadarm.planning.arm_trajectories import ArmTrajectory
    from quadarm.robots.description import RobotDescription

#: The paper's Table II [m]: RMS of the peak-to-peak CoM-Y oscillation.
PAPER_TABLE_II = {0.5: (0.0058, 0.0141), 0.6: (0.0060, 0.0142), 0.7: (0.0070, 0.0144)}
#: Table II's frequencies [Hz].
PAPER_FREQS_HZ = (0.5, 0.6, 0.7)
#: The arm poses experiment A can swing from (see :class:`StaticArmConfig`).
ARM_POSES = ("paper", "home")
#: Shortest move [s] from the home pose to a different experiment pose (before the swing).
MIN_APPROACH_S = 0.5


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
        arm_pose: ``paper``: the robot's documented experiment-A pose, SAA swinging ±A about
            its centre, the other joints held (hyq-hyarm: centre 0.0 rad, SAA's zero, the
            others at home; docs/experiment-a.md); the arm moves there from home before the
            swing, during the first ``motion_start_s``. A robot without one swings as
            ``home``. ``home``: SAA swings from the home pose to home + 2A (hyq-hyarm:
            −1.55 … −0.55 rad, the setup of earlier releases), the other joints at home.
        arm_q: an explicit pose instead [rad], one angle per arm joint, SAA's the swing's
            centre (empty: ``arm_pose``; for analyses, not a flag).
        setup: robot, plant and controller settings.
    """

    freq_hz: float = 0.7
    amplitude_rad: float = 0.5
    duration_s: float = 12.0
    motion_start_s: float = 1.0
    settle_s: float = 2.0
    optimization: bool = True
    seed: int = 0
    arm_pose: Literal["paper", "home"] = "paper"
    arm_q: tuple[float, ...] = ()
    setup: RobotSetup = field(default_factory=RobotSetup)

    def __post_init__(self) -> None:
        check_range("freq_hz (--freq-hz)", self.freq_hz, 0.05, 2.0, "Hz")
        if self.arm_pose not in ARM_POSES:
            raise UnknownNameError(
                f"unknown arm pose {self.arm_pose!r} (--arm-pose); valid: {', '.join(ARM_POSES)}"
            )
        # the swing's fit within SAA's range is checked against the robot (arm_trajectory)
        check_range("amplitude_rad (--amplitude-rad)", self.amplitude_rad, 0.0, 1.0, "rad")
        check_range("motion_start_s", self.motion_start_s, 0.0, 60.0, "s")
        check_range("settle_s", self.settle_s, 0.0, 60.0, "s")
        min_duration = self.motion_start_s + self.settle_s + 1.0 / self.freq_hz
        check_range("duration_s (--duration-s)", self.duration_s, min_duration, 3600.0, "s")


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


def arm_trajectory(
    config: StaticArmConfig, desc: RobotDescription
) -> tuple[ArmTrajectory, dict[str, Any]]:
    """Experiment A's arm reference on ``desc`` and what it swings: ``{arm_pose (the pose
    used: paper, home or explicit), swing_centre_rad, swing_amplitude_rad}`` (SAA's [rad]).

    ``paper`` and an explicit ``arm_q``: SAA follows ``c − A cos 2πf(t − t0)`` (at rest at
    c − A when it starts; :class:`JointSine`) about the pose's centre c, after a move from home
    to the pose over ``[0, motion_start_s]``; a swing that leaves SAA's range (0.02 rad off the
    limits) or asks more than half its speed limit is refused. ``home``: the swing from home of
    :func:`fit_sines` (turned or shortened to fit the robot's arm)."""
    from quadarm.planning.arm_trajectories import (
        FIT_MARGIN_RAD,
        FIT_SPEED_FRACTION,
        Approach,
        ArmTrajectory,
        JointSine,
        fit_sines,
    )

    saa = 0  # the first arm joint
    home = np.array([desc.home[j] for j in desc.arm_joints])
    if desc.n_arm == 0:  # a robot without an arm stands still
        return ArmTrajectory(home), {"arm_pose": "none", "swing_centre_rad": float("nan"),
                                     "swing_amplitude_rad": 0.0}  # fmt: skip
    f, a, t0 = config.freq_hz, config.amplitude_rad, config.motion_start_s
    if config.arm_q:
        if len(config.arm_q) != desc.n_arm:
            raise ConfigError(
                f"arm_q has {len(config.arm_q)} angles; valid: {desc.n_arm}, one per arm joint "
                f"({', '.join(desc.arm_joints)})"
            )
        pose, used = np.array(config.arm_q, dtype=float), "explicit"
    elif config.arm_pose == "paper" and desc.static_arm_pose:
        pose, used = np.array([desc.static_arm_pose[j] for j in desc.arm_joints]), "paper"
    else:
        (sine,) = fit_sines((JointSine(saa, a, f, t0),), desc)
        info = {"arm_pose": "home", "swing_centre_rad": float(home[saa] + sine.amplitude),
                "swing_amplitude_rad": abs(sine.amplitude)}  # fmt: skip
        return ArmTrajectory(home, (sine,)), info
    lower, upper = desc.arm_range()
    outside = np.flatnonzero((pose < lower) | (pose > upper))
    if outside.size:
        j = outside[0]
        raise ConfigError(
            f"experiment A's arm pose puts {desc.arm_joints[j]} at {pose[j]:.3f} rad; valid: "
            f"{lower[j]:.3f} … {upper[j]:.3f} rad"
        )
    c = float(pose[saa])
    room = min(c - lower[saa], upper[saa] - c) - FIT_MARGIN_RAD
    fast = FIT_SPEED_FRACTION * desc.limits[desc.arm_joints[saa]].velocity / (2 * np.pi * f)
    if a > min(room, fast):
        raise ConfigError(
            f"amplitude_rad (--amplitude-rad) {a} rad: the SAA swing about {c:.2f} rad at {f} Hz "
            f"leaves SAA's range {lower[saa]:.2f} … {upper[saa]:.2f} rad (less {FIT_MARGIN_RAD}) "
            f"or half its speed limit; valid: ≤ {max(min(room, fast), 0.0):.3f} rad"
        )
    q_hold = pose.copy()
    q_hold[saa] = c - a
    approach = None
    if not np.allclose(q_hold, home, atol=1e-9):
        if t0 < MIN_APPROACH_S:
            raise ConfigError(
                f"motion_start_s {t0} s: the arm moves from home to experiment A's pose before "
                f"the swing; valid: ≥ {MIN_APPROACH_S} s"
            )
        approach = Approach(tuple(home), t0)
    info = {"arm_pose": used, "swing_centre_rad": c, "swing_amplitude_rad": a}
    return ArmTrajectory(q_hold, (JointSine(saa, a, f, t0),), approach), info


def static_arm_metrics(
    config: StaticArmConfig,
    log: dict[str, np.ndarray],
    stats: LoopStats,
    swing: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The run's metrics (docs/metrics.md); ``swing``: what :func:`arm_trajectory` says it
    swings (its keys are added)."""
    t = log["t"]
    t_from = config.motion_start_s + config.settle_s
    sel = t >= t_from
    rp = log["base_rpy"][sel, :2]
    return {
        "experiment": "static-arm",
        "freq_hz": config.freq_hz,
        "amplitude_rad": config.amplitude_rad,
        **(swing or {}),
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


def _with(optimization: bool) -> str:
    return "with" if optimization else "without"


def case_label(freq_hz: float, optimization: bool) -> str:
    """``0.7 Hz, with optimization``."""
    return f"{freq_hz:.1f} Hz, {_with(optimization)} optimization"


def case_folder(freq_hz: float, optimization: bool) -> str:
    """``0.7hz-with``: a case's folder inside a Table II folder."""
    return f"{freq_hz:.1f}hz-{_with(optimization)}"


class StaticArm(Experiment):
    """Experiment A: the robot stands, SAA follows a sinusoid; CoM-Y oscillation with and
    without the GRF optimization (Table II, Fig. 8)."""

    name = "static-arm"
    description = (
        "Experiment A: standing robot, SAA sinusoid; CoM-Y oscillation with/without optimization."
    )
    Config = StaticArmConfig
    main_metric = "com_y_rms_p2p_m"
    deprecated_flags: ClassVar[Mapping[str, str]] = {
        "--freq": "freq_hz",
        "--amplitude": "amplitude_rad",
        "--duration": "duration_s",
    }
    paper = PaperSection(
        key="A",
        title="Experiment A — static base, moving arm (Table II, Fig. 8)",
        paper_text="Fig. 8 shows CoM Y (actual in blue, desired in red) while SAA follows a 0.5 "
        "rad sinusoid at 0.7 Hz, with and without the mobile platform controller; Table II gives "
        "the RMS of the peak-to-peak CoM-Y oscillation at 0.5 / 0.6 / 0.7 Hz: 0.0058 / 0.0060 / "
        "0.0070 m with and 0.0141 / 0.0142 / 0.0144 m without GRF optimization.",
        figures=("A-table2/fig8_com_y.png",),
        folder="A-table2",
        table="table2",
    )

    def build(self, config: StaticArmConfig) -> Setup:
        from quadarm.experiments.common import StandingReference, build_system, describe

        arm, swing = arm_trajectory(config, describe(config.setup))  # refuses before building
        plant, robot, controller = build_system(
            config.setup, config.optimization, "tde", config.seed
        )
        reference = StandingReference(robot, plant.measure(), arm)
        label = f"static-arm {config.freq_hz} Hz {_with(config.optimization)} opt."
        return Setup(
            plant, robot, controller, reference, config.duration_s, label=label,
            extras={"swing": swing},
        )  # fmt: skip

    def metrics(
        self, config: StaticArmConfig, log: Log, stats: LoopStats, setup: Setup
    ) -> dict[str, Any]:
        return static_arm_metrics(config, log, stats, setup.extras.get("swing"))

    def figures(self, config: StaticArmConfig, log: Log, setup: Setup, out_dir: Path) -> None:
        from quadarm.report.figures import com_y_figure

        com_y_figure([(log, setup.label)], out_dir / "fig_com_y")

    # ------------------------------------------------------------------ Table II
    def paper_cases(self, quick: bool) -> tuple[PaperCase, ...]:
        return tuple(
            PaperCase(
                key=f"A-{f:.1f}-{_with(opt)}",
                overrides=(
                    ("freq_hz", f),
                    ("optimization", opt),
                    ("duration_s", 5.5 if quick else 12.0),
                ),
                folder=f"A-table2/{case_folder(f, opt)}",
                label=case_label(f, opt),
            )
            for f in PAPER_FREQS_HZ
            for opt in (True, False)
        )

    def paper_table(self, results: Sequence[CaseResult], section_dir: Path) -> PaperTable | None:
        """Table II (``table2.md`` in ``section_dir``) and Fig. 8 (``fig8_com_y``: the highest
        frequency with and without optimization)."""
        from quadarm.experiments.table2 import table2_markdown, table2_rows
        from quadarm.io.recorder import read_log
        from quadarm.report.figures import com_y_figure

        pairs = _pairs(results)
        if pairs is None:
            return None
        rows = table2_rows(
            [{"freq_hz": f, "with": w.metrics, "without": wo.metrics} for f, (w, wo) in pairs]
        )
        markdown = table2_markdown(rows)
        section_dir.mkdir(parents=True, exist_ok=True)
        (section_dir / "table2.md").write_text(markdown)
        _, last = max(pairs, key=lambda p: p[0])
        logs = [
            (read_log(r.out_dir / "log.h5"),
             f"{r.case.label}: RMS peak to peak {r.metrics['com_y_rms_p2p_m'] * 1e3:.1f} mm "
             f"from {r.metrics['settle_from_s']:g} s")
            for r in last
        ]  # fmt: skip
        com_y_figure(logs, section_dir / "fig8_com_y")
        return PaperTable(rows, markdown)

    def paper_goals(self, results: Sequence[CaseResult]) -> list[dict[str, Any]]:
        from quadarm.experiments.table2 import table2_rows
        from quadarm.report.goals import table2_goals

        pairs = _pairs(results)
        if pairs is None:
            return []
        return table2_goals(
            table2_rows(
                [{"freq_hz": f, "with": w.metrics, "without": wo.metrics} for f, (w, wo) in pairs]
            )
        )

    def paper_videos(self) -> tuple[PaperVideo, ...]:
        f = max(PAPER_FREQS_HZ)
        return (
            PaperVideo(
                "video-A", "A_static_arm.mp4", (f"A-{f:.1f}-with", f"A-{f:.1f}-without"),
                ("with GRF optimization", "without"),
            ),
        )  # fmt: skip


def _pairs(
    results: Sequence[CaseResult],
) -> list[tuple[float, tuple[CaseResult, CaseResult]]] | None:
    """Cases paired by frequency (with, without optimization), in the order they come; None
    unless every case succeeded and every frequency has both."""
    if not results or not all(r.ok for r in results):
        return None
    by_freq: dict[float, dict[bool, CaseResult]] = {}
    for r in results:
        by_freq.setdefault(float(r.metrics["freq_hz"]), {})[bool(r.metrics["optimization"])] = r
    if any(set(p) != {True, False} for p in by_freq.values()):
        return None
    return [(f, (p[True], p[False])) for f, p in by_freq.items()]


EXPERIMENT = StaticArm()
