"""Running a sweep on Dask: every combination an independent simulation on a worker, the
results gathered in order as they complete, a failed run an ``error`` row instead of a stop.

The local cluster's scheduler, nannies and workers listen on 127.0.0.1 only, without a
dashboard unless asked; ``scheduler=`` uses an existing cluster instead (see
:mod:`quadarm.sweep.scheduler` for the checks and the trust model).
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError
from quadarm.sweep.parsing import expand, run_ids, validate
from quadarm.sweep.tables import SweepTable, build_table, scalar_metrics, write_table
from quadarm.throughput import Throughput

#: Most worker processes of a local cluster (``reproduce`` and ``stress`` take as many).
MAX_WORKERS = 64


def run_one(experiment: str, config: Any, out_dir: str) -> dict[str, Any]:
    """One sweep task (runs on a worker): the experiment's scalar metrics, or ``{"error": …}``.

    ``config`` is the run's config (validated before the sweep started), or a dict of
    overrides of the defaults. Errors are caught here so that their message, not an exception
    that might not unpickle, comes back; the sweep goes on with the other runs.
    """
    from quadarm.experiments.registry import get_experiment, run_experiment
    from quadarm.experiments.runner import run
    from quadarm.throughput import TASK_WALL_KEY

    t0 = time.perf_counter()
    try:
        if isinstance(config, dict):
            metrics = run_experiment(experiment, config, Path(out_dir), progress=False)
        else:
            metrics = run(get_experiment(experiment), config, Path(out_dir), progress=False)
    except Exception as exc:
        return {"error": _error_text(exc), TASK_WALL_KEY: time.perf_counter() - t0}
    return {**scalar_metrics(metrics), TASK_WALL_KEY: time.perf_counter() - t0}


def _error_text(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def run_sweep(
    experiment: str,
    params: Mapping[str, Sequence[Any]],
    out: Path | None = None,
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = True,
    overwrite: bool = False,
    dashboard: bool = False,
    base: Any = None,
) -> SweepTable:
    """Run every combination of ``params`` (see :func:`expand`) of ``experiment`` on Dask.

    Args:
        experiment: a name in ``registry.EXPERIMENTS``.
        params: parameter name → values (strings are converted to the config field's type).
        out: the sweep's folder (default ``runs/sweep-<experiment>-<UTC time>``); run ``i``
            writes into ``out/<run_id(i, combo)>``.
        workers: worker processes of the local cluster (one thread each, 1 … 64); ignored
            with ``scheduler``.
        scheduler: address of an existing Dask scheduler (``tcp://host:8786``) to use instead
            of a local cluster. Its workers need quadarm installed and ``out`` on a file system
            they share with this machine.
        progress: show a progress bar as runs complete.
        overwrite: clear a non-empty ``out`` first (without it such a folder is refused).
        dashboard: serve the local cluster's Dask dashboard on 127.0.0.1:8787 (default: none;
            the scheduler's small HTTP server then listens on a free loopback port).
        base: the config the combinations are applied to (one read with ``--config``); the
            experiment's defaults where ``None``.

    Every config is validated before a cluster starts (:class:`ConfigError` for a bad name or
    value). A run that raises gets its message in the ``error`` column; the others go on.

    The local cluster's workers are spawned processes: a script that calls this needs the
    ``if __name__ == "__main__":`` guard (the ``quadarm`` command has it).
    """
    from quadarm.io.results import run_dir

    combos = expand(params)
    configs = validate(experiment, combos, base)
    if scheduler is None and not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(f"--workers {workers!r} is out of range; valid: 1 … {MAX_WORKERS}")
    if scheduler is not None:
        from quadarm.sweep.scheduler import check_scheduler

        check_scheduler(scheduler)  # refused in ≤ 5 s, before a folder is made
    out_dir = run_dir(f"sweep-{experiment}", out, overwrite).resolve()
    ids = run_ids(params)

    t0 = time.perf_counter()
    with _client(workers, scheduler, dashboard) as client:
        info = client.scheduler_info()
        address = str(info.get("address", client.scheduler.address))
        worker_addresses = sorted(info.get("workers", {}))
        token = uuid.uuid4().hex[:8]  # task keys unique even on a shared scheduler
        t_submit = time.perf_counter()
        futures = [
            client.submit(run_one, experiment, c, str(out_dir / rid), key=f"{rid}-{token}")
            for c, rid in zip(configs, ids, strict=True)
        ]
        results = _gather(futures, ids, progress, experiment)
        t_done = time.perf_counter()
    table = build_table(experiment, params, configs, results, out_dir)
    table.scheduler_address = address
    table.worker_addresses = worker_addresses
    table.wall_time_s = time.perf_counter() - t0
    table.throughput = Throughput.from_runs(
        results, len(worker_addresses), wall_s=t_done - t_submit, startup_s=t_submit - t0
    )
    table.files = write_table(table)
    return table


class _client:
    """A Dask client on a new local cluster (closed on exit) or on an existing scheduler."""

    def __init__(self, workers: int, scheduler: str | None, dashboard: bool = False) -> None:
        self.workers = workers
        self.scheduler = scheduler
        self.dashboard = dashboard
        self.cluster: Any = None
        self.client: Any = None

    def __enter__(self) -> Any:
        from dask.distributed import Client, LocalCluster

        if self.scheduler is None:
            self.cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",  # scheduler, nannies and workers listen on loopback only
                # the scheduler's HTTP server on a free loopback port (dashboard_address=None
                # would still open 8787), the dashboard itself only when asked
                dashboard_address="127.0.0.1:8787" if self.dashboard else "127.0.0.1:0",
                scheduler_kwargs={"dashboard": self.dashboard},
                worker_dashboard_address=None,
            )
            self.client = Client(self.cluster)
        else:
            from quadarm.sweep.scheduler import connect

            self.client = connect(self.scheduler)
        return self.client

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _gather(
    futures: list[Any], ids: list[str], progress: bool, experiment: str
) -> list[dict[str, Any]]:
    """Results in submission order, collected as they complete; a failed future (a killed
    worker, a result that does not unpickle) becomes ``{"error": …}``."""
    from dask.distributed import as_completed

    index = {f.key: i for i, f in enumerate(futures)}
    results: list[dict[str, Any]] = [{} for _ in futures]
    bar = _Bar(len(futures), f"sweep {experiment}", progress)
    try:
        for fut in as_completed(futures):
            i = index[fut.key]
            try:
                res = fut.result()
            except Exception as exc:
                res = {"error": _error_text(exc)}
            results[i] = res
            bar.advance(ids[i], bool(res.get("error")))
    finally:
        bar.close()
    return results


class _Bar:
    """A rich progress bar over the runs, or nothing."""

    def __init__(self, total: int, label: str, show: bool) -> None:
        self._progress: Any = None
        self._failed = 0
        self._label = label
        if not show:
            return
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
        )
        self._progress.__enter__()
        self._task = self._progress.add_task(label, total=total)

    def advance(self, rid: str, failed: bool) -> None:
        if self._progress is None:
            return
        self._failed += failed
        note = f" ({self._failed} failed)" if self._failed else ""
        self._progress.update(self._task, advance=1, description=f"{self._label}{note}: {rid}")

    def close(self) -> None:
        if self._progress is not None:
            self._progress.__exit__(None, None, None)
            self._progress = None


__all__ = ["run_one", "run_sweep"]
