"""The real-robot goals (issue "the real robot's view") over several seeds, in either world.

    python benchmarks/world_goals.py [--world realistic] [--seeds 5] [--robot hyq-hyarm]
                                     [--workers 2] [--out runs/world-goals] [--json out.json]
                                     [--reproduce DIR]

``--reproduce DIR`` takes Table II and experiments B, C and D from a full ``quadarm reproduce``
in DIR (its cases are the same runs, seeds ``@seedN``) and runs only the standing ones.

Runs, for each seed (the seed draws the sensor noise, the IMU biases, the torque offsets and
the plant's model error):

* Table II: experiment A at 0.5 / 0.6 / 0.7 Hz with and without the GRF optimization;
* experiment B (TDE), its RMS tracking error on the first three arm joints (HyArm: SAA, SFE,
  HR);
* experiment C, 5 kg attached at 3.75 s: the error with the tare and without;
* experiment D, 60 s crawl with the arm moving: speed, fall, stability margin, and the
  estimator's velocity RMSE, horizontal drift (fraction of the distance walked) and yaw drift;
* standing 60 s (experiment C's setup with no payload): the estimator's horizontal drift.

and prints each goal's mean ± std over the seeds beside its threshold (markdown), writing the
per-seed metrics to ``--json``. Every run's folder stays under ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from quadarm.experiments.static_arm import PAPER_TABLE_II
from quadarm.robots.registry import PAPER_ROBOT  # {f: (with, without)} [m]


def runs(seed: int, world: str, robot: str) -> list[tuple[str, str, dict[str, Any]]]:
    common = {"seed": seed, "world": world, "robot": robot}
    out: list[tuple[str, str, dict[str, Any]]] = []
    for f in PAPER_TABLE_II:
        for opt in (True, False):
            out.append((f"A-{f}-{'with' if opt else 'without'}", "static-arm",
                        {**common, "freq_hz": f, "optimization": opt}))  # fmt: skip
    out.append(("B", "arm-tracking", dict(common)))
    out.append(("C", "payload", {**common, "mass_kg": 5.0, "attach_time_s": 3.75}))
    out.append(("D", "walk", {**common, "duration_s": 60.0, "arm_motion": "sine"}))
    out.append(("stand", "payload", {**common, "mass_kg": 0.0, "duration_s": 60.0}))
    return out


#: world_goals keys → the reproduction's case keys
REPRODUCE_KEYS = {
    **{f"A-{f}-{w}": f"A-{f}-{w}" for f in PAPER_TABLE_II for w in ("with", "without")},
    "B": "B-tde",
    "C": "C",
    "D": "D",
}


def from_reproduce(folder: Path, seeds: int) -> dict[str, dict[int, dict[str, Any]]]:
    """Per-seed metrics of the same cases from a full reproduction's metrics.json."""
    summary = json.loads((folder / "metrics.json").read_text())
    if summary.get("quick"):
        raise SystemExit(f"{folder}: a quick reproduction (shortened runs); a full one is needed")
    runs_ = summary["experiments"]
    out: dict[str, dict[int, dict[str, Any]]] = {}
    for key, case in REPRODUCE_KEYS.items():
        for s in range(seeds):
            m = runs_.get(case if s == 0 else f"{case}@seed{s}")
            if m is None:
                raise SystemExit(f"{folder}: no run {case} for seed {s} (run with --seeds {seeds})")
            out.setdefault(key, {})[s] = m
    return out


def _run(job: tuple[str, str, dict[str, Any], Path]) -> tuple[str, int, dict[str, Any]]:
    key, name, overrides, folder = job
    from quadarm.experiments.registry import run_experiment

    try:
        m = run_experiment(name, overrides, folder)
    except Exception as exc:  # a failed run is a result (a goal not met), not a crash
        m = {"error": f"{type(exc).__name__}: {exc}"}
    return key, int(overrides["seed"]), m


def _stat(values: list[float]) -> str:
    a = np.asarray(values, dtype=float)
    if a.size == 0 or np.all(np.isnan(a)):
        return "n/a"
    return f"{np.nanmean(a):.4g} ± {np.nanstd(a):.2g}"


