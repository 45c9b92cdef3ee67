"""Soak: a long walk holds its memory and its tick time flat.

    python benchmarks/soak.py [--minutes 30] [--sample-s 60] [--experiment walk]
                              [--world realistic] [--out runs/soak]

Runs experiment D's crawl (the arm moving, ``--arm-motion sine``) for ``--minutes`` of simulated
time through the experiments' own closed loop (``run_closed_loop``: estimator, controller,
plant and the HDF5 recorder writing every tick), with the reference wrapped so that each call
(one per tick) also times the tick before it. Every ``--sample-s`` of simulated time it samples
the process's resident memory (RSS), the median and 99th percentile of that window's tick
times, the Python objects the garbage collector tracks and the log's size on disk.

Judged from the first window's end (imports, JIT compilation and the first allocations come
before it) with a least-squares line through the samples:

* RSS growth over the run (the line's slope × the judged span) < ``--max-rss-growth-mb``
  (20 MB);
* tick-time drift (the slope of the windows' medians × the span, over the line's value at the
  start) < ``--max-tick-drift`` (10 %).

Writes ``soak.json`` (the samples, the fits, the thresholds, pass/fail) and ``soak.png`` (RSS
and tick time against simulated time) into ``--out``; exits 1 when a threshold is exceeded.
The log goes to a temporary folder, deleted at the end (≈ 1.5 kB per tick: 2.6 GB for 30 min),
unless ``--keep-log``. Tick times are wall-clock: other load on the machine shows as noise.
"""

from __future__ import annotations

import argparse
import gc
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import psutil

from quadarm.experiments.common import make_sensing
from quadarm.experiments.loop import run_closed_loop
from quadarm.experiments.registry import get_experiment, make_config, with_meshes

#: The experiments a soak can run and their parameters beside the duration.
EXPERIMENTS: dict[str, dict[str, Any]] = {
    "walk": {"arm_motion": "sine"},
    "hand-hold": {"speed_mps": 0.10},
}


class TimedReference:
    """The experiment's reference function, timing the ticks between its calls and sampling
    the process every ``sample_ticks`` ticks. Its per-tick state is a preallocated array of one
    window's tick times, written in place: it adds nothing per tick."""

    def __init__(self, reference: Any, sample_ticks: int, log_path: Path) -> None:
        self.reference = reference
        self.sample_ticks = sample_ticks
        self.log_path = log_path
        self.window = np.zeros(sample_ticks)
        self.window[:] = 0.0  # touch the pages now, not during the run
        self.n = 0
        self.last: float | None = None
        self.process = psutil.Process()
        self.samples: list[dict[str, float]] = []
        self.t_wall0 = time.perf_counter()

    def __call__(self, t: float, meas: Any) -> Any:
        now = time.perf_counter()
        if self.last is not None:  # the tick that ended now, from one call to the next
            self.window[self.n] = now - self.last
            self.n += 1
            if self.n == self.sample_ticks:
                self._sample(t)
                self.n = 0
                now = time.perf_counter()  # the sampling itself is no tick's time
        self.last = now
        return self.reference(t, meas)

    def _sample(self, t: float) -> None:
        w = self.window
        self.samples.append(
            {
                "sim_time_s": float(t),
                "wall_time_s": time.perf_counter() - self.t_wall0,
                "rss_mb": self.process.memory_info().rss / 2**20,
                "tick_median_ms": float(np.median(w)) * 1e3,
                "tick_p99_ms": float(np.percentile(w, 99)) * 1e3,
                "gc_objects": float(len(gc.get_objects())),
                "log_mb": self.log_path.stat().st_size / 2**20 if self.log_path.exists() else 0.0,
            }
        )
        s = self.samples[-1]
        print(
            f"  t = {t / 60:5.1f} min  RSS {s['rss_mb']:7.1f} MB  tick median "
            f"{s['tick_median_ms']:.3f} ms (p99 {s['tick_p99_ms']:.3f})  "
            f"objects {int(s['gc_objects'])}  log {s['log_mb']:.0f} MB",
            flush=True,
        )


def fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares line ``y ≈ a + b x``: (a, b)."""
    b, a = np.polyfit(x, y, 1)
    return float(a), float(b)


def judge(
    samples: list[dict[str, float]], max_rss_growth_mb: float, max_tick_drift: float
) -> dict[str, Any]:
    """The fits and the verdict over the samples after the first."""
    judged = samples[1:]
    if len(judged) < 2:
        raise SystemExit("soak: too few samples to fit a line; run longer or lower --sample-s")
    t = np.array([s["sim_time_s"] for s in judged])
    span = float(t[-1] - t[0])
    rss = np.array([s["rss_mb"] for s in judged])
    tick = np.array([s["tick_median_ms"] for s in judged])
    objs = np.array([s["gc_objects"] for s in judged])
    _, b_rss = fit(t, rss)
    a_tick, b_tick = fit(t, tick)
    _, b_obj = fit(t, objs)
    growth = b_rss * span
    drift = b_tick * span / (a_tick + b_tick * t[0])
    return {
        "judged_from_s": float(t[0]),
        "judged_span_s": span,
        "rss_slope_mb_per_min": b_rss * 60.0,
        "rss_growth_mb": growth,
        "rss_growth_raw_mb": float(rss[-1] - rss[0]),
        "tick_median_start_ms": a_tick + b_tick * t[0],
        "tick_median_slope_ms_per_min": b_tick * 60.0,
        "tick_median_drift": drift,
        "gc_objects_slope_per_min": b_obj * 60.0,
        "max_rss_growth_mb": max_rss_growth_mb,
        "max_tick_drift": max_tick_drift,
        "rss_ok": bool(growth < max_rss_growth_mb),
        "tick_ok": bool(drift < max_tick_drift),
        "passed": bool(growth < max_rss_growth_mb and drift < max_tick_drift),
    }


def figure(samples: list[dict[str, float]], verdict: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([s["sim_time_s"] for s in samples]) / 60.0
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    ax1.plot(t, [s["rss_mb"] for s in samples], "o-", ms=3)
    ax1.axvline(verdict["judged_from_s"] / 60.0, color="0.6", ls=":", label="judged from")
    ax1.set_ylabel("RSS [MB]")
    ax1.set_title(
        f"RSS growth {verdict['rss_growth_mb']:.1f} MB (< {verdict['max_rss_growth_mb']:g}); "
        f"tick drift {verdict['tick_median_drift']:+.1%} (< {verdict['max_tick_drift']:.0%})",
        fontsize=10,
    )
    ax1.legend(fontsize=8)
    ax2.plot(t, [s["tick_median_ms"] for s in samples], "o-", ms=3, label="median")
    ax2.plot(t, [s["tick_p99_ms"] for s in samples], ".-", ms=3, alpha=0.6, label="99th pct")
    ax2.set_ylabel("tick time [ms]")
    ax2.set_xlabel("simulated time [min]")
    ax2.set_ylim(bottom=0)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=30.0, help="simulated minutes (≤ 60)")
    ap.add_argument("--sample-s", type=float, default=60.0, help="simulated seconds per sample")
    ap.add_argument("--experiment", choices=sorted(EXPERIMENTS), default="walk")
    ap.add_argument("--world", choices=("realistic", "oracle"), default="realistic")
    ap.add_argument("--max-rss-growth-mb", type=float, default=20.0)
    ap.add_argument("--max-tick-drift", type=float, default=0.10)
    ap.add_argument("--out", type=Path, default=Path("runs/soak"))
    ap.add_argument("--keep-log", action="store_true", help="keep log.h5 in --out")
    a = ap.parse_args(argv)
    if not 0 < a.sample_s <= a.minutes * 60.0 / 3:
        ap.error(f"--sample-s {a.sample_s} must be > 0 and give ≥ 3 samples in --minutes")

    name = a.experiment
    overrides = {**EXPERIMENTS[name], "duration_s": a.minutes * 60.0, "world": a.world}
    config = with_meshes(make_config(name, overrides), False)
    experiment = get_experiment(name)
    setup = experiment.build(config)
    sensing = make_sensing(config.setup, setup.plant)
    a.out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="quadarm-soak-"))
    log_path = (a.out if a.keep_log else tmp) / "log.h5"
    timed = TimedReference(setup.reference, round(a.sample_s / setup.plant.dt), log_path)
    print(f"soak: {name} ({a.world} world), {a.minutes:g} simulated min, sample every "
          f"{a.sample_s:g} s", flush=True)  # fmt: skip
    try:
        stats = run_closed_loop(
            setup.plant, setup.controller, timed, setup.duration_s, log_path,
            events=setup.events, progress=False, stability_margin=setup.stability_margin,
            sensing=sensing,
        )  # fmt: skip
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    verdict = judge(timed.samples, a.max_rss_growth_mb, a.max_tick_drift)
    result = {
        "command": " ".join(["python", "benchmarks/soak.py", *(argv or sys.argv[1:])]),
        "experiment": name,
        "world": a.world,
        "minutes": a.minutes,
        "sample_s": a.sample_s,
        "fell": stats.fell,
        "sim_time_s": stats.sim_time_s,
        "wall_time_s": stats.wall_time_s,
        "realtime_factor": stats.sim_time_s / max(stats.wall_time_s, 1e-9),
        **verdict,
        "samples": timed.samples,
    }
    (a.out / "soak.json").write_text(json.dumps(result, indent=2) + "\n")
    figure(timed.samples, verdict, a.out / "soak.png")
    print(
        f"soak {'PASSED' if verdict['passed'] else 'FAILED'}: RSS growth "
        f"{verdict['rss_growth_mb']:.2f} MB (< {a.max_rss_growth_mb:g}; raw "
        f"{verdict['rss_growth_raw_mb']:+.2f}), tick median {verdict['tick_median_start_ms']:.3f} "
        f"ms, drift {verdict['tick_median_drift']:+.2%} (< {a.max_tick_drift:.0%}); fell: "
        f"{stats.fell}; {a.out / 'soak.json'}",
        flush=True,
    )
    return 0 if verdict["passed"] and not stats.fell else 1


if __name__ == "__main__":
    sys.exit(main())
