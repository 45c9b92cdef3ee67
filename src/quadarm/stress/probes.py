"""The stress campaign's probes: one simulation of the default robot with one fault at one
value, judged pass or fail (:class:`~quadarm.stress.bisect.Trial`).

Every probe runs an existing experiment (``static-arm`` standing with the arm still, ``walk`` at
its default speed with the arm moving, ``payload``) through :func:`make_config`, so a probe is
the same run as ``quadarm experiment NAME --FLAG VALUE`` (the command is in
:func:`command_line`), without meshes, its log in a temporary folder. What passes:

* standing: the trunk did not fall (:mod:`quadarm.experiments.loop`'s definition);
* walking: it did not fall and walked at least :data:`MIN_WALK_FRACTION` of the commanded
  speed times the walking time; over terrain its trunk also ended at least
  :data:`CLIMB_PAST_M` past the terrain's start (every foot on it); a walking push is judged
  by the fall alone (its runs end 2–3 s after the push, too short for a distance);
* a run the planner gives up on (a :class:`~quadarm.errors.SolverError`: no CoM target inside
  the support triangles of feet that slid or caught) fails, its message in the trial.
"""

from __future__ import annotations

import shlex
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from quadarm.robots.registry import PAPER_ROBOT
from quadarm.stress.bisect import Trial

#: A walk passes when it covered at least this fraction of speed × walking time [-].
MIN_WALK_FRACTION = 0.4
#: Over a slope or a step the trunk must end this far past the terrain's start [m] (HyQ's hind
#: feet are ≈ 0.37 m behind its trunk origin).
CLIMB_PAST_M = 0.45
#: The push's duration [s] and the standing probes' push time [s].
PUSH_S = 0.1
STAND_PUSH_T = 1.5
#: A payload drop has recovered when the horizontal CoM error stays below this [m] …
RECOVERY_BAND_M = 0.01
#: … or below this multiple of its largest value in the second before the drop, if larger.
RECOVERY_BAND_PRE = 2.0


@dataclass(frozen=True)
class Conditions:
    """What every probe shares: the robot, the world and the seed."""

    robot: str = PAPER_ROBOT
    world: str = "realistic"
    seed: int = 0

    def overrides(self) -> dict[str, Any]:
        return {"robot": self.robot, "world": self.world, "seed": self.seed}


@dataclass(frozen=True)
class Probe:
    """One run: an experiment, its parameters (flags), the value the campaign varies (its
    unit is the figure's) and, where the campaign sets them, the platform controller's settings
    (``told_mu``: the QP's μ; ``slip``: slip detection on)."""

    experiment: str
    params: tuple[tuple[str, Any], ...]
    value: float = float("nan")
    told_mu: float | None = None
    slip: bool = False
    distance: bool = True

    def command_line(self, conditions: Conditions) -> str:
        """The equivalent ``quadarm experiment`` command (the platform settings as a note)."""
        args = ["quadarm", "experiment", self.experiment]
        for k, v in {**conditions.overrides(), **dict(self.params)}.items():
            args += ["--" + k.replace("_", "-"), str(v)]
        line = shlex.join(args)
        if self.told_mu is not None:
            line += f"  # with [setup.platform.grf] mu = {self.told_mu:g}"
        if self.slip:
            line += "  # with [setup.platform.slip] enabled = true"
        return line


