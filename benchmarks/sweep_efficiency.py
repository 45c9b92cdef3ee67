"""Parallel efficiency of a sweep: the same N runs on 1 worker and on k workers.

    python benchmarks/sweep_efficiency.py [--workers 2] [--runs 8] [--experiment walk]
                                          [--duration-s 3] [--out runs/sweep-efficiency]

Runs ``quadarm sweep`` (``run_sweep``, a local Dask cluster) over ``--runs`` seeds of one short
experiment twice, on one worker and on ``--workers``, and reports from each sweep's own clocks
(``quadarm.throughput``):

* ``efficiency`` = T₁ / (k · T_k), T the wall time from the first submission to the last result
  (the workers already started) — the speed-up against one worker per worker, 1.0 ideal;
* ``efficiency_with_startup``: the same with each cluster's start-up included;
* each sweep's runs per minute and worker utilisation (busy time / (workers × wall time)).

The issue's goal (≥ 80 % at k = 2 on this machine) is judged on ``efficiency``. Wall-clock
numbers: other load on the machine lowers them (the result says how many CPUs the machine
has and the load average before the first sweep). Writes ``sweep_efficiency.json`` into
``--out``; exits 1 when the efficiency is below ``--min-efficiency`` (0.8).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path
from typing import Any


def _sweep(args: argparse.Namespace, workers: int, out: Path) -> dict[str, Any]:
    from quadarm.sweep.dask_runner import run_sweep

    params: dict[str, list[Any]] = {
        "seed": list(range(args.runs)),
        "duration_s": [args.duration_s],
    }
    table = run_sweep(args.experiment, params, out, workers=workers, progress=False,
                      overwrite=True)  # fmt: skip
    if table.n_errors:
        raise SystemExit(f"{table.n_errors} of {len(table.rows)} runs failed in {out}")
    assert table.throughput is not None
    return {**table.throughput.as_dict(), "total_wall_s": table.wall_time_s}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs", type=int, default=8)
    p.add_argument("--experiment", default="walk")
    p.add_argument("--duration-s", type=float, default=3.0)
    p.add_argument("--min-efficiency", type=float, default=0.8)
    p.add_argument("--out", type=Path, default=Path("runs/sweep-efficiency"))
    args = p.parse_args(argv)
    if args.workers < 2 or args.runs < args.workers:
        p.error("--workers must be ≥ 2 and --runs ≥ --workers")
    args.out.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg()[0]
    one = _sweep(args, 1, args.out / "k1")
    many = _sweep(args, args.workers, args.out / f"k{args.workers}")
    k = args.workers
    result = {
        "experiment": args.experiment,
        "runs": args.runs,
        "duration_s": args.duration_s,
        "workers": k,
        "cpus": os.cpu_count(),
        "load_average_before": load,
        "one_worker": one,
        "k_workers": many,
        "efficiency": one["wall_s"] / (k * many["wall_s"]),
        "efficiency_with_startup": one["total_wall_s"] / (k * many["total_wall_s"]),
        "min_efficiency": args.min_efficiency,
    }
    result["passed"] = result["efficiency"] >= args.min_efficiency
    (args.out / "sweep_efficiency.json").write_text(json.dumps(result, indent=2) + "\n")
    for sub in ("k1", f"k{k}"):
        shutil.rmtree(args.out / sub, ignore_errors=True)  # the runs' logs, not needed
    print(json.dumps(result, indent=2))
    return 0 if result["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
