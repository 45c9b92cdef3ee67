"""The compiled tick (experiments/compiled_tick.py) against the call-by-call tick it
replaces: the same log to the bit and the same statistics, over the ticks where Python takes
over (a run's first tick, the noise blocks' refills, plant events, gait events, a QP without
solution, a run that fails midway), and made by the compiled call everywhere else."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

from conftest import ROBOTS
from quadarm import bench
from quadarm.experiments import compiled_tick, loop
from quadarm.experiments.common import make_sensing
from quadarm.experiments.registry import get_experiment, make_config
from quadarm.robots.registry import DEFAULT_ROBOT


@dataclass
class _Case:
    plant: Any
    controller: Any
    reference: Any
    sensing: Any
    margin: Any = None
    events: tuple[Any, ...] = ()


def _run(
    monkeypatch: pytest.MonkeyPatch, enabled: bool, build: Any, seconds: float, path: Path,
    events: Any = None,
) -> tuple[loop.LoopStats | None, Exception | None, _Case]:  # fmt: skip
    """``seconds`` of the loop on a fresh ``build()`` with the compiled tick on or off; its
    statistics, or the error it raised."""
    monkeypatch.setattr(compiled_tick, "ENABLED", enabled)
    case = build()
    extra = () if events is None else events(case)
    try:
        stats = loop.run_closed_loop(
            case.plant, case.controller, case.reference, seconds, path,
            events=(*case.events, *extra), progress=False, sensing=case.sensing,
            stability_margin=case.margin,
        )  # fmt: skip
    except Exception as exc:  # the failing run's case
        return None, exc, case
    return stats, None, case


def _stand(world: str = "realistic", robot: str = DEFAULT_ROBOT) -> _Case:
    sc = bench.stand_scenario(robot, world)
    return _Case(sc.plant, sc.controller, sc.reference, sc.sensing)


def _experiment(name: str, robot: str = DEFAULT_ROBOT, **values: Any) -> Any:
    def build() -> _Case:
        config = make_config(name, {"robot": robot, **values})
        s = get_experiment(name).build(config)
        sensing = make_sensing(config.setup, s.plant)
        return _Case(s.plant, s.controller, s.reference, sensing, s.stability_margin, s.events)

    return build


def _same_logs(a: Path, b: Path) -> None:
    with h5py.File(a) as fa, h5py.File(b) as fb:
        assert sorted(fa) == sorted(fb)
        assert dict(fa.attrs) == dict(fb.attrs)
        for key in fa:
            if key == "qp_time_s":  # a clock's reading
                continue
            x, y = fa[key][()], fb[key][()]
            assert x.shape == y.shape, key
            assert np.array_equal(x, y, equal_nan=True), key


def _same_stats(a: loop.LoopStats, b: loop.LoopStats) -> None:
    for name in ("ticks", "fell", "fall_time_s", "qp_failures", "max_torque_ratio",
                 "max_torque_ratio_legs", "sim_time_s"):  # fmt: skip
        assert getattr(a, name) == getattr(b, name), name


def _both(monkeypatch: pytest.MonkeyPatch, tmp: Path, build: Any, seconds: float,
          events: Any = None) -> tuple[loop.LoopStats, loop.LoopStats, _Case]:  # fmt: skip
    tmp.mkdir(parents=True, exist_ok=True)
    ref, ref_err, _ = _run(monkeypatch, False, build, seconds, tmp / "ref.h5", events)
    fast, fast_err, case = _run(monkeypatch, True, build, seconds, tmp / "fast.h5", events)
    assert ref_err is None and fast_err is None, (ref_err, fast_err)
    assert ref is not None and fast is not None
    assert ref.compiled_ticks == 0
    _same_stats(ref, fast)
    _same_logs(tmp / "ref.h5", tmp / "fast.h5")
    return ref, fast, case


def test_standing_run_is_the_call_by_call_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path):
    """1.1 s standing (hyq-hyarm, realistic world, seed 0): a noise block's refill at tick
    1000, the log's chunks of 250; all but the first tick and the refill compiled."""
    _, fast, _ = _both(monkeypatch, tmp_path, _stand, 1.1)
    assert fast.compiled_ticks >= fast.ticks - 3, fast


