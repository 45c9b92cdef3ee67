"""The stress campaign's figures: for each, the probe at a value, the search (a bisection, a
sweep or one measurement), its range and resolution, full and ``--quick``.

A figure may be split into parts that run in parallel (the walking push's gait phases, the
failed joints); :func:`run_part` runs one part in a worker process and returns plain data.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from quadarm.errors import SolverError
from quadarm.stress.bisect import Bisection, Trial, bisect_limit
from quadarm.stress.probes import (
    PUSH_S,
    STAND_PUSH_T,
    Conditions,
    Probe,
    payload_recovery,
    standing,
    walking,
)

#: Gait phases a walking push is tried at (fractions of the crawl cycle).
PHASES = 8


@dataclass(frozen=True)
class Search:
    """A bisection between ``passing`` and ``failing`` to ``resolution``, each probe ``duration_s``
    long (``known``: ``passing`` is the unfaulted case, not run)."""

    passing: float
    failing: float
    resolution: float
    duration_s: float
    known: bool = True


@dataclass(frozen=True)
class Figure:
    """One figure of the campaign.

    Attributes:
        name: its key in ``stress.json`` (``push_standing_max_N``).
        unit: the unit of its value.
        what: one line saying what is measured and how (for ``stress.md``).
        kind: ``bisect``, ``sweep`` (one pass/fail per item) or ``measure``.
        full, quick: the search of a full and a ``--quick`` campaign.
        goal: ``(">=" or "<=", threshold)`` of the issue's goal, or None.
    """

    name: str
    unit: str
    what: str
    kind: str
    full: Search
    quick: Search
    goal: tuple[str, float] | None = None


def _walk_cycle_s(conditions: Conditions) -> tuple[float, float]:
    """The default walk's crawl cycle and start time [s] on the conditions' robot."""
    from quadarm.experiments.registry import make_config

    cfg = make_config("walk", {"robot": conditions.robot})
    return cfg.crawl.cycle_s, cfg.crawl.start_s


def push_time(phase: int, conditions: Conditions) -> float:
    """Start of a walking push at ``phase`` (of :data:`PHASES`) of the second gait cycle [s]."""
    cycle, start = _walk_cycle_s(conditions)
    return round(start + cycle * (1.0 + phase / PHASES), 3)


def _stand(extra: dict[str, Any], duration: float) -> dict[str, Any]:
    """static-arm standing with the arm still."""
    return {"amplitude_rad": 0.0, "motion_start_s": 0.5, "settle_s": 0.0,
            "duration_s": duration, **extra}  # fmt: skip


def probe_for(figure: str, value: float, part: str, s: Search, c: Conditions) -> Probe:
    """The probe of ``figure`` at ``value`` (``part``: the gait phase or the joint)."""
    v = value
    if figure == "push_standing_max_N":
        return Probe(
            "static-arm", _items(_stand({"push": _push(STAND_PUSH_T, v)}, s.duration_s)), v
        )
    if figure == "push_hand_max_N":
        params = _stand({"push": _push(STAND_PUSH_T, v), "push_body": "payload"}, s.duration_s)
        return Probe("static-arm", _items(params), v)
    if figure == "push_walking_min_survived_N":
        t = push_time(int(part), c)
        params = {"duration_s": round(t + s.duration_s, 3), "push": _push(t, v)}
        return Probe("walk", _items(params), v, distance=False)  # judged by the fall alone
    if figure == "friction_walk_min":
        return Probe(
            "walk", _items({"duration_s": s.duration_s, "floor_friction": v}), v, told_mu=v
        )
    if figure == "friction_walk_min_untold":
        return Probe(
            "walk", _items({"duration_s": s.duration_s, "floor_friction": v}), v, slip=True
        )
    if figure == "slope_walk_max_deg":
        return Probe("walk", _items({"duration_s": s.duration_s, "terrain_slope_deg": v}), v)
    if figure == "step_height_max_m":
        return Probe("walk", _items({"duration_s": s.duration_s, "terrain_step_height_m": v}), v)
    if figure == "noise_multiple_max":
        return Probe("walk", _items({"duration_s": s.duration_s, "sensor_noise_scale": v}), v)
    if figure == "sensor_delay_max_ms":
        params = {"duration_s": s.duration_s, "sensor_delay_s": round(v * 1e-3, 6)}
        return Probe("walk", _items(params), v)
    if figure == "joint_failure_survived":
        params = _stand({"joint_failure": part, "joint_failure_time_s": 1.0}, s.duration_s)
        return Probe("static-arm", _items(params), v)
    if figure == "payload_drop_recovery_s":
        params = {"duration_s": s.duration_s, "payload_drop_time_s": drop_time(s)}
        return Probe("payload", _items(params), v)
    raise KeyError(figure)


def drop_time(s: Search) -> float:
    """When the payload is dropped [s]: 3 s after experiment C's attachment at 3.75 s."""
    return 6.75 if s.duration_s > 9.0 else 5.75


def _push(t: float, force: float) -> str:
    return f"{t:g}:0,{force:g},0:{PUSH_S:g}"


