"""``quadarm sweep EXPERIMENT --param NAME=V1,V2,... …``: a parameter sweep on Dask."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import tyro

from quadarm.errors import ConfigError


@dataclass(frozen=True)
class SweepCmd:
    """Run every combination of the --param values of an experiment, each as an independent
    simulation on a Dask cluster (local worker processes on 127.0.0.1 unless --scheduler);
    writes sweep.csv, sweep.parquet, sweep.json and a plot."""

    experiment: Annotated[tyro.conf.Positional[str], tyro.conf.arg(metavar="EXPERIMENT")]
    """experiment to sweep (static-arm, …)"""
    param: Annotated[
        tuple[str, ...], tyro.conf.UseAppendAction, tyro.conf.arg(metavar="NAME=V1,V2,...")
    ] = ()
    """a parameter and its values (the experiment's flags without the dashes, e.g.
    freq_hz=0.5,0.6 or robot=hyq-hyarm,b1-z1); every combination of all runs"""
    workers: int = 2
    """worker processes of the local cluster (one thread each; 1 … 64)"""
    scheduler: str | None = None
    """address of an existing Dask scheduler (e.g. tcp://HOST:8786) instead of a local
    cluster; its workers need quadarm and a file system shared with --out. A scheduler runs
    the code its clients send on its workers: give only one you started yourself"""
    dashboard: bool = False
    """serve the local cluster's Dask dashboard on 127.0.0.1:8787 (default: no dashboard)"""
    out: Path | None = None
    """output folder (default runs/sweep-<experiment>-<UTC time>)"""
    overwrite: bool = False
    """clear a non-empty --out first (without it such a folder is refused)"""
    plot: str | None = None
    """METRIC:PARAM to plot (default: the experiment's main metric vs the first --param)"""
    config: Annotated[Path | None, tyro.conf.arg(metavar="FILE")] = None
    """a run's config.toml: every combination's base (the --param values set over it)"""

    def run(self) -> int:
        from quadarm.commands.experiment import read_base
        from quadarm.experiments.registry import get_experiment
        from quadarm.sweep import main_metric, parse_params, plot_metric, run_sweep

        params = parse_params(self.param)
        plot = self._plot_spec(params)
        get_experiment(self.experiment)  # an unknown name before the file is read
        base = read_base(self.experiment, self.config)
        table = run_sweep(
            self.experiment,
            params,
            self.out,
            workers=self.workers,
            scheduler=self.scheduler,
            overwrite=self.overwrite,
            dashboard=self.dashboard,
            base=base,
        )
        plot_error = None
        if plot is None and params:
            metric = main_metric(self.experiment, table)
            plot = (metric, next(iter(params))) if metric else None
        if plot is not None:
            metric, param = plot
            try:
                table.files["plot"] = plot_metric(
                    table, metric, param, table.out_dir / f"sweep_{metric}_vs_{param}.png"
                )
            except ConfigError as exc:
                plot_error = str(exc)
        _print_table(table, plot[0] if plot else None)
        where = table.scheduler_address or "?"
        print(
            f"{len(table.rows)} runs ({table.n_errors} failed) in {table.wall_time_s:.1f} s "
            f"on {len(table.worker_addresses)} workers at {where}"
        )
        if table.throughput is not None:
            print(f"throughput: {table.throughput.line()}")
        print(f"results in {table.out_dir}/ (one folder per run)")
        for label, path in table.files.items():
            print(f"  {label:8s} {path}")
        if plot_error is not None:
            import sys

            print(f"quadarm: error: --plot: {plot_error}", file=sys.stderr)
            return 2
        return 1 if table.n_errors else 0

    def _plot_spec(self, params: dict[str, list[str]]) -> tuple[str, str] | None:
        if self.plot is None:
            return None
        metric, sep, param = self.plot.partition(":")
        metric, param = metric.strip(), param.strip()
        if not sep or not metric or not param:
            raise ConfigError(f"--plot {self.plot!r}: expected METRIC:PARAM")
        if param not in params:
            valid = ", ".join(params) or "(none: give a --param)"
            raise ConfigError(f"--plot {self.plot!r}: {param!r} is not a --param; valid: {valid}")
        return metric, param


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else str(value)
    return str(value)


#: Metric columns printed (the plotted metric first); every metric is in sweep.csv.
MAX_METRIC_COLUMNS = 6


def _print_table(table: Any, metric: str | None) -> None:
    """One row per run: the parameters and metrics that vary (and the plotted metric); the
    parameters with one value go into the caption."""
    from rich.console import Console
    from rich.table import Table

    from quadarm.sweep import WALL_CLOCK_FIELDS

    def varies(name: str) -> bool:
        return len({_fmt(v) for v in table.column(name)}) > 1

    swept = [p for p in table.param_names if varies(p)]
    fixed = [p for p in table.param_names if p not in swept]
    shown = [m for m in table.metric_names if m not in WALL_CLOCK_FIELDS]
    varying = [m for m in shown if m != metric and varies(m)]
    first = [metric] if metric is not None and metric in shown else []
    cols: list[str] = [*swept, *first, *varying[: MAX_METRIC_COLUMNS - 1]]
    caption = ", ".join(f"{p}={_fmt(table.rows[0][p])}" for p in fixed) if table.rows else ""
    out = Table(title=f"sweep {table.experiment}", caption=caption or None)
    out.add_column("#", justify="right")
    for c in cols:
        out.add_column(c, justify="right", overflow="fold")
    if table.n_errors:
        out.add_column("error", overflow="fold")
    for i, row in enumerate(table.rows):
        cells = [str(i), *(_fmt(row.get(c)) for c in cols)]
        if table.n_errors:
            cells.append(_fmt(row.get("error")))
        out.add_row(*cells)
    if len(varying) >= MAX_METRIC_COLUMNS:
        out.caption = (out.caption + "; " if out.caption else "") + "all metrics: sweep.csv"
    # not a terminal (a log, a pipe): wide enough that numbers are not folded
    Console(width=None if sys.stdout.isatty() else 200).print(out)