def test_experiment_a_setup_with_approach_and_sines(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Experiment A's arm: the approach call by call, its sinusoids compiled; same log."""
    build = _experiment("static-arm")
    approach = build().reference.arm.approach
    seconds = (0.0 if approach is None else approach.t_end) + 0.6
    _, fast, _ = _both(monkeypatch, tmp_path, build, seconds)
    assert fast.compiled_ticks >= 500, fast  # the 0.6 s after the approach


def test_walk_with_gait_events_payload_and_margin(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Experiment D's walk (crawl planner, arm swinging, online payload estimator, the
    stance stability margin) over its start, shifts, swings and touchdowns, a 2 kg payload
    attached midway: the same log; the gait's events finished in Python, the rest compiled."""
    build = _experiment("walk", payload_kg=2.0, attach_time_s=2.5, duration_s=4.0)
    _, fast, case = _both(monkeypatch, tmp_path, build, 4.0)
    assert case.reference.planner.steps >= 2  # touchdowns happened
    assert fast.compiled_ticks >= 0.9 * fast.ticks, fast


def test_oracle_world_standing_and_walking(monkeypatch: pytest.MonkeyPatch, tmp_path: Path):
    """The oracle world (the plant's measurement with its noise, no estimator): standing
    over a noise block's refill, and the walk with its events; the same logs."""
    _, fast, _ = _both(monkeypatch, tmp_path / "stand", lambda: _stand("oracle"), 1.1)
    assert fast.compiled_ticks >= fast.ticks - 3, fast
    walk = _experiment("walk", world="oracle", duration_s=3.0)
    _, fast, case = _both(monkeypatch, tmp_path / "walk", walk, 3.0)
    assert case.sensing is None and case.reference.planner.steps >= 2
    assert fast.compiled_ticks >= 0.9 * fast.ticks, fast


@pytest.mark.parametrize("robot", ROBOTS)
def test_every_robot_standing_and_walking(
    robot: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Every registered robot (hydraulic, gear motors, a hydraulic base with an electric arm):
    standing 0.6 s and walking 2.5 s in the realistic world, the same logs; compiled where
    its actuators' update is one of the compiled ones (all of the registry's)."""
    _, fast, case = _both(monkeypatch, tmp_path / "stand", lambda: _stand(robot=robot), 0.6)
    assert compiled_tick._apply_kind(case.plant) is not None, type(case.plant.actuator)
    assert fast.compiled_ticks >= fast.ticks - 2, fast
    walk = _experiment("walk", robot=robot, duration_s=2.5)
    _, fast, _ = _both(monkeypatch, tmp_path / "walk", walk, 2.5)
    assert fast.compiled_ticks >= 0.9 * fast.ticks, fast


def test_payload_experiment_after_its_tare(monkeypatch: pytest.MonkeyPatch, tmp_path: Path):
    """Experiment C (standing, the estimator with its tare, 5 kg attached): the tare's
    window call by call, then compiled; the same log."""
    build = _experiment("payload", duration_s=6.0)
    _, fast, _ = _both(monkeypatch, tmp_path, build, 6.0)
    assert fast.compiled_ticks >= 1000, fast


@dataclass(frozen=True)
class _Call:
    """A plant event that calls ``fn`` (the tests' way to change things mid-run)."""

    t_s: float
    fn: Any

    def apply(self, plant: Any) -> None:
        self.fn(plant)


def test_events_payload_and_a_qp_without_solution(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """A payload set on the plant (the compiled tick takes the plant anew) and 30 ms of a
    non-finite desired angular rate (the QP cannot be built: the workspace's fallback,
    finished in Python): the same log, the same QP failures."""

    def events(case: _Case) -> tuple[_Call, ...]:
        w = case.reference.ref.w_base_W

        def bad(_: Any) -> None:
            w[2] = np.nan

        def good(_: Any) -> None:
            w[2] = 0.0

        return (
            _Call(0.2, lambda plant: plant.set_payload(1.5)),
            _Call(0.4, bad),
            _Call(0.43, good),
        )

    ref, fast, _ = _both(monkeypatch, tmp_path, _stand, 0.7, events)
    assert ref.qp_failures > 0  # the case happened
    assert fast.compiled_ticks >= fast.ticks - 40, fast


def test_a_run_failing_midway_keeps_every_row(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """An error at 0.37 s: the log holds the same 370 rows either way, not completed."""

    def boom(_: Any) -> None:
        raise RuntimeError("a plant event failed")

    def events(_: _Case) -> tuple[_Call, ...]:
        return (_Call(0.37, boom),)

    _, ref_err, _ = _run(monkeypatch, False, _stand, 1.0, tmp_path / "ref.h5", events)
    _, fast_err, _ = _run(monkeypatch, True, _stand, 1.0, tmp_path / "fast.h5", events)
    assert isinstance(ref_err, RuntimeError) and isinstance(fast_err, RuntimeError)
    _same_logs(tmp_path / "ref.h5", tmp_path / "fast.h5")
    with h5py.File(tmp_path / "fast.h5") as f:
        assert f["t"].shape == (370,)
        assert not f.attrs["completed"]


def test_not_taken_where_its_pieces_differ(monkeypatch: pytest.MonkeyPatch) -> None:
    """The oracle world without the compiled reading, another margin function, another
    payload estimator, or the switch off: None."""
    case = _stand()
    rec: Any = type("R", (), {"chunk": 250})()
    stats = loop.LoopStats()

    def tail(margin: Any = None) -> Any:
        return type("T", (), {"fused": True, "stability_margin": margin, "rec": rec})()

    def build(sensing: Any = case.sensing, margin: Any = None) -> Any:
        return compiled_tick.CompiledTick.build(
            case.plant, case.controller, case.reference, sensing, tail(margin), stats
        )

    assert build() is not None
    assert build(sensing=None) is not None  # the oracle world, where the plant's reading is
    monkeypatch.setattr(case.plant, "compiled_measure", False)
    assert build(sensing=None) is None
    assert build(margin=loop.stance_stability_margin) is None  # standing: no margin taken
    monkeypatch.setattr(case.controller, "payload_estimator", object())
    assert build() is None
    monkeypatch.setattr(case.controller, "payload_estimator", None)
    monkeypatch.setattr(compiled_tick, "ENABLED", False)
    assert build() is None
