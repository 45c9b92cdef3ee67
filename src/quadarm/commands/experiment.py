"""``quadarm experiment …``: the paper's experiments."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Literal


def _print_metrics(metrics: dict[str, object], video: bool = False) -> None:
    shown = {k: v for k, v in metrics.items() if not isinstance(v, dict | list)}
    print(json.dumps(shown, indent=2))
    if video:
        from quadarm.viz.render import render_log_video

        out = Path(str(metrics["out_dir"]))
        info = render_log_video(out / "log.h5", out / "video.mp4")
        print(f"video: {info.path} ({info.frames} frames, rendered at {info.render_fps:.0f} fps)")


@dataclass(frozen=True)
class StaticArmCmd:
    """Experiment A: standing robot, SAA sinusoid; CoM-Y oscillation with/without optimization."""

    freq: float = 0.7
    """SAA sinusoid frequency [Hz]"""
    amplitude: float = 0.5
    """SAA sinusoid amplitude [rad]"""
    duration: float = 12.0
    """simulated time [s]"""
    optimization: bool = True
    """use the platform controller's GRF optimization (--no-optimization: joint PD only)"""
    seed: int = 0
    """sensor-noise seed"""
    video: bool = False
    """also render the run to video.mp4 (offscreen, tracking camera)"""
    out: Path | None = None
    """output folder (default runs/static-arm-<UTC time>)"""

    def run(self) -> int:
        from quadarm.experiments.static_arm import StaticArmConfig, run

        cfg = StaticArmConfig(
            freq_hz=self.freq,
            amplitude_rad=self.amplitude,
            duration_s=self.duration,
            optimization=self.optimization,
            seed=self.seed,
        )
        metrics = run(cfg, self.out)
        _print_metrics(metrics, self.video)
        return 0


@dataclass(frozen=True)
class Table2Cmd:
    """Table II: experiment A at 0.5, 0.6, 0.7 Hz with and without optimization."""

    duration: float = 12.0
    """simulated time of each case [s]"""
    out: Path | None = None
    """output folder (default runs/table2-<UTC time>)"""

    def run(self) -> int:
        from quadarm.experiments.static_arm import StaticArmConfig
        from quadarm.experiments.table2 import Table2Config, run

        res = run(Table2Config(base=StaticArmConfig(duration_s=self.duration)), self.out)
        print((Path(res["out_dir"]) / "table2.md").read_text())
        print(f"results in {res['out_dir']}")
        return 0


@dataclass(frozen=True)
class ArmTrackingCmd:
    """Experiment B: SAA, SFE, HR track sinusoids while the robot stands (Fig. 9)."""

    duration: float = 12.0
    """simulated time [s]"""
    controller: Literal["tde", "pd"] = "tde"
    """arm controller: tde (time-delay estimation) or pd (same gains, no estimate)"""
    seed: int = 0
    """sensor-noise seed"""
    video: bool = False
    """also render the run to video.mp4 (offscreen, tracking camera)"""
    out: Path | None = None
    """output folder (default runs/arm-tracking-<UTC time>)"""

    def run(self) -> int:
        from quadarm.experiments.arm_tracking import ArmTrackingConfig, run

        cfg = ArmTrackingConfig(
            duration_s=self.duration, controller=self.controller, seed=self.seed
        )
        metrics = run(cfg, self.out)
        _print_metrics(metrics)
        print(
            "rms_error_rad:",
            json.dumps({k: round(v, 5) for k, v in metrics["rms_error_rad"].items()}),
        )
        return 0


@dataclass(frozen=True)
class PayloadCmd:
    """Experiment C: a point mass attached at the arm tip is estimated online (Fig. 10)."""

    mass: float = 5.0
    """attached mass [kg], 0 … 10 (the arm's rated payload)"""
    attach_time: float = 3.75
    """attachment time [s]"""
    duration: float = 10.0
    """simulated time [s]"""
    seed: int = 0
    """sensor-noise seed"""
    video: bool = False
    """also render the run to video.mp4 (offscreen, tracking camera)"""
    out: Path | None = None
    """output folder (default runs/payload-<UTC time>)"""

    def run(self) -> int:
        from quadarm.experiments.payload import PayloadExperimentConfig, run

        cfg = PayloadExperimentConfig(
            mass_kg=self.mass,
            attach_time_s=self.attach_time,
            duration_s=self.duration,
            seed=self.seed,
        )
        _print_metrics(run(cfg, self.out), self.video)
        return 0


@dataclass(frozen=True)
class WalkCmd:
    """Experiment D: static walking (crawl) with the arm moving and an optional payload."""

    speed: float = 0.12
    """commanded forward speed [m/s]"""
    yaw_rate: float = 0.0
    """commanded yaw rate [rad/s] (turning is not tuned: expect higher torques)"""
    duration: float = 60.0
    """simulated time [s]"""
    arm_motion: Literal["none", "sine"] = "sine"
    """arm motion during the walk: none, or sine (SAA 0.5 rad at 0.5 Hz)"""
    payload_kg: float = 0.0
    """point mass attached at the arm tip during the walk [kg], 0 … 10"""
    attach_time: float = 5.0
    """when the payload is attached [s]"""
    seed: int = 0
    """sensor-noise seed"""
    video: bool = False
    """also render the run to video.mp4 (offscreen, tracking camera)"""
    out: Path | None = None
    """output folder (default runs/walk-<UTC time>)"""

    def run(self) -> int:
        from quadarm.experiments.walk import WalkConfig, run
        from quadarm.planning.crawl import CrawlConfig

        cfg = WalkConfig(
            speed_mps=self.speed,
            gait=CrawlConfig(speed_mps=self.speed, yaw_rate_rps=self.yaw_rate),
            duration_s=self.duration,
            arm_motion=self.arm_motion,
            payload_kg=self.payload_kg,
            attach_time_s=self.attach_time,
            seed=self.seed,
        )
        _print_metrics(run(cfg, self.out), self.video)
        return 0


#: ``quadarm experiment NAME``: dispatched by :func:`quadarm.cli.main`.
EXPERIMENT_COMMANDS: dict[str, type] = {
    "static-arm": StaticArmCmd,
    "table2": Table2Cmd,
    "arm-tracking": ArmTrackingCmd,
    "payload": PayloadCmd,
    "walk": WalkCmd,
}
