"""Throughput of a study (a sweep, a reproduction): runs per minute and how busy the workers were.

Two numbers, from the study's own clocks:

* ``runs_per_minute`` = runs / wall time of the study × 60 (the study's wall time: from the
  first run's submission to the last result, workers already started; ``startup_s`` apart);
* ``worker_utilisation`` = Σ each run's own wall time / (workers × that wall time): 1.0 when
  every worker ran a run all the time. It is *not* the speed-up against one worker — two runs
  sharing a machine's cores or memory bandwidth each run slower, which this number cannot see.
  The parallel efficiency "k workers against one", ``T₁ / (k T_k)`` from two timed runs of the
  same study, is measured by ``benchmarks/sweep_efficiency.py`` (docs/benchmarks.md).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Throughput:
    """What a study's clocks say (see the module docstring).

    Attributes:
        runs: runs completed (failed runs included: they took a worker's time too).
        workers: worker processes.
        wall_s: from the first submission to the last result [s].
        busy_s: the sum of every run's own wall time, as its worker measured it around the
            whole run (build, loop, metrics, figures) [s].
        startup_s: starting the workers before the first submission [s].
    """

    runs: int
    workers: int
    wall_s: float
    busy_s: float
    startup_s: float = 0.0

    @property
    def runs_per_minute(self) -> float:
        return 60.0 * self.runs / self.wall_s if self.wall_s > 0 else float("nan")

    @property
    def worker_utilisation(self) -> float:
        if self.wall_s <= 0 or self.workers < 1:
            return float("nan")
        return self.busy_s / (self.workers * self.wall_s)

    def as_dict(self) -> dict[str, Any]:
        """The ``throughput`` object of ``sweep.json`` and the reproduction's ``metrics.json``."""
        return {
            "runs": self.runs,
            "workers": self.workers,
            "wall_s": self.wall_s,
            "startup_s": self.startup_s,
            "busy_s": self.busy_s,
            "runs_per_minute": self.runs_per_minute,
            "worker_utilisation": self.worker_utilisation,
        }

    @classmethod
    def from_runs(
        cls, results: Iterable[dict[str, Any]], workers: int, wall_s: float, startup_s: float
    ) -> Throughput:
        """A study's throughput from its runs' results (each carrying its
        :data:`TASK_WALL_KEY`) and its own clocks; ``workers`` is capped at the number of runs
        (a worker that got none was never busy, and is not counted idle)."""
        runs = list(results)
        return cls(
            runs=len(runs),
            workers=max(min(workers, len(runs)), 1),
            wall_s=wall_s,
            busy_s=busy_time(runs),
            startup_s=startup_s,
        )

    def line(self) -> str:
        """One line for the terminal."""
        return (
            f"{self.runs} runs in {self.wall_s:.1f} s on {self.workers} workers "
            f"(+{self.startup_s:.1f} s to start them): {self.runs_per_minute:.2f} runs/min, "
            f"workers busy {100 * self.worker_utilisation:.0f} % of the time"
        )


#: The key under which a worker returns a run's wall time, measured around the whole run [s].
TASK_WALL_KEY = "task_wall_s"


def busy_time(results: Iterable[dict[str, Any]]) -> float:
    """Σ of the runs' :data:`TASK_WALL_KEY` (a run without one counts 0)."""
    total = 0.0
    for r in results:
        w = r.get(TASK_WALL_KEY)
        if isinstance(w, (int, float)) and w == w:
            total += float(w)
    return total


__all__ = ["TASK_WALL_KEY", "Throughput", "busy_time"]
