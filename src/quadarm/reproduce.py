"""``quadarm reproduce``: every experiment of the paper, one report.

A (Table II's six cases), B (TDE and PD), C (5 kg payload), D (crawl with the arm moving,
without and with a 5 kg payload) and the workspace comparison run as independent simulations in
worker processes (two by default, one per core here), then the report is assembled:
``report.html`` (self-contained, figures embedded), ``report.md``, ``metrics.json`` for the
whole run, ``figures/`` (PNG and SVG) and each experiment's own folder; with ``video``, MP4s of
experiment A (with and without optimization side by side) and D in ``videos/``.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quadarm.errors import check_range

FREQS = (0.5, 0.6, 0.7)


@dataclass(frozen=True)
class ReproduceConfig:
    """What ``quadarm reproduce`` runs.

    Attributes:
        out: output folder.
        quick: shortened durations (what CI runs; goals that need the full length may then
            show "not met", and the report says the run was shortened).
        video: render the MP4s.
        workers: worker processes.
    """

    out: Path
    quick: bool = False
    video: bool = True
    workers: int = 2

    def __post_init__(self) -> None:
        check_range("workers (--workers)", self.workers, 1, 64)


@dataclass(frozen=True)
class Task:
    key: str
    kind: str  # "experiment" | "workspace" | "video-a" | "video-d"
    name: str
    overrides: tuple[tuple[str, Any], ...]
    out: Path


def plan(config: ReproduceConfig) -> list[Task]:
    """The simulations of a reproduction, longest first (they share the workers better)."""
    q = config.quick
    out = config.out
    tasks = [
        Task("D", "experiment", "walk",
             (("duration_s", 10.0 if q else 60.0), ("arm_motion", "sine")), out / "D-walk"),
        Task("D-payload", "experiment", "walk",
             (("duration_s", 12.0 if q else 60.0), ("arm_motion", "sine"), ("payload_kg", 5.0),
              ("attach_time_s", 4.0 if q else 5.0)), out / "D-walk-payload"),
    ]  # fmt: skip
    for f in FREQS:
        for opt in (True, False):
            tasks.append(
                Task(f"A-{f:.1f}-{'with' if opt else 'without'}", "experiment", "static-arm",
                     (("freq_hz", f), ("optimization", opt), ("duration_s", 5.5 if q else 12.0)),
                     out / "A-table2" / f"{f:.1f}hz-{'with' if opt else 'without'}")
            )  # fmt: skip
    tasks += [
        Task("B-tde", "experiment", "arm-tracking",
             (("controller", "tde"), ("duration_s", 5.0 if q else 12.0)), out / "B-tracking-tde"),
        Task("B-pd", "experiment", "arm-tracking",
             (("controller", "pd"), ("duration_s", 5.0 if q else 12.0)), out / "B-tracking-pd"),
        Task("C", "experiment", "payload",
             (("mass_kg", 5.0), ("attach_time_s", 2.0 if q else 3.75),
              ("duration_s", 5.5 if q else 10.0)), out / "C-payload"),
        Task("workspace", "workspace", "workspace", (("samples", 2**16 if q else 2**21),),
             out / "workspace"),
    ]  # fmt: skip
    return tasks


def run_task(task: Task) -> dict[str, Any]:
    """Run one task (in a worker process); returns its metrics."""
    overrides = dict(task.overrides)
    if task.kind == "experiment":
        from quadarm.experiments.registry import run_experiment

        return run_experiment(task.name, overrides, task.out, progress=False)
    if task.kind == "workspace":
        from quadarm.analysis.workspace import WorkspaceConfig, run_workspace

        task.out.mkdir(parents=True, exist_ok=True)
        return run_workspace(WorkspaceConfig(out=task.out, **overrides))
    from quadarm.viz.render import log_frames, side_by_side, write_video

    if task.kind == "video-a":
        a, b = (Path(p) for p in overrides["logs"])
        frames = side_by_side(
            log_frames(a), log_frames(b), labels=("with GRF optimization", "without")
        )
        return {"frames": write_video(frames, task.out), "path": str(task.out)}
    n = write_video(log_frames(Path(overrides["log"])), task.out)
    return {"frames": n, "path": str(task.out)}


def _pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))


def _run_all(tasks: list[Task], workers: int, label: str, show: bool) -> dict[str, Any]:
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    results: dict[str, Any] = {}
    with Progress(
        TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(), disable=not show,
    ) as progress, _pool(workers) as pool:  # fmt: skip
        bar = progress.add_task(label, total=len(tasks))
        futures: dict[Future[dict[str, Any]], Task] = {pool.submit(run_task, t): t for t in tasks}
        for fut in as_completed(futures):
            t = futures[fut]
            try:
                results[t.key] = fut.result()
            except Exception as exc:  # a failed experiment is reported, the others go on
                results[t.key] = {"error": f"{type(exc).__name__}: {exc}"}
            progress.update(bar, advance=1, description=f"{label} (done: {t.key})")
            if not show:
                print(f"  done: {t.key}", file=sys.stderr, flush=True)
    return results


def reproduce(config: ReproduceConfig, show_progress: bool | None = None) -> dict[str, Any]:
    """Run everything and write the report; returns the whole run's metrics."""
    from quadarm.report.build import write_report

    show = sys.stderr.isatty() if show_progress is None else show_progress
    out = config.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tasks = plan(config)
    results = _run_all(tasks, config.workers, "experiments", show)
    videos: dict[str, Any] = {}
    if config.video:
        vdir = out / "videos"
        vdir.mkdir(exist_ok=True)
        a_logs = [str(out / "A-table2" / f"0.7hz-{w}" / "log.h5") for w in ("with", "without")]
        d_log = str(out / "D-walk" / "log.h5")
        vtasks = [
            Task("video-A", "video-a", "A", (("logs", tuple(a_logs)),), vdir / "A_static_arm.mp4"),
            Task("video-D", "video-d", "D", (("log", d_log),), vdir / "D_walk.mp4"),
        ]
        videos = _run_all(vtasks, config.workers, "videos", show)
    wall = time.perf_counter() - t0
    summary = write_report(config, tasks, results, videos, wall)
    return summary
