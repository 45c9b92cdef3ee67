"""benchmarks/compiled_floor.py: one tick's compiled calls are recorded and replayed."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

from conftest import ARM_ROBOTS

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "compiled_floor.py"


@pytest.fixture(scope="module")
def floor():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("compiled_floor", _PATH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_a_walking_tick_is_recorded_and_replayed(floor) -> None:  # type: ignore[no-untyped-def]
    r = floor.one_round(ARM_ROBOTS[0], "realistic", "swing", 20)
    names = [c["call"] for c in r["calls"]]
    # the tick's stages, each a compiled call, in the loop's order
    for first, then in [
        ("sensing._read_and_estimate", "crawl_kernel.tick"),
        ("crawl_kernel.tick", "online_payload._fused_update"),
        ("online_payload._fused_update", "platform_tick.tick_state"),
        ("platform_tick.tick_state", "tde._tde_step"),
        ("tde._tde_step", "loop._truth_row"),
    ]:
        assert names.index(first) < names.index(then), names
    assert all(c["arguments"] >= c["arrays"] >= 1 for c in r["calls"])
    for key in ("tick_us", "mj_step_us", "calls_from_python_us", "calls_compiled_us",
                "with_physics_us", "physics_alone_us"):  # fmt: skip
        assert math.isfinite(r[key]) and r[key] > 0.0, (key, r[key])
    assert r["floor_us"] == r["calls_compiled_us"] + r["mj_step_us"]
    # every recorded call belongs to one stage, in the loop's order, and each stage's hot
    # time is its calls' and its Python's
    stages = r["stages"]
    assert list(stages) == list(floor.STAGES)
    assert sum(st["calls"] for st in stages.values()) == len(names)
    # the reading with the EKF; feet FK, crawl, arm; payload, platform, TDE; the row
    counts = [stages[k]["calls"] for k in ("sensing", "reference", "controller", "tail")]
    assert counts == [1, 3, 3, 1]
    for st in stages.values():
        assert st["hot_us"] > 0.0
        assert st["hot_us"] == pytest.approx(st["calls_us"] + st["python_us"])
    assert r["stages_hot_us"] == pytest.approx(sum(st["hot_us"] for st in stages.values()))
    assert r["loop_tick_us"] > 0.0
    assert r["in_tick_extra_us"] == pytest.approx(
        r["loop_tick_us"] - r["stages_hot_us"] - r["mj_step_us"]
    )


def test_the_dispatcher_is_restored(floor) -> None:  # type: ignore[no-untyped-def]
    from numba.core import dispatcher

    with floor.Recording() as rec:
        assert "__call__" in vars(dispatcher.Dispatcher)
    assert "__call__" not in vars(dispatcher.Dispatcher)
    assert rec.calls == []
