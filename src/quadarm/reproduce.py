"""``quadarm reproduce``: every experiment of the paper, one report.

Every experiment's paper cases (``Experiment.paper_cases``: A, Table II's six cases; B, TDE and
PD; C, 5 kg payload; D, crawl with the arm moving, without and with a 5 kg payload), the cases
beyond the paper (its future work: hand-hold, brace, impedance) and the workspace comparison
run as independent simulations in worker processes (two by default, one per core here), then
the report is assembled: ``report.html`` (self-contained, figures embedded), ``report.md``,
``metrics.json`` for the whole run, ``figures/`` (PNG and SVG) and each experiment's own
folder; with ``video``, MP4s of experiment A (with and without optimization side by side), D
and the experiments beyond the paper in ``videos/``.

With ``stress`` the robustness campaign of ``quadarm stress`` runs too, into ``stress/``, and the
report gets its section (:mod:`quadarm.report.stress_section`); a campaign already in
``stress/`` (``quadarm stress --out DIR/stress`` before) is included without rerunning it. With
a ``setup`` (``--config FILE``, :mod:`quadarm.reproduce_config`) every case runs on it.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadarm.errors import ConfigError, NotApplicable, check_range
from quadarm.experiments.paper import NOT_APPLICABLE_KEY, PaperCase
from quadarm.experiments.registry import get_experiment
from quadarm.robots.registry import PAPER_ROBOT

if TYPE_CHECKING:
    from quadarm.experiments.common import RobotSetup
    from quadarm.report.stress_section import StressRun
    from quadarm.throughput import Throughput

#: The paper's experiments, in the report's order (sections A–D) …
PAPER_EXPERIMENTS = ("static-arm", "arm-tracking", "payload", "walk")
#: … the experiments beyond the paper (its future work), in the report's "beyond" part …
BEYOND_EXPERIMENTS = ("hand-hold", "brace", "impedance")
#: … every section of the report, in order …
REPORT_EXPERIMENTS = PAPER_EXPERIMENTS + BEYOND_EXPERIMENTS
#: … and in the order their cases start: longest first (they share the workers better).
RUN_ORDER = ("walk", "hand-hold", "brace", "impedance", "static-arm", "arm-tracking", "payload")
#: The stress campaign's folder in a reproduction.
STRESS_DIR = "stress"
#: What ``experiments`` (``--experiments``) may name: every report section's experiment and the
#: workspace comparison.
SECTIONS = (*REPORT_EXPERIMENTS, "workspace")


@dataclass(frozen=True)
class ReproduceConfig:
    """What ``quadarm reproduce`` runs.

    Attributes:
        out: output folder.
        quick: shortened durations (what CI runs; goals that need the full length may then
            show "not met", and the report says the run was shortened).
        video: render the MP4s.
        workers: worker processes.
        robot: the robot every case runs on (``quadarm robots``). The paper's values and goals
            apply to ``hyq-hyarm`` only; for another robot the cases are adapted to it
            (:func:`robot_overrides`), the report shows its numbers without judging them
            against the paper, and the workspace comparison (of the HyArm's mounts) is left out.
        meshes: dress the robot in its visual meshes in the runs and the videos (False: the
            collision shapes; faster to build, the same metrics).
        world: the world every case runs in (realistic or oracle; docs/worlds.md).
        seeds: seeds of every case in ``world`` (0 … seeds − 1; the seed draws the sensor
            noise, the IMU biases and the model error); the report gives each goal's value as
            the mean over the seeds ± their standard deviation and judges the mean. Default:
            5 for the full run, 1 with ``quick``. Figures and videos show seed 0.
        oracle: also run every case once (seed 0) in the oracle world, shown as the report's
            second column (only where ``world`` is realistic).
        stress: also run the stress campaign (``quadarm stress``, quick with ``quick``) into
            ``stress/`` and give the report its section; on the paper's robot only (the
            campaign's). A campaign already in ``stress/`` is included with or without it.
        setup: the robot setup every case runs with (``--config FILE``; its robot and world
            are ``robot`` and ``world``); ``None``: the defaults.
        config_file: the file ``setup`` was read from (for the report).
        experiments: the sections to run, by experiment name (:data:`SECTIONS`; ``workspace``
            for the workspace comparison); empty: all. The report then has those sections only
            and says so.
    """

    out: Path
    quick: bool = False
    video: bool = True
    workers: int = 2
    robot: str = "hyq-hyarm"
    meshes: bool = True
    world: str = "realistic"
    seeds: int | None = None
    oracle: bool = True
    stress: bool = False
    setup: RobotSetup | None = None
    config_file: Path | None = None
    experiments: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in self.experiments:
            if name not in SECTIONS:
                raise ConfigError(
                    f"experiments (--experiments): unknown section {name!r}; valid: "
                    f"{', '.join(SECTIONS)} (comma-separated; empty: all)"
                )
        if self.seeds is not None:
            check_range("seeds (--seeds)", self.seeds, 1, 100)
        check_range("workers (--workers)", self.workers, 1, 64)
        from quadarm.experiments.world import check_world

        check_world(self.world)
        from quadarm.experiments.common import default_mount

        default_mount(self.robot)  # an unknown robot is refused before anything runs
        if self.stress and self.robot != PAPER_ROBOT:
            raise ConfigError(
                f"--stress with --robot {self.robot}: the stress campaign runs on {PAPER_ROBOT} "
                f"only (quadarm stress); valid: --robot {PAPER_ROBOT}, or leave --stress out"
            )
        if self.setup is not None and (self.setup.robot, self.setup.world) != (
            self.robot,
            self.world,
        ):
            raise ConfigError(
                f"setup on {self.setup.robot} in the {self.setup.world} world: the "
                f"reproduction runs {self.robot} in the {self.world} world"
            )

    @property
    def n_seeds(self) -> int:
        """The seeds every case runs with in ``world``."""
        return self.seeds if self.seeds is not None else (1 if self.quick else 5)

    @property
    def with_oracle(self) -> bool:
        """Whether the oracle world runs as the second column."""
        return self.oracle and self.world != "oracle"

    @property
    def paper_robot(self) -> bool:
        """The run is on the paper's robot: its values and goals apply."""
        return self.robot == PAPER_ROBOT

    def selected(self, name: str) -> bool:
        """Whether the section ``name`` (an experiment, or ``workspace``) runs."""
        return not self.experiments or name in self.experiments


@dataclass(frozen=True)
class Task:
    """One job of a reproduction.

    Attributes:
        key: its name in the results (a case's key, ``workspace``, a video's key).
        kind: ``experiment``, ``workspace`` or ``video``.
        name: the experiment's registry name (``workspace``, ``video`` for the others).
        overrides: experiment or workspace parameters; a video's ``logs`` and ``labels``.
        out: its run folder (a video: its file).
        case: the paper case it runs (experiments only).
        meshes: the plant with its visual meshes (experiments and videos).
        variant: ``""`` for the main world's seed 0 (figures, videos, the cross-robot table),
            ``seedN`` for its other seeds, ``oracle`` for the oracle column; the key then ends
            in ``@variant``.
        setup: the robot setup the case runs on, its overrides set over it (``--config``);
            ``None``: the experiment's defaults.
    """

    key: str
    kind: str
    name: str
    overrides: tuple[tuple[str, Any], ...]
    out: Path
    case: PaperCase | None = None
    meshes: bool = True
    variant: str = ""
    setup: RobotSetup | None = None


def variant_dir(out: Path, variant: str) -> Path:
    """Where a variant's case folders go: ``out`` (seed 0), ``out/seeds/seedN``, ``out/oracle``."""
    if not variant:
        return out
    return out / "oracle" if variant == "oracle" else out / "seeds" / variant


def plan(config: ReproduceConfig) -> list[Task]:
    """The simulations of a reproduction: every paper case of every experiment (in the main
    world for each seed, then once in the oracle world), then the workspace comparison. On a
    robot without an arm the experiments that need one are left out."""
    from quadarm.experiments.common import RobotSetup, describe

    out = config.out
    variants = [("", config.world, 0)]
    variants += [(f"seed{s}", config.world, s) for s in range(1, config.n_seeds)]
    if config.with_oracle:
        variants.append(("oracle", "oracle", 0))
    setup = config.setup if config.setup is not None else RobotSetup(robot=config.robot)
    has_arm = describe(setup).n_arm > 0
    names = [
        n for n in RUN_ORDER if config.selected(n) and (has_arm or not get_experiment(n).needs_arm)
    ]
    tasks = []
    for variant, world, seed in variants:
        base = variant_dir(out, variant)
        for name in names:
            for case in get_experiment(name).paper_cases(config.quick):
                fixed = dict(case.overrides).get("world")  # a case stated for one world: once
                if fixed is not None and variant:
                    continue
                overrides = (*robot_overrides(config.robot, name, case.overrides),
                             *((("world", world),) if fixed is None else ()),
                             *((("seed", seed),) if seed else ()))  # fmt: skip
                key = case.key + (f"@{variant}" if variant else "")
                tasks.append(Task(key, "experiment", name, overrides, base / case.folder, case,
                                  config.meshes, variant, config.setup))  # fmt: skip
    if not config.paper_robot or not config.selected("workspace"):
        return tasks
    samples = 2**16 if config.quick else 2**21
    tasks.append(Task("workspace", "workspace", "workspace", (("samples", samples),),
                      out / "workspace"))  # fmt: skip
    return tasks


def robot_overrides(
    robot: str, experiment: str, overrides: tuple[tuple[str, Any], ...]
) -> tuple[tuple[str, Any], ...]:
    """A paper case's parameters on ``robot``: unchanged for hyq-hyarm; on another robot the
    5 kg payloads become the arm's rated payload where that is smaller (experiment C then
    measures the estimate at the rating) and the walks use the robot's derived speed."""
    if robot == PAPER_ROBOT:
        return overrides
    from quadarm.control.tuning import tuning
    from quadarm.robots.description import build_description

    desc = build_description(None, robot=robot)
    out = dict(overrides)
    out["robot"] = robot
    if experiment == "payload":
        out["mass_kg"] = desc.rated_payload_kg
    if experiment in ("walk", "hand-hold"):
        out["speed_mps"] = round(tuning(desc).crawl.speed_mps, 4)
        if "payload_kg" in out:
            out["payload_kg"] = min(float(out["payload_kg"]), desc.rated_payload_kg)
    return tuple(out.items())


def video_plan(config: ReproduceConfig, tasks: list[Task]) -> list[Task]:
    """The videos the experiments ask for, from their cases' logs, into ``videos/``."""
    folders = {t.key: t.out for t in tasks}
    vdir = config.out / "videos"
    return [
        Task(v.key, "video", "video",
             (("logs", tuple(str(folders[c] / "log.h5") for c in v.cases)), ("labels", v.labels)),
             vdir / v.file, meshes=config.meshes)
        for name in REPORT_EXPERIMENTS
        for v in get_experiment(name).paper_videos()
        if all(c in folders for c in v.cases)  # its cases ran (an arm-less robot: not A–C)
    ]  # fmt: skip


def run_task(task: Task) -> dict[str, Any]:
    """Run one task (in a worker process); returns its metrics with its own wall time
    (:data:`~quadarm.throughput.TASK_WALL_KEY`, for the reproduction's throughput)."""
    from quadarm.throughput import TASK_WALL_KEY

    t0 = time.perf_counter()
    result = _run_task(task)
    result[TASK_WALL_KEY] = time.perf_counter() - t0
    return result


def _run_task(task: Task) -> dict[str, Any]:
    overrides = dict(task.overrides)
    if task.kind == "experiment":
        from quadarm.experiments.registry import get_experiment, with_meshes
        from quadarm.experiments.runner import run

        config = with_meshes(case_config(task), task.meshes)
        return run(get_experiment(task.name), config, task.out, progress=False)
    if task.kind == "workspace":
        from quadarm.analysis.workspace import WorkspaceConfig, run_workspace

        task.out.mkdir(parents=True, exist_ok=True)
        return run_workspace(WorkspaceConfig(out=task.out, **overrides))
    from quadarm.viz.render import log_frames, side_by_side, write_video

    logs = [Path(p) for p in overrides["logs"]]
    if len(logs) == 2:
        labels = tuple(overrides["labels"]) or None
        frames = side_by_side(
            log_frames(logs[0], meshes=task.meshes),
            log_frames(logs[1], meshes=task.meshes),
            labels=labels,
        )
    else:
        frames = log_frames(logs[0], meshes=task.meshes)
    return {"frames": write_video(frames, task.out), "path": str(task.out)}


def case_config(task: Task) -> Any:
    """An experiment task's config: its overrides over the experiment's defaults, on the
    task's setup where it has one (:func:`quadarm.reproduce_config.with_setup`)."""
    from quadarm.experiments.registry import make_config

    overrides = dict(task.overrides)
    config = make_config(task.name, overrides)
    if task.setup is None:
        return config
    from quadarm.reproduce_config import with_setup

    return with_setup(config, task.setup, overrides)


def existing_campaign(out: Path) -> bool:
    """Whether ``out`` holds a finished stress campaign (``stress/stress.json``)."""
    return (out / STRESS_DIR / "stress.json").is_file()


def run_stress(config: ReproduceConfig, show: bool) -> StressRun:
    """Run the stress campaign into ``stress/`` (quick with ``quick``, ``workers`` processes);
    a campaign that raises is returned with its error (its goals then count as not met)."""
    from quadarm.report.stress_section import load_stress
    from quadarm.stress import campaign

    folder = config.out / STRESS_DIR
    folder.mkdir(exist_ok=True)
    try:
        campaign.run_campaign(folder, quick=config.quick, workers=config.workers, show=show)
    except Exception as exc:  # reported in the report and the exit code, as a failed case is
        return load_stress(folder, ran_here=True, error=f"{type(exc).__name__}: {exc}")
    return load_stress(folder, ran_here=True)


def submission_order(tasks: list[Task]) -> list[Task]:
    """The order the tasks go to the workers: the workspace comparison first (one long task
    that, last in the plan, ran alone while the other workers idled: 12 s of a quick
    reproduction's 95), then the plan's order (the walks, the longest runs, lead it). The
    report keeps the plan's order."""
    return sorted(tasks, key=lambda t: t.kind != "workspace")  # stable


def _pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))


