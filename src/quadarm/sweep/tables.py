"""The results of a sweep as one table: a row per run (its typed parameters, an ``error``
column, its scalar metrics), written as ``sweep.csv``, ``sweep.parquet`` and ``sweep.json``.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadarm.errors import UnknownNameError
from quadarm.sweep.parsing import SCALAR_TYPES, run_ids
from quadarm.throughput import Throughput

#: Metrics that depend on the machine and the moment, not on the config: left out when a sweep
#: is compared with single runs.
WALL_CLOCK_FIELDS: tuple[str, ...] = ("wall_time_s", "realtime_factor", "out_dir", "task_wall_s")

#: Columns every sweep table starts with (then the parameters, then the metrics).
LEAD_COLUMNS: tuple[str, ...] = ("run_id",)


def comparable(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """``metrics`` without the wall-clock fields (:data:`WALL_CLOCK_FIELDS`)."""
    return {k: v for k, v in metrics.items() if k not in WALL_CLOCK_FIELDS}


def _scalar(value: Any) -> Any:
    """A JSON-able scalar, or ``None`` for anything else (arrays, dicts, lists)."""
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:
        value = value.item()  # numpy scalar
    if value is None or isinstance(value, SCALAR_TYPES):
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
    throughput: Throughput | None = None  # quadarm.throughput; set by run_sweep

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


def parameter_value(config: Any, name: str) -> Any:
    """The value of parameter ``name`` in a made config: a field, ``robot`` / ``mount`` … of
    its ``setup`` (the registry's setup parameters) or a fault of its plant."""
    from quadarm.experiments.registry import FAULT_PARAMETERS, SETUP_PARAMETERS

    if name in SETUP_PARAMETERS and hasattr(config, "setup"):
        return getattr(config.setup, name)
    if name in FAULT_PARAMETERS and hasattr(config, "setup"):
        return getattr(config.setup.plant.faults, name)
    return getattr(config, name)


def build_table(
    experiment: str,
    params: Mapping[str, Sequence[Any]],
    configs: list[Any],
    results: list[dict[str, Any]],
    out_dir: Path,
) -> SweepTable:
    """The table of a sweep's ``results`` (one per combination, in :func:`expand` order): the
    parameters as the configs typed them, the ``error`` column, then every metric seen."""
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
            row[name] = _scalar(parameter_value(config, name))  # typed: 0.5, True …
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
            "throughput": None if table.throughput is None else table.throughput.as_dict(),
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


__all__ = [
    "LEAD_COLUMNS",
    "WALL_CLOCK_FIELDS",
    "SweepTable",
    "build_table",
    "comparable",
    "scalar_metrics",
    "write_table",
]