def _items(params: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    return tuple(params.items())


FIGURES: tuple[Figure, ...] = (
    Figure("push_standing_max_N", "N",
           "largest lateral (+y) 0.1 s push on the trunk's CoM survived standing (static-arm, "
           "arm still)", "bisect",
           Search(0.0, 4000.0, 50.0, 4.0), Search(0.0, 3200.0, 800.0, 3.0)),
    Figure("push_walking_min_survived_N", "N",
           "largest lateral (+y) 0.1 s trunk push survived while walking at every one of 8 "
           "gait phases of the second crawl cycle (the smallest of the 8 limits; 3 s after it)",
           "bisect",
           Search(0.0, 1600.0, 50.0, 3.0), Search(0.0, 1200.0, 300.0, 2.0), (">=", 300.0)),
    Figure("push_hand_max_N", "N",
           "largest lateral (+y) 0.1 s push on the hand survived standing (static-arm, arm "
           "still)", "bisect",
           Search(0.0, 4000.0, 50.0, 4.0), Search(0.0, 3200.0, 800.0, 3.0)),
    Figure("friction_walk_min", "-",
           "lowest floor μ walked when the GRF QP is told μ (its μ set to the floor's)", "bisect",
           Search(0.9, 0.1, 0.025, 30.0, known=False), Search(0.9, 0.1, 0.2, 8.0),
           ("<=", 0.4)),
    Figure("friction_walk_min_untold", "-",
           "lowest floor μ walked when the QP keeps μ = 0.6 and slip detection lowers it",
           "bisect",
           Search(0.9, 0.1, 0.025, 30.0, known=False), Search(0.9, 0.1, 0.2, 8.0), ("<=", 0.45)),
    Figure("slope_walk_max_deg", "deg",
           "steepest slope walked up (it starts 0.6 m ahead of the trunk)", "bisect",
           Search(0.0, 30.0, 1.0, 30.0), Search(0.0, 20.0, 10.0, 20.0), (">=", 10.0)),
    Figure("step_height_max_m", "m",
           "highest single step walked up (0.6 m ahead of the trunk)", "bisect",
           Search(0.0, 0.3, 0.01, 30.0), Search(0.0, 0.2, 0.1, 20.0)),
    Figure("payload_drop_recovery_s", "s",
           "time from dropping experiment C's 5 kg payload (3 s after it was attached) until "
           "the horizontal CoM error stays within max(1 cm, 2 × its value before the drop)",
           "measure",
           Search(0.0, 0.0, 0.001, 12.0), Search(0.0, 0.0, 0.001, 9.0)),
    Figure("noise_multiple_max", "-",
           "largest multiple of every sensor error (noise, offsets, biases) walked with",
           "bisect",
           Search(1.0, 100.0, 2.0, 10.0), Search(1.0, 97.0, 48.0, 5.0)),
    Figure("sensor_delay_max_ms", "ms",
           "largest extra delay of every sensor reading walked with", "bisect",
           Search(0.0, 100.0, 2.0, 10.0), Search(0.0, 96.0, 48.0, 5.0)),
    Figure("joint_failure_survived", "-",
           "the leg joints whose torque can be lost (at 1 s) while standing, each alone "
           "(3 s after)", "sweep",
           Search(0.0, 0.0, 1.0, 4.0), Search(0.0, 0.0, 1.0, 3.0)),
)  # fmt: skip

BY_NAME = {f.name: f for f in FIGURES}


def parts(figure: Figure, conditions: Conditions, quick: bool) -> tuple[str, ...]:
    """The parallel parts of ``figure``: gait phases, leg joints, or one ``""``."""
    if figure.name == "push_walking_min_survived_N":
        return tuple(str(k) for k in ((0, 4) if quick else range(PHASES)))
    if figure.name == "joint_failure_survived":
        from quadarm.experiments.common import RobotSetup, describe

        desc = describe(RobotSetup(robot=conditions.robot))
        return tuple(desc.actuated_joints[: desc.n_leg_joints])
    return ("",)


def run_part(name: str, part: str, quick: bool, conditions: Conditions) -> dict[str, Any]:
    """Run one part of the figure ``name`` (in a worker): its trials and its outcome."""
    figure = BY_NAME[name]
    s = figure.quick if quick else figure.full

    def judge(value: float) -> Trial:
        probe = probe_for(name, value, part, s, conditions)
        command = probe.command_line(conditions)
        try:
            if figure.name == "payload_drop_recovery_s":
                trial = payload_recovery(probe, conditions, drop_time(s))
            elif probe.experiment == "walk":
                trial = walking(probe, conditions)
            else:
                trial = standing(probe, conditions)
        except SolverError as exc:  # the planner gave up: the run failed
            return Trial(value, False, {"error": str(exc), "command": command})
        return Trial(trial.value, trial.passed, {**trial.detail, "command": command})

    if figure.kind == "bisect":
        result: Bisection = bisect_limit(judge, s.passing, s.failing, s.resolution, s.known)
        return {"part": part, "bisection": _plain(result)}
    trial = judge(s.passing)
    return {"part": part, "trial": asdict(trial)}


def _plain(b: Bisection) -> dict[str, Any]:
    return {
        "value": b.value,
        "failed_at": b.failed_at,
        "bounded": b.bounded,
        "resolution": b.resolution,
        "trials": [asdict(t) for t in b.trials],
    }


Runner = Callable[[str, str, bool, Conditions], dict[str, Any]]

__all__ = ["BY_NAME", "FIGURES", "PHASES", "Figure", "Search", "parts", "probe_for", "run_part"]