def goals(results: dict[str, dict[int, dict[str, Any]]]) -> list[tuple[str, str, str, bool]]:
    """(quantity, mean ± std, goal, met) rows; a goal on a mean is judged on the mean."""
    rows: list[tuple[str, str, str, bool]] = []

    def col(key: str, metric: str) -> list[float]:
        return [float(m.get(metric, np.nan)) for m in results.get(key, {}).values()]

    for f, (p_with, p_without) in PAPER_TABLE_II.items():
        w, wo = col(f"A-{f}-with", "com_y_rms_p2p_m"), col(f"A-{f}-without", "com_y_rms_p2p_m")
        ratio = [b / a for a, b in zip(w, wo, strict=True)]
        paper_ratio = p_without / p_with
        rows.append((f"A {f} Hz with optimization [m]", _stat(w), f"≤ {p_with}",
                     bool(np.nanmean(w) <= p_with)))  # fmt: skip
        rows.append((f"A {f} Hz without optimization [m] (paper {p_without})", _stat(wo), "—",
                     True))  # fmt: skip
        lo, hi = paper_ratio / 1.5, paper_ratio * 1.5
        rows.append((f"A {f} Hz without/with", _stat(ratio), f"{lo:.2f} … {hi:.2f}",
                     bool(lo <= np.nanmean(ratio) <= hi)))  # fmt: skip
    b_runs = [m for m in results.get("B", {}).values() if "rms_error_rad" in m]
    joints = list(b_runs[0]["rms_error_rad"])[:3] if b_runs else []  # the arm's order
    for j in joints:
        v = [
            float(m["rms_error_rad"][j])
            for m in results.get("B", {}).values()
            if "rms_error_rad" in m
        ]
        rows.append((f"B RMS {j} [rad]", _stat(v), "≤ 0.01", bool(v) and max(v) <= 0.01))
    tared, untared = col("C", "abs_error_kg"), col("C", "abs_error_untared_kg")
    rows.append(
        ("C error, tared [kg]", _stat(tared), "≤ 0.25 (mean)", bool(np.nanmean(tared) <= 0.25))
    )
    rows.append(("C error, untared [kg]", _stat(untared), "reported", True))
    d = results.get("D", {})
    speed = col("D", "mean_speed_mps")
    rows.append(("D mean speed [m/s]", _stat(speed), "≥ 0.10", bool(min(speed, default=0) >= 0.10)))
    fell = [bool(m.get("fell", True)) for m in d.values()]
    rows.append(("D fell", f"{sum(fell)} of {len(fell)}", "none", not any(fell)))
    margin = col("D", "min_stability_margin_m")
    rows.append(("D min stability margin [m]", _stat(margin), "≥ 0.02",
                 bool(min(margin, default=0) >= 0.02)))  # fmt: skip
    vel = col("D", "base_velocity_rmse_mps")
    rows.append(
        ("D base velocity RMSE [m/s]", _stat(vel), "≤ 0.02", bool(max(vel, default=1) <= 0.02))
    )
    frac = col("D", "base_position_drift_fraction")
    rows.append(("D horizontal drift / distance", _stat(frac), "≤ 0.02",
                 bool(max(frac, default=1) <= 0.02)))  # fmt: skip
    yaw = [
        y / (m["sim_time_s"] / 60.0)
        for m, y in zip(d.values(), col("D", "yaw_drift_rad"), strict=True)
    ]
    rows.append(("D yaw drift [rad/min]", _stat(yaw), "≤ 0.02", bool(max(yaw, default=1) <= 0.02)))
    stand = col("stand", "base_position_drift_m")
    rows.append(("standing 60 s horizontal drift [m]", _stat(stand), "≤ 0.01",
                 bool(max(stand, default=1) <= 0.01)))  # fmt: skip
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="realistic", choices=("realistic", "oracle"))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--robot", default=PAPER_ROBOT)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("runs/world-goals"))
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--reproduce", type=Path, default=None)
    args = ap.parse_args(argv)
    results: dict[str, dict[int, dict[str, Any]]] = {}
    if args.reproduce is not None:
        results = from_reproduce(args.reproduce, args.seeds)
    jobs = [
        (key, name, ov, args.out / args.world / f"seed{seed}" / key)
        for seed in range(args.seeds)
        for key, name, ov in runs(seed, args.world, args.robot)
        if key not in results
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        for key, seed, m in pool.map(_run, jobs):
            results.setdefault(key, {})[seed] = m
            print(f"done {key} seed {seed}" + (f": {m['error']}" if "error" in m else ""),
                  file=sys.stderr, flush=True)  # fmt: skip
    rows = goals(results)
    print(f"\n{args.robot}, world {args.world}, seeds 0…{args.seeds - 1} (mean ± std)\n")
    print("| quantity | measured | goal | met |\n|---|---|---|---|")
    for q, v, g, met in rows:
        print(f"| {q} | {v} | {g} | {'yes' if met else '**no**'} |")
    if args.json is not None:
        clean = {k: {str(s): {n: x for n, x in m.items() if n != "out_dir"} for s, m in v.items()}
                 for k, v in results.items()}  # fmt: skip
        args.json.write_text(json.dumps({"rows": rows, "runs": clean}, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