def simulate(probe: Probe, conditions: Conditions) -> dict[str, Any]:
    """Run ``probe``; returns its loop stats, log columns and what the probe needs."""
    from quadarm.control.grf import GrfConfig
    from quadarm.control.platform import PlatformConfig
    from quadarm.control.slip import SlipConfig
    from quadarm.experiments.common import make_sensing
    from quadarm.experiments.loop import run_closed_loop
    from quadarm.experiments.registry import get_experiment, make_config, with_meshes
    from quadarm.io.recorder import read_log

    config = make_config(probe.experiment, {**conditions.overrides(), **dict(probe.params)})
    if probe.told_mu is not None or probe.slip:
        platform = PlatformConfig(
            grf=GrfConfig(mu=probe.told_mu) if probe.told_mu is not None else GrfConfig(),
            slip=SlipConfig(enabled=probe.slip),
        )
        config = replace(config, setup=replace(config.setup, platform=platform))
    config = with_meshes(config, False)
    exp = get_experiment(probe.experiment)
    setup = exp.build(config)
    sensing = make_sensing(config.setup, setup.plant)
    with tempfile.TemporaryDirectory(prefix="quadarm-stress-") as tmp:
        stats = run_closed_loop(
            setup.plant, setup.controller, setup.reference, setup.duration_s,
            Path(tmp) / "log.h5", events=setup.events, progress=False, sensing=sensing,
        )  # fmt: skip
        log = read_log(Path(tmp) / "log.h5")
    slip = getattr(setup.controller.platform, "slip", None)
    return {
        "config": config,
        "stats": stats,
        "log": log,
        "lowerings": [] if slip is None else list(slip.lowerings),
    }


def standing(probe: Probe, conditions: Conditions) -> Trial:
    """Pass: the trunk did not fall."""
    run = simulate(probe, conditions)
    st = run["stats"]
    return Trial(probe.value, not st.fell, {"fall_time_s": st.fall_time_s})


def walking(probe: Probe, conditions: Conditions) -> Trial:
    """Pass: no fall, at least :data:`MIN_WALK_FRACTION` of the commanded distance and, over a
    slope or a step, the trunk :data:`CLIMB_PAST_M` past the terrain's start."""
    run = simulate(probe, conditions)
    cfg, st, log = run["config"], run["stats"], run["log"]
    start = cfg.crawl.start_s
    base = log["base_pos_W"]
    walked = max(float(log["t"][-1]) - start, 0.0)
    distance = float(base[-1, 0] - base[0, 0])
    needed = MIN_WALK_FRACTION * cfg.speed_mps * max(cfg.duration_s - start, 0.0)
    faults = cfg.setup.plant.faults
    climbed = True
    if faults.terrain_kind in ("slope", "steps"):
        climbed = bool(base[-1, 0] >= faults.terrain_start_m + CLIMB_PAST_M)
    passed = (not st.fell) and (distance >= needed or not probe.distance) and climbed
    detail = {
        "fall_time_s": st.fall_time_s,
        "distance_m": round(distance, 4),
        "needed_m": round(needed, 4),
        "walked_s": round(walked, 3),
        "climbed": climbed,
        "height_gain_m": round(float(base[-1, 2] - base[0, 2]), 4),
    }
    if probe.slip:
        detail["mu_lowerings"] = len(run["lowerings"])
        detail["mu_final"] = round(run["lowerings"][-1][1], 4) if run["lowerings"] else None
    return Trial(probe.value, passed, detail)


def payload_recovery(probe: Probe, conditions: Conditions, drop_s: float) -> Trial:
    """The time after the payload's drop until the horizontal whole-body CoM error (plant's CoM
    against the reference) stays within the recovery band [s]; pass: no fall."""
    run = simulate(probe, conditions)
    st, log = run["stats"], run["log"]
    t = log["t"]
    err = np.linalg.norm(log["com_W"][:, :2] - log["com_des_W"][:, :2], axis=1)
    before = (t >= drop_s - 1.0) & (t < drop_s)
    band = max(RECOVERY_BAND_M, RECOVERY_BAND_PRE * float(err[before].max()))
    after = t >= drop_s
    outside = after & (err > band)
    recovery = float(t[outside][-1] - drop_s + (t[1] - t[0])) if outside.any() else 0.0
    detail = {
        "band_m": round(band, 5),
        "peak_error_m": round(float(err[after].max()), 5),
        "pre_drop_error_m": round(float(err[before].max()), 5),
        "fall_time_s": st.fall_time_s,
        "settled_before_end": bool(not outside.any() or t[outside][-1] < t[-1] - 0.5),
    }
    return Trial(recovery, not st.fell, detail)


__all__ = [
    "CLIMB_PAST_M",
    "MIN_WALK_FRACTION",
    "Conditions",
    "Probe",
    "payload_recovery",
    "simulate",
    "standing",
    "walking",
]
