"""``quadarm stress``: every figure of :data:`~quadarm.stress.figures.FIGURES`, its parts in a
process pool (as ``reproduce`` runs its cases), then ``stress.json``, a figure per search and
``stress.md`` (:mod:`quadarm.stress.report`)."""

from __future__ import annotations

import json
import multiprocessing
import sys
import time
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path
from typing import Any

from quadarm.stress.figures import BY_NAME, FIGURES, Figure, parts, run_part
from quadarm.stress.probes import Conditions


def _cost(figure: Figure, quick: bool) -> float:
    """A rough cost of one part [simulated s], to start the longest first."""
    s = figure.quick if quick else figure.full
    if figure.kind != "bisect":
        return s.duration_s
    import math

    return s.duration_s * (2 + math.ceil(math.log2(abs(s.failing - s.passing) / s.resolution)))


def run_campaign(
    out: Path,
    quick: bool = False,
    workers: int = 2,
    conditions: Conditions | None = None,
    show: bool | None = None,
    only: tuple[str, ...] = (),
) -> dict[str, Any]:
    """Run the campaign into ``out`` (existing, empty); returns ``stress.json``'s content.
    ``only``: these figures alone (default: all)."""
    c = conditions if conditions is not None else Conditions()
    show = sys.stderr.isatty() if show is None else show
    figures = [f for f in FIGURES if not only or f.name in only]
    tasks = [(f.name, p) for f in figures for p in parts(f, c, quick)]
    tasks.sort(key=lambda t: -_cost(BY_NAME[t[0]], quick))
    t0 = time.perf_counter()
    results: dict[str, list[dict[str, Any]]] = {f.name: [] for f in figures}
    errors: dict[str, str] = {}
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    context = multiprocessing.get_context("spawn")
    with Progress(
        TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(), disable=not show,
    ) as progress, ProcessPoolExecutor(workers, mp_context=context) as pool:  # fmt: skip
        bar = progress.add_task("stress", total=len(tasks))
        futures: dict[Future[dict[str, Any]], tuple[str, str]] = {
            pool.submit(run_part, name, part, quick, c): (name, part) for name, part in tasks
        }
        for fut in as_completed(futures):
            name, part = futures[fut]
            key = f"{name}[{part}]" if part else name
            try:
                results[name].append(fut.result())
            except Exception as exc:  # a failed part is reported, the others go on
                errors[key] = f"{type(exc).__name__}: {exc}"
            progress.update(bar, advance=1, description=f"stress (done: {key})")
            if not show:
                print(f"  done: {key}", file=sys.stderr, flush=True)
    return write_campaign(out, results, errors, quick, c, time.perf_counter() - t0, workers)


def write_campaign(
    out: Path,
    results: dict[str, list[dict[str, Any]]],
    errors: dict[str, str],
    quick: bool,
    c: Conditions,
    wall_time_s: float,
    workers: int,
) -> dict[str, Any]:
    """The campaign's files from its parts' results: ``stress.json`` (:func:`summarise`, the
    failed parts under ``errors``, the wall time and the workers), the figures and
    ``stress.md``; returns ``stress.json``'s content."""
    from quadarm.stress.report import write_outputs

    summary = summarise(results, quick, c, errors)
    summary["errors"] = errors
    summary["wall_time_s"] = round(wall_time_s, 1)
    summary["workers"] = workers
    write_outputs(out, summary)
    (out / "stress.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    return summary


def summarise(
    results: dict[str, list[dict[str, Any]]],
    quick: bool,
    c: Conditions,
    errors: dict[str, str] | None = None,
) -> dict[str, Any]:
    """The figures' values (the names of the issue at the top level) and each one's searches,
    trials, resolution, conditions and goal. A figure one of whose parts failed (``errors``,
    keyed ``name[part]`` or ``name``) has no value and its goal is not met: the remaining parts
    alone would overstate it (the weakest part may be the one that did not run)."""
    out: dict[str, Any] = {"quick": quick, "conditions": asdict(c)}
    details: dict[str, Any] = {}
    failed: dict[str, list[str]] = {}
    for key in errors or {}:
        name, _, part = key.partition("[")
        failed.setdefault(name, []).append(part.rstrip("]"))
    for name, found in results.items():
        figure = BY_NAME[name]
        s = figure.quick if quick else figure.full
        found = sorted(found, key=lambda r: _part_order(r["part"]))
        value: Any
        if figure.kind == "bisect":
            values = [r["bisection"]["value"] for r in found]
            value = None if not values or any(v is None for v in values) else min(values)
            # the figure is the weakest part's: bounded when that part found a failure
            weakest = [r for r in found if r["bisection"]["value"] == value]
            bounded = all(r["bisection"]["bounded"] for r in weakest)
        elif figure.kind == "sweep":
            value = [r["part"] for r in found if r["trial"]["passed"]]
            bounded = True
        else:
            trial = found[0]["trial"] if found else None
            value = None if trial is None or not trial["passed"] else trial["value"]
            bounded = True
        if name in failed:
            value = None
        out[name] = value
        goal = None
        if figure.goal is not None:
            op, threshold = figure.goal
            met = value is not None and (value >= threshold if op == ">=" else value <= threshold)
            goal = {"op": op, "threshold": threshold, "met": met}
        details[name] = {
            "unit": figure.unit,
            "what": figure.what,
            "kind": figure.kind,
            "resolution": s.resolution if figure.kind == "bisect" else None,
            "range": [s.passing, s.failing] if figure.kind == "bisect" else None,
            "probe_duration_s": s.duration_s,
            "bounded": bounded,
            "goal": goal,
            "parts": found,
            "failed_parts": failed.get(name, []),
        }
    out["details"] = details
    return out


def _part_order(part: str) -> tuple[int, str]:
    return (int(part), "") if part.isdigit() else (0, part)


__all__ = ["run_campaign", "summarise", "write_campaign"]
