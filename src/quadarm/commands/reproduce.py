"""``quadarm reproduce``: the whole paper, one report."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:
    from quadarm.reproduce import ReproduceConfig


@dataclass(frozen=True)
class ReproduceCmd:
    """Run every experiment of the paper (A–D and the workspace comparison) and write
    report.html, report.md, metrics.json, figures and videos."""

    out: Path | None = None
    """output folder (default runs/reproduce-<UTC time>)"""
    overwrite: bool = False
    """clear a non-empty --out first (without it such a folder is refused)"""
    quick: bool = False
    """shortened durations (under 3 minutes here; what CI runs)"""
    video: bool = True
    """render MP4s of experiments A and D (--no-video to skip)"""
    workers: int = 2
    """worker processes"""
    robot: str = "hyq-hyarm"
    """the robot (`quadarm robots`); the paper's values are shown for hyq-hyarm only"""
    meshes: bool = True
    """dress the robot in its visual meshes in the runs and videos (--no-meshes: collision
    shapes, faster; the same metrics)"""
    world: Literal["realistic", "oracle"] = "realistic"
    """realistic (base-state estimator on real sensors, model error 0.05, floor friction 0.9;
    docs/worlds.md) or oracle (the plant's base state, no model error: the first release's
    conditions)"""
    seeds: int | None = None
    """seeds per case in --world (goals judged on the mean, ± std shown; default 5, 1 with
    --quick)"""
    oracle: bool = True
    """also run each case once in the oracle world, the report's second column (--no-oracle
    to skip)"""
    robots: str = ""
    """several robots, each in <out>/<robot>/, plus one cross-robot table (robots.md):
    `all` (the tested registry) or a comma-separated list"""

    def run(self) -> int:
        import time

        from quadarm.io.results import run_dir
        from quadarm.reproduce import reproduce

        if self.robots:
            return self._run_robots()
        self._config(Path("."), self.robot)  # every value is checked before a folder is made
        out = run_dir("reproduce", self.out, self.overwrite)
        t0 = time.perf_counter()
        summary = reproduce(self._config(out.resolve(), self.robot))
        print(
            f"goals: {summary['goals_met']} met, {summary['goals_not_met']} not met; "
            f"wall time {time.perf_counter() - t0:.0f} s"
        )
        for k, v in summary["errors"].items():
            print(f"failed: {k}: {v}")
        print(f"report: {out / 'report.html'}")
        return 0 if not summary["errors"] else 1

    def _config(self, out: Path, robot: str) -> ReproduceConfig:
        """The run's :class:`~quadarm.reproduce.ReproduceConfig` (its values checked) on
        ``robot`` into ``out``."""
        from quadarm.reproduce import ReproduceConfig

        return ReproduceConfig(out=out, quick=self.quick, video=self.video, workers=self.workers,
                               robot=robot, meshes=self.meshes, world=self.world,
                               seeds=self.seeds, oracle=self.oracle)  # fmt: skip

    def _run_robots(self) -> int:
        from quadarm.io.results import run_dir
        from quadarm.reproduce import reproduce
        from quadarm.robots.registry import registry_robots
        from quadarm.robots_table import robot_row, write_table

        names = registry_robots() if self.robots == "all" else self.robots.split(",")
        for name in names:
            self._config(Path("."), name)  # every name and value is checked before anything runs
        out = run_dir("reproduce-robots", self.out, self.overwrite)
        rows = []
        for name in names:
            print(f"robot {name}")
            rows.append(robot_row(name, reproduce(self._config((out / name).resolve(), name))))
        table = write_table(rows, out, self.quick)
        print(table.read_text())
        print(f"table: {table}")
        return 0 if not any(r["errors"] for r in rows) else 1
