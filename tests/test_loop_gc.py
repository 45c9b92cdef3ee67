"""The experiment loop freezes the garbage collector's objects for its duration
(``loop.FREEZE_GC``): the objects of the run's setup are left out of the collections made
while the ticks run, and the collector is as it was afterwards; a collector turned off, or
objects frozen already, are left alone."""

from __future__ import annotations

import gc
from pathlib import Path
from typing import Any

import pytest

from conftest import ROBOTS
from quadarm.bench import stand_scenario
from quadarm.experiments import loop


def _frozen_during_loop(tmp_path: Path) -> list[int]:
    """Run 20 ticks of the standing scenario; the freeze count seen at each tick."""
    tmp_path.mkdir(exist_ok=True)
    sc = stand_scenario(ROBOTS[0], "oracle")
    seen: list[int] = []

    def reference(t: float, meas: Any) -> Any:
        seen.append(gc.get_freeze_count())
        return sc.reference(t, meas)

    loop.run_closed_loop(sc.plant, sc.controller, reference, 0.02, tmp_path / "log.h5")
    assert len(seen) == 20
    return seen


def test_the_loop_freezes_what_exists_and_unfreezes_after(tmp_path: Path) -> None:
    assert gc.get_freeze_count() == 0
    seen = _frozen_during_loop(tmp_path)
    assert min(seen) > 1000  # the setup's objects (models, Numba's state): frozen
    assert gc.get_freeze_count() == 0 and gc.isenabled()


def test_a_loop_that_fails_unfreezes(tmp_path: Path) -> None:
    sc = stand_scenario(ROBOTS[0], "oracle")

    def failing(t: float, meas: Any) -> Any:
        raise RuntimeError("a reference that fails")

    with pytest.raises(RuntimeError, match="fails"):
        loop.run_closed_loop(sc.plant, sc.controller, failing, 0.02, tmp_path / "log.h5")
    assert gc.get_freeze_count() == 0


def test_a_collector_off_or_frozen_already_is_left_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    gc.disable()
    try:
        assert set(_frozen_during_loop(tmp_path)) == {0}
    finally:
        gc.enable()
    gc.freeze()  # the caller's own freeze: kept, not undone by the loop
    try:
        count = gc.get_freeze_count()
        seen = _frozen_during_loop(tmp_path / "b")
        # the scenario's thousands of objects, made after that freeze, were not frozen
        assert max(seen) < count + 1000 and gc.get_freeze_count() > count - 1000
    finally:
        gc.unfreeze()
    monkeypatch.setattr(loop, "FREEZE_GC", False)
    assert set(_frozen_during_loop(tmp_path / "c")) == {0}