def _run_all(
    tasks: list[Task], workers: int, label: str, show: bool, clock: dict[str, float] | None = None
) -> dict[str, Any]:
    """Run ``tasks`` on ``workers`` processes; ``clock`` gets ``startup_s`` (starting the pool
    and its first worker) and ``wall_s`` (first submission to last result)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    results: dict[str, Any] = {}
    t_start = time.perf_counter()
    with Progress(
        TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(), disable=not show,
    ) as progress, _pool(workers) as pool:  # fmt: skip
        bar = progress.add_task(label, total=len(tasks))
        t_submit = time.perf_counter()
        futures: dict[Future[dict[str, Any]], Task] = {pool.submit(run_task, t): t for t in tasks}
        for fut in as_completed(futures):
            t = futures[fut]
            try:
                results[t.key] = fut.result()
            except NotApplicable as exc:  # the robot cannot do it: listed, not a failure
                results[t.key] = {NOT_APPLICABLE_KEY: str(exc)}
            except Exception as exc:  # a failed experiment is reported, the others go on
                results[t.key] = {"error": f"{type(exc).__name__}: {exc}"}
            progress.update(bar, advance=1, description=f"{label} (done: {t.key})")
            if not show:
                print(f"  done: {t.key}", file=sys.stderr, flush=True)
        t_end = time.perf_counter()
    if clock is not None:
        clock["startup_s"] = t_submit - t_start
        clock["wall_s"] = t_end - t_submit
    return results


def throughput(results: dict[str, Any], workers: int, clock: dict[str, float]) -> Throughput:
    """The experiments' throughput (videos, stress campaign apart): runs per minute and how busy
    the workers were, from the runs' own wall times (:mod:`quadarm.throughput`)."""
    from quadarm.throughput import Throughput

    return Throughput.from_runs(
        results.values(), workers, clock.get("wall_s", float("nan")), clock.get("startup_s", 0.0)
    )


def reproduce(config: ReproduceConfig, show_progress: bool | None = None) -> dict[str, Any]:
    """Run everything and write the report; returns the whole run's metrics."""
    from quadarm.report.build import write_report
    from quadarm.report.stress_section import load_stress

    show = sys.stderr.isatty() if show_progress is None else show_progress
    out = config.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    existing = existing_campaign(out)  # before anything is written: a campaign run earlier
    tasks = plan(config)
    clock: dict[str, float] = {}
    results = _run_all(submission_order(tasks), config.workers, "experiments", show, clock)
    rate = throughput(results, config.workers, clock)
    print(f"experiments: {rate.line()}", file=sys.stderr, flush=True)
    videos: dict[str, Any] = {}
    if config.video:
        (out / "videos").mkdir(exist_ok=True)
        videos = _run_all(video_plan(config, tasks), config.workers, "videos", show)
    stress = None
    if existing:
        stress = load_stress(out / STRESS_DIR, ran_here=False)
    elif config.stress:
        stress = run_stress(config, show)
    wall = time.perf_counter() - t0
    summary = write_report(config, tasks, results, videos, wall, stress, rate)
    return summary
