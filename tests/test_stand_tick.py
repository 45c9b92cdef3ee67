"""The compiled standing tick (experiments/stand_tick.py) against the call-by-call tick it
replaces: the same log to the bit and the same statistics, over the ticks where Python takes
over (a run's first tick, the noise blocks' refills, plant events, a QP without solution, a
run that fails midway), and made by the compiled call everywhere else."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

from quadarm import bench
from quadarm.experiments import loop, stand_tick
from quadarm.experiments.common import make_sensing
from quadarm.experiments.registry import get_experiment, make_config
from quadarm.robots.registry import DEFAULT_ROBOT


def _run(
    monkeypatch: pytest.MonkeyPatch, enabled: bool, build: Any, seconds: float, path: Path,
    events: Any = (),
) -> tuple[loop.LoopStats | None, Exception | None]:  # fmt: skip
    monkeypatch.setattr(stand_tick, "ENABLED", enabled)
    plant, controller, reference, sensing = build()
    try:
        stats = loop.run_closed_loop(
            plant, controller, reference, seconds, path, events=events(reference)
            if callable(events) else events, progress=False, sensing=sensing,
        )  # fmt: skip
    except Exception as exc:  # the failing run's case
        return None, exc
    return stats, None


def _stand() -> tuple[Any, ...]:
    sc = bench.stand_scenario(DEFAULT_ROBOT)
    return sc.plant, sc.controller, sc.reference, sc.sensing


def _static_arm() -> tuple[Any, ...]:
    """Experiment A's setup (the arm's approach, then its sinusoids), realistic world."""
    config = make_config("static-arm", {"robot": DEFAULT_ROBOT})
    setup = get_experiment("static-arm").build(config)
    return setup.plant, setup.controller, setup.reference, make_sensing(config.setup, setup.plant)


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


def test_standing_run_is_the_call_by_call_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path):
    """1.1 s standing (hyq-hyarm, realistic world, seed 0): a noise block's refill at tick
    1000, the log's chunks of 250; all but the first tick and the refill compiled."""
    ref, ref_err = _run(monkeypatch, False, _stand, 1.1, tmp_path / "ref.h5")
    fast, fast_err = _run(monkeypatch, True, _stand, 1.1, tmp_path / "fast.h5")
    assert ref_err is None and fast_err is None
    assert ref is not None and fast is not None
    assert ref.compiled_ticks == 0
    assert fast.compiled_ticks >= fast.ticks - 3, fast
    _same_stats(ref, fast)
    _same_logs(tmp_path / "ref.h5", tmp_path / "fast.h5")


def test_experiment_a_setup_with_approach_and_sines(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Experiment A's arm: the approach call by call, its sinusoids compiled; same log."""
    config = make_config("static-arm", {"robot": DEFAULT_ROBOT})
    approach = get_experiment("static-arm").build(config).reference.arm.approach
    seconds = (0.0 if approach is None else approach.t_end) + 0.6
    ref, _ = _run(monkeypatch, False, _static_arm, seconds, tmp_path / "ref.h5")
    fast, _ = _run(monkeypatch, True, _static_arm, seconds, tmp_path / "fast.h5")
    assert ref is not None and fast is not None
    assert fast.compiled_ticks >= 500, fast  # the 0.6 s after the approach
    _same_stats(ref, fast)
    _same_logs(tmp_path / "ref.h5", tmp_path / "fast.h5")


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

    def events(reference: Any) -> tuple[_Call, ...]:
        w = reference.ref.w_base_W

        def bad(_: Any) -> None:
            w[2] = np.nan

        def good(_: Any) -> None:
            w[2] = 0.0

        return (
            _Call(0.2, lambda plant: plant.set_payload(1.5)),
            _Call(0.4, bad),
            _Call(0.43, good),
        )

    ref, _ = _run(monkeypatch, False, _stand, 0.7, tmp_path / "ref.h5", events)
    fast, _ = _run(monkeypatch, True, _stand, 0.7, tmp_path / "fast.h5", events)
    assert ref is not None and fast is not None
    assert ref.qp_failures > 0  # the case happened
    assert fast.compiled_ticks >= fast.ticks - 40, fast
    _same_stats(ref, fast)
    _same_logs(tmp_path / "ref.h5", tmp_path / "fast.h5")


def test_a_run_failing_midway_keeps_every_row(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """An error at 0.37 s: the log holds the same 370 rows either way, not completed."""

    def boom(_: Any) -> None:
        raise RuntimeError("a plant event failed")

    events = (_Call(0.37, boom),)
    _, ref_err = _run(monkeypatch, False, _stand, 1.0, tmp_path / "ref.h5", events)
    _, fast_err = _run(monkeypatch, True, _stand, 1.0, tmp_path / "fast.h5", events)
    assert isinstance(ref_err, RuntimeError) and isinstance(fast_err, RuntimeError)
    _same_logs(tmp_path / "ref.h5", tmp_path / "fast.h5")
    with h5py.File(tmp_path / "fast.h5") as f:
        assert f["t"].shape == (370,)
        assert not f.attrs["completed"]


def test_not_taken_where_its_pieces_differ(monkeypatch: pytest.MonkeyPatch) -> None:
    """The oracle world (no estimator), a payload estimator or a stability margin: None."""
    plant, controller, reference, sensing = _stand()
    rec: Any = type("R", (), {"chunk": 250})()
    stats = loop.LoopStats()

    def tail(margin: Any = None) -> Any:
        return type("T", (), {"fused": True, "stability_margin": margin, "rec": rec})()

    build = stand_tick.CompiledStandTick.build
    assert build(plant, controller, reference, sensing, tail(), stats) is not None
    assert build(plant, controller, reference, None, tail(), stats) is None
    assert build(plant, controller, reference, sensing, tail(loop.stance_stability_margin),
                 stats) is None  # fmt: skip
    monkeypatch.setattr(controller, "payload_estimator", object())
    assert build(plant, controller, reference, sensing, tail(), stats) is None
    monkeypatch.setattr(stand_tick, "ENABLED", False)
    monkeypatch.setattr(controller, "payload_estimator", None)
    assert build(plant, controller, reference, sensing, tail(), stats) is None
