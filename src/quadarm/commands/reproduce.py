"""``quadarm reproduce``: the whole paper, one report."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

import tyro

if TYPE_CHECKING:
    from quadarm.experiments.common import RobotSetup
    from quadarm.experiments.world import World


@dataclass(frozen=True)
class ReproduceCmd:
    """Run every experiment of the paper (A–D and the workspace comparison) and write
    report.html, report.md, metrics.json, figures and videos (--stress: and the stress
    campaign, with its section in the report)."""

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
    stress: bool = False
    """also run the stress campaign (`quadarm stress`, quick with --quick) into <out>/stress/
    and give the report its section (hyq-hyarm only; long: off by default). A campaign already
    in <out>/stress/ (`quadarm stress --out <out>/stress` before) is included without it"""
    experiments: str = ""
    """only these sections, comma-separated: static-arm, arm-tracking, payload, walk,
    hand-hold, brace, impedance, workspace (default: all)"""
    config: Annotated[Path | None, tyro.conf.arg(metavar="FILE")] = None
    """a config file's [setup] (a run's config.toml, or a hand-written one): the robot setup,
    world and plant faults of every case; --robot, --world, --meshes given beside it set over
    it (docs/faults.md)"""
    given: Annotated[tuple[str, ...], tyro.conf.Suppress] = ()
    """the flags on the command line (set by the CLI)"""

    def run(self) -> int:
        import time

        from quadarm.experiments.common import default_mount
        from quadarm.reproduce import ReproduceConfig, reproduce

        setup = self._file_setup()  # a bad file is refused before a folder is made
        if self.robots:
            return self._run_robots(setup)
        robot, world, meshes = self._robot_world_meshes(setup)
        default_mount(robot)  # refuse an unknown robot before a folder is made
        cfg = ReproduceConfig(out=Path("."), quick=self.quick, video=self.video,
                              workers=self.workers, robot=robot, meshes=meshes, world=world,
                              seeds=self.seeds, oracle=self.oracle, stress=self.stress,
                              setup=self._case_setup(setup, robot, world),
                              config_file=self.config,
                              experiments=self._sections())  # fmt: skip
        out = self._out_dir()
        t0 = time.perf_counter()
        cfg = replace(cfg, out=out.resolve())
        summary = reproduce(cfg)
        print(
            f"goals: {summary['goals_met']} met, {summary['goals_not_met']} not met; "
            f"wall time {time.perf_counter() - t0:.0f} s"
        )
        for k, v in summary["errors"].items():
            print(f"failed: {k}: {v}")
        for k, v in summary.get("not_applicable", {}).items():
            print(f"not applicable: {k}: {v}")
        print(f"report: {out / 'report.html'}")
        return 0 if not summary["errors"] else 1

    def _sections(self) -> tuple[str, ...]:
        """``--experiments`` as names (checked by :class:`~quadarm.reproduce.ReproduceConfig`)."""
        return tuple(n.strip() for n in self.experiments.split(",") if n.strip())

    def _file_setup(self) -> RobotSetup | None:
        """``--config``'s setup (:mod:`quadarm.reproduce_config`), or ``None``."""
        if self.config is None:
            return None
        from quadarm.reproduce_config import read_setup

        return read_setup(self.config)

    def _given(self, name: str) -> bool:
        return f"--{name}" in self.given or f"--no-{name}" in self.given

    def _robot_world_meshes(self, setup: RobotSetup | None) -> tuple[str, World, bool]:
        """The robot, world and meshes: the flags, or the file's where a flag is not given."""
        if setup is None:
            return self.robot, self.world, self.meshes
        return (
            self.robot if self._given("robot") else setup.robot,
            self.world if self._given("world") else setup.world,
            self.meshes if self._given("meshes") else setup.plant.meshes,
        )

    @staticmethod
    def _case_setup(setup: RobotSetup | None, robot: str, world: World) -> RobotSetup | None:
        if setup is None:
            return None
        from quadarm.reproduce_config import setup_for

        return setup_for(setup, robot, world)

    def _out_dir(self) -> Path:
        """``--out``: new or empty, or holding only a finished stress campaign (``stress/``
        with its stress.json: kept, and included in the report)."""
        from quadarm.io.results import run_dir
        from quadarm.reproduce import STRESS_DIR, existing_campaign

        out = self.out
        if out is not None and not self.overwrite and out.is_dir():
            if [p.name for p in out.iterdir()] == [STRESS_DIR] and existing_campaign(out):
                return out
        return run_dir("reproduce", out, self.overwrite)

    def _run_robots(self, setup: RobotSetup | None) -> int:
        from quadarm.errors import ConfigError
        from quadarm.experiments.common import default_mount
        from quadarm.io.results import run_dir
        from quadarm.reproduce import ReproduceConfig, reproduce
        from quadarm.robots.registry import registry_robots
        from quadarm.robots_table import robot_row, write_table

        if self.stress:
            raise ConfigError(
                "--stress with --robots: the stress campaign runs on hyq-hyarm only "
                "(quadarm stress); valid: --stress without --robots"
            )
        names = registry_robots() if self.robots == "all" else self.robots.split(",")
        _, world, meshes = self._robot_world_meshes(setup)

        def config(name: str, out: Path) -> ReproduceConfig:
            return ReproduceConfig(out=out, quick=self.quick,
                                   video=self.video, workers=self.workers, robot=name,
                                   meshes=meshes, world=world, seeds=self.seeds,
                                   oracle=self.oracle, setup=self._case_setup(setup, name, world),
                                   config_file=self.config,
                                   experiments=self._sections())  # fmt: skip

        for name in names:  # every name and value is checked before anything runs
            default_mount(name)
            config(name, Path("."))
        out = run_dir("reproduce-robots", self.out, self.overwrite)
        rows = []
        for name in names:
            print(f"robot {name}")
            rows.append(robot_row(name, reproduce(config(name, (out / name).resolve()))))
        table = write_table(rows, out, self.quick)
        print(table.read_text())
        print(f"table: {table}")
        return 0 if not any(r["errors"] for r in rows) else 1
