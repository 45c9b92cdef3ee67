"""Throughput of a study: runs per minute and worker utilisation from its own clocks."""

from __future__ import annotations

import math

import pytest

from quadarm.throughput import TASK_WALL_KEY, Throughput, busy_time


def test_two_workers_busy_all_the_time_and_half_of_it() -> None:
    full = Throughput(runs=8, workers=2, wall_s=40.0, busy_s=80.0, startup_s=3.0)
    assert full.runs_per_minute == pytest.approx(12.0)
    assert full.worker_utilisation == pytest.approx(1.0)
    half = Throughput(runs=8, workers=2, wall_s=80.0, busy_s=80.0)
    assert half.worker_utilisation == pytest.approx(0.5)
    d = full.as_dict()
    assert d["runs_per_minute"] == pytest.approx(12.0) and d["startup_s"] == 3.0
    assert "12.00 runs/min" in full.line() and "busy 100 %" in full.line()


def test_busy_time_skips_runs_without_a_time() -> None:
    rows = [{TASK_WALL_KEY: 2.5}, {TASK_WALL_KEY: float("nan")}, {"error": "x"}, {TASK_WALL_KEY: 1}]
    assert busy_time(rows) == pytest.approx(3.5)
    assert math.isnan(Throughput(0, 2, 0.0, 0.0).runs_per_minute)


def test_from_runs_counts_only_workers_that_could_have_had_a_run() -> None:
    rows = [{TASK_WALL_KEY: 10.0}, {TASK_WALL_KEY: 6.0}, {"error": "x"}]
    t = Throughput.from_runs(rows, workers=2, wall_s=10.0, startup_s=1.5)
    assert (t.runs, t.workers, t.busy_s, t.startup_s) == (3, 2, 16.0, 1.5)
    assert t.worker_utilisation == pytest.approx(0.8)
    one = Throughput.from_runs([{TASK_WALL_KEY: 4.0}], workers=2, wall_s=5.0, startup_s=0.0)
    assert one.workers == 1 and one.worker_utilisation == pytest.approx(0.8)
    assert Throughput.from_runs([], workers=2, wall_s=0.0, startup_s=0.0).workers == 1
