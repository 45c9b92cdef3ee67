"""Parameter sweeps: every combination of some config values, each run as an independent
simulation on a Dask distributed cluster, collected into one table.

``quadarm sweep static-arm --param freq_hz=0.5,0.6,0.7 --param optimization=true,false`` runs
the six combinations on a local cluster (worker processes bound to 127.0.0.1 only) or, with
``--scheduler ADDRESS``, on an existing cluster, and writes into the sweep's folder:

* ``<run-id>/`` per run: what the experiment writes (config.toml, log.h5, metrics.json …);
* ``sweep.csv``, ``sweep.parquet`` (when pyarrow is installed) and ``sweep.json``: one row per
  run, its parameters (typed), an ``error`` column (empty unless the run raised) and its
  scalar metrics;
* optionally a plot of one metric against one parameter (:func:`plot_metric`).

Each run is seeded by its own config, so a sweep gives the same metrics as running the same
configs one by one with :func:`quadarm.experiments.registry.run_experiment`, except for the
wall-clock fields in :data:`WALL_CLOCK_FIELDS` (and ``out_dir``), which always differ.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
import re
import time
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError, UnknownNameError

#: Metrics that depend on the machine and the moment, not on the config: left out when a sweep
#: is compared with single runs.
WALL_CLOCK_FIELDS: tuple[str, ...] = ("wall_time_s", "realtime_factor", "out_dir")

#: The metric plotted by default, per experiment (else the first float metric that varies).
MAIN_METRICS: dict[str, str] = {}  # extra defaults; the registry's main_metric comes first

#: Columns every sweep table starts with (then the parameters, then the metrics).
LEAD_COLUMNS: tuple[str, ...] = ("run_id",)

_SCALARS = (bool, int, float, str)


# --------------------------------------------------------------------------- parameters


def parse_params(items: Sequence[str]) -> dict[str, list[str]]:
    """``["freq_hz=0.5,0.6", "optimization=true,false"]`` → ``{"freq_hz": ["0.5", "0.6"], …}``.

    Raises :class:`ConfigError` (one line, naming the item) for an item without ``=``, an empty
    name or value, a name given twice, or a value listed twice for the same name.
    """
    params: dict[str, list[str]] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--param {item!r} has no '='; expected NAME=V1,V2,...")
        name, _, raw = item.partition("=")
        name = name.strip()
        if not name:
            raise ConfigError(f"--param {item!r} has no name; expected NAME=V1,V2,...")
        if name in params:
            raise ConfigError(f"--param {name} is given twice; list all its values once: {name}=…")
        values = [v.strip() for v in raw.split(",")]
        if not raw.strip() or any(not v for v in values):
            raise ConfigError(f"--param {item!r} has an empty value; expected {name}=V1,V2,...")
        seen: set[str] = set()
        for v in values:
            if v in seen:
                raise ConfigError(f"--param {name} lists the value {v!r} twice")
            seen.add(v)
        params[name] = values
    return params


def expand(params: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """The Cartesian product of ``params``, in a fixed order: the first parameter varies slowest,
    values in the order given. No parameters → one combination, the defaults (``[{}]``)."""
    names = list(params)
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*params.values())]


def _sweepable_fields(config_cls: type) -> dict[str, dataclasses.Field[Any]]:
    """Config fields with a scalar default (what a ``--param`` can set)."""
    out = {}
    for f in dataclasses.fields(config_cls):
        if not f.init:
            continue
        if f.default is not dataclasses.MISSING:
            default: Any = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = ""  # required field: assume scalar; the dataclass checks it
        if isinstance(default, _SCALARS):
            out[f.name] = f
    return out


def validate(experiment: str, combos: Sequence[Mapping[str, Any]]) -> list[Any]:
    """Build every combination's config (see ``registry.make_config``), so that a bad name or
    value fails before anything runs. Returns the configs, in order."""
    from quadarm.experiments.registry import get_experiment, make_config

    config_cls, _ = get_experiment(experiment).load()
    names = {k for combo in combos for k in combo}
    fields = _sweepable_fields(config_cls)
    for name in sorted(names):
        if name not in fields:
            raise UnknownNameError(
                f"unknown parameter {name!r} for {experiment}; valid: {', '.join(fields)}"
            )
    configs = []
    for combo in combos:
        try:
            configs.append(make_config(experiment, dict(combo)))
        except UnknownNameError:
            raise
        except ConfigError as exc:
            where = ", ".join(f"{k}={v}" for k, v in combo.items())
            raise ConfigError(f"{exc} (sweep combination {where})") from exc
    return configs


def run_id(index: int, combo: Mapping[str, Any]) -> str:
    """A folder name for a combination: ``003-freq_hz=0.5-optimization=true``."""
    parts = [f"{index:03d}"] + [f"{k}={v}" for k, v in combo.items()]
    name = re.sub(r"[^A-Za-z0-9._=+-]+", "_", "-".join(parts))
    return name[:120]


def run_ids(params: Mapping[str, Sequence[Any]]) -> list[str]:
    """The run ids of :func:`expand(params) <expand>`, naming only the parameters that vary."""
    varying = [k for k, v in params.items() if len(v) > 1]
    return [run_id(i, {k: c[k] for k in varying}) for i, c in enumerate(expand(params))]


def comparable(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """``metrics`` without the wall-clock fields (:data:`WALL_CLOCK_FIELDS`)."""
    return {k: v for k, v in metrics.items() if k not in WALL_CLOCK_FIELDS}


def _scalar(value: Any) -> Any:
    """A JSON-able scalar, or ``None`` for anything else (arrays, dicts, lists)."""
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:
        value = value.item()  # numpy scalar
    if value is None or isinstance(value, _SCALARS):
        return value
    if isinstance(value, Path):
        return str(value)
    return None


def scalar_metrics(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """The JSON-able scalar entries of ``metrics`` (numpy scalars converted, the rest left out)."""
    out = {}
    for k, v in metrics.items():
        s = _scalar(v)
        if s is not None or v is None:
            out[str(k)] = s
    return out


# --------------------------------------------------------------------------- the task


def run_one(experiment: str, overrides: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """One sweep task (runs on a worker): the experiment's scalar metrics, or ``{"error": …}``.

    Errors are caught here so that their message, not an exception that might not unpickle,
    comes back; the sweep goes on with the other runs.
    """
    from quadarm.experiments.registry import run_experiment

    try:
        metrics = run_experiment(experiment, overrides, Path(out_dir), progress=False)
    except Exception as exc:
        return {"error": _error_text(exc)}
    return scalar_metrics(metrics)


def _error_text(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


# --------------------------------------------------------------------------- the table


@dataclass
class SweepTable:
    """The results of a sweep: one row (a dict) per run, in :func:`expand` order."""

    experiment: str
    params: dict[str, list[Any]]  # swept names → values as given
    columns: list[str]
    rows: list[dict[str, Any]]
    out_dir: Path
    scheduler_address: str = ""
    worker_addresses: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    files: dict[str, Path] = field(default_factory=dict)

    @property
    def param_names(self) -> list[str]:
        return list(self.params)

    @property
    def metric_names(self) -> list[str]:
        skip = {*LEAD_COLUMNS, *self.params, "error"}
        return [c for c in self.columns if c not in skip]

    @property
    def n_errors(self) -> int:
        return sum(1 for r in self.rows if r.get("error"))

    def column(self, name: str) -> list[Any]:
        if name not in self.columns:
            raise UnknownNameError(f"no column {name!r}; valid: {', '.join(self.columns)}")
        return [r.get(name) for r in self.rows]

    def metrics(self, index: int) -> dict[str, Any]:
        """Row ``index`` without ``run_id`` and ``error``: its parameters and scalar metrics."""
        row = self.rows[index]
        return {k: row.get(k) for k in self.columns if k not in (*LEAD_COLUMNS, "error")}


def main_metric(experiment: str, table: SweepTable | None = None) -> str | None:
    """The metric to plot by default: the registry entry's ``main_metric`` if it has one, else
    :data:`MAIN_METRICS`, else (given a table) the first float metric that varies."""
    from quadarm.experiments.registry import get_experiment

    named = getattr(get_experiment(experiment), "main_metric", None) or MAIN_METRICS.get(experiment)
    if named or table is None:
        return named
    for name in table.metric_names:
        if name in WALL_CLOCK_FIELDS:
            continue
        values = [v for v in table.column(name) if isinstance(v, float) and math.isfinite(v)]
        if values and len(set(values)) > 1:
            return name
    return None


def _build_table(
    experiment: str,
    params: Mapping[str, Sequence[Any]],
    configs: list[Any],
    results: list[dict[str, Any]],
    out_dir: Path,
) -> SweepTable:
    metric_cols: list[str] = []
    for res in results:
        for k in res:
            if k != "error" and k not in metric_cols and k not in params and k not in LEAD_COLUMNS:
                metric_cols.append(k)
    columns = [*LEAD_COLUMNS, *params, "error", *metric_cols]
    rows = []
    ids = run_ids(params)
    for rid, config, res in zip(ids, configs, results, strict=True):
        row: dict[str, Any] = {"run_id": rid}
        for name in params:
            row[name] = _scalar(getattr(config, name))  # typed: 0.5, True …
        row["error"] = res.get("error") or ""
        for k in metric_cols:
            row[k] = res.get(k)
        rows.append(row)
    return SweepTable(experiment, {k: list(v) for k, v in params.items()}, columns, rows, out_dir)


def write_table(table: SweepTable) -> dict[str, Path]:
    """Write ``sweep.csv``, ``sweep.parquet`` (if pyarrow is installed) and ``sweep.json``."""
    from quadarm.io.results import write_metrics

    out = table.out_dir
    files: dict[str, Path] = {}
    csv_path = out / "sweep.csv"
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=table.columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(
            {c: ("" if r.get(c) is None else r.get(c)) for c in table.columns} for r in table.rows
        )
    files["csv"] = csv_path
    parquet = _write_parquet(table, out / "sweep.parquet")
    if parquet is not None:
        files["parquet"] = parquet
    json_path = out / "sweep.json"
    write_metrics(
        json_path,
        {
            "experiment": table.experiment,
            "params": table.params,
            "n_runs": len(table.rows),
            "n_errors": table.n_errors,
            "scheduler_address": table.scheduler_address,
            "workers": table.worker_addresses,
            "wall_time_s": table.wall_time_s,
            "columns": table.columns,
            "rows": table.rows,
        },
    )
    files["json"] = json_path
    return files


def _write_parquet(table: SweepTable, path: Path) -> Path | None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        print("note: pyarrow is not installed; sweep.parquet not written (CSV and JSON are)")
        return None
    arrays = {}
    for c in table.columns:
        values = [r.get(c) for r in table.rows]
        try:
            arrays[c] = pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types: keep them as text
            arrays[c] = pa.array([None if v is None else str(v) for v in values])
    pq.write_table(pa.table(arrays), path)
    return path


# --------------------------------------------------------------------------- the sweep


def run_sweep(
    experiment: str,
    params: Mapping[str, Sequence[Any]],
    out: Path | None = None,
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = True,
) -> SweepTable:
    """Run every combination of ``params`` (see :func:`expand`) of ``experiment`` on Dask.

    Args:
        experiment: a name in ``registry.EXPERIMENTS``.
        params: parameter name → values (strings are converted to the config field's type).
        out: the sweep's folder (default ``runs/sweep-<experiment>-<UTC time>``); run ``i``
            writes into ``out/<run_id(i, combo)>``.
        workers: worker processes of the local cluster (one thread each); ignored with
            ``scheduler``.
        scheduler: address of an existing Dask scheduler (``tcp://host:8786``) to use instead
            of a local cluster. Its workers need quadarm installed and ``out`` on a file system
            they share with this machine.
        progress: show a progress bar as runs complete.

    Every config is validated before a cluster starts (:class:`ConfigError` for a bad name or
    value). A run that raises gets its message in the ``error`` column; the others go on.

    The local cluster's workers are spawned processes: a script that calls this needs the
    ``if __name__ == "__main__":`` guard (the ``quadarm`` command has it).
    """
    from quadarm.io.results import run_dir

    combos = expand(params)
    configs = validate(experiment, combos)
    if scheduler is None and workers < 1:
        raise ConfigError(f"--workers {workers} must be at least 1")
    out_dir = run_dir(f"sweep-{experiment}", out).resolve()
    ids = run_ids(params)

    t0 = time.perf_counter()
    with _client(workers, scheduler) as client:
        info = client.scheduler_info()
        address = str(info.get("address", client.scheduler.address))
        worker_addresses = sorted(info.get("workers", {}))
        token = uuid.uuid4().hex[:8]  # task keys unique even on a shared scheduler
        futures = [
            client.submit(run_one, experiment, dict(c), str(out_dir / rid), key=f"{rid}-{token}")
            for c, rid in zip(combos, ids, strict=True)
        ]
        results = _gather(futures, ids, progress, experiment)
    table = _build_table(experiment, params, configs, results, out_dir)
    table.scheduler_address = address
    table.worker_addresses = worker_addresses
    table.wall_time_s = time.perf_counter() - t0
    table.files = write_table(table)
    return table


class _client:
    """A Dask client on a new local cluster (closed on exit) or on an existing scheduler."""

    def __init__(self, workers: int, scheduler: str | None) -> None:
        self.workers = workers
        self.scheduler = scheduler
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
                dashboard_address=None,
                worker_dashboard_address=None,
            )
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(self.scheduler, timeout=10)
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError(
                    f"--scheduler {self.scheduler!r}: cannot connect ({_error_text(exc)})"
                ) from exc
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


# --------------------------------------------------------------------------- the plot


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def plot_metric(
    table: SweepTable, metric: str, param: str, out_png: Path, title: str | None = None
) -> Path:
    """Plot ``metric`` against ``param``: one line per combination of the other parameters.

    Failed runs and non-finite values are left out; runs whose metrics say ``fell`` get a cross.
    A numeric parameter is a numeric x axis; a boolean or text one is categorical (in the order
    the sweep gave its values).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if param not in table.params:
        raise UnknownNameError(
            f"cannot plot against {param!r}: not a swept parameter; valid: "
            f"{', '.join(table.params) or '(none)'}"
        )
    numeric = [m for m in table.metric_names if any(_is_number(r.get(m)) for r in table.rows)]
    if metric not in numeric:
        raise UnknownNameError(
            f"cannot plot {metric!r}: not a numeric metric of this sweep; valid: "
            f"{', '.join(numeric) or '(none)'}"
        )
    others = [p for p in table.params if p != param and len(table.params[p]) > 1]
    fixed = [p for p in table.params if p != param and p not in others]
    xs_all = [r[param] for r in table.rows]
    categorical = not all(_is_number(x) for x in xs_all)
    order: list[Any] = []
    for x in xs_all:
        if x not in order:
            order.append(x)

    lines: dict[tuple[Any, ...], list[tuple[Any, float, bool]]] = {}
    for r in table.rows:
        y: Any = r.get(metric)
        key = tuple(r[p] for p in others)
        lines.setdefault(key, [])
        if r.get("error") or not _is_number(y) or not math.isfinite(float(y)):
            continue
        lines[key].append((r[param], float(y), bool(r.get("fell", False))))

    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for key, pts in lines.items():
        if not pts:
            continue
        if categorical:
            pts = sorted(pts, key=lambda p: order.index(p[0]))
            x = [order.index(p[0]) for p in pts]
        else:
            pts = sorted(pts, key=lambda p: p[0])
            x = [p[0] for p in pts]
        label = ", ".join(f"{p}={v}" for p, v in zip(others, key, strict=True)) or None
        (line,) = ax.plot(x, [p[1] for p in pts], marker="o", label=label)
        fell = [(xi, p[1]) for xi, p in zip(x, pts, strict=True) if p[2]]
        if fell:  # runs that ended in a fall: their metric covers the run up to the fall
            fx, fy = [f[0] for f in fell], [f[1] for f in fell]
            ax.scatter(fx, fy, marker="x", s=90, color=line.get_color(), zorder=3)
    if any(p[2] for pts in lines.values() for p in pts):
        ax.scatter([], [], marker="x", color="k", label="fell (metric up to the fall)")
    if categorical:
        ax.set_xticks(range(len(order)), [str(v) for v in order])
    ax.set_xlabel(param)
    ax.set_ylabel(metric)
    if title is None:
        title = f"{table.experiment}: {metric} vs {param}"
        if fixed and table.rows:
            title += "\n" + ", ".join(f"{p}={table.rows[0][p]}" for p in fixed)
    ax.set_title(title, fontsize="medium")
    ax.grid(True, alpha=0.3)
    if others or any(p[2] for pts in lines.values() for p in pts):
        ax.legend(fontsize="small")
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=120)
    return out_png
