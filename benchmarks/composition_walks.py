"""Which robots of ``quadarm robots --all`` crawl: each listed name walks experiment D's crawl
at its derived speed with its arm swinging (the walk's default: the first arm joint's sinusoid
from home, fitted to the joint's range and speed), and the table says how it went.

    python benchmarks/composition_walks.py [--world realistic] [--duration-s 12] [--seed 0]
                                           [--workers 2] [--out runs/composition-walks]
                                           [--robots NAME,NAME]

Each robot runs ``quadarm experiment walk --robot NAME --duration-s S --no-video --no-meshes``
in its own process (a robot the listing refuses is reported as refused, with its reason). The
table (markdown, on stdout) gives the commanded and mean speed, whether it fell, the smallest
stability margin, the largest leg torque over its limit and, with the base-state estimator,
its horizontal drift over the distance walked. The crawl goals of the paper's robot
(≥ 0.10 m/s on HyQ, margin ≥ 0.02 m, torque ≤ the limit) do not apply to the others as such:
their speed is derived from their leg length.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from quadarm.errors import DescriptionError
from quadarm.robots.registry import load_robot, robot_names


def walk(name: str, args: argparse.Namespace) -> dict[str, Any]:
    """One robot's crawl: its metrics, or why it did not run."""
    try:
        load_robot(name)
    except DescriptionError as exc:
        return {"robot": name, "refused": str(exc)}
    out = Path(args.out) / name
    cmd = [
        sys.executable, "-m", "quadarm.cli", "experiment", "walk", "--robot", name,
        "--duration-s", str(args.duration_s), "--seed", str(args.seed), "--world", args.world,
        "--no-video", "--no-meshes", "--out", str(out), "--overwrite",
    ]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines()
        return {"robot": name, "error": lines[-1] if lines else f"exit {done.returncode}"}
    metrics: dict[str, Any] = json.loads((out / "metrics.json").read_text())
    return {"robot": name, **metrics}


def row(m: dict[str, Any]) -> str:
    if "refused" in m:  # "robot 'X': <why>; valid: …", <why> shortened after "too heavy …: "
        why = m["refused"].split(": ", 1)[-1].split("; valid")[0]
        why = why.split("is too heavy for the ", 1)[-1].split(": ", 1)[-1]
        return f"| {m['robot']} | refused: {why} | | | | | |"
    if "error" in m:
        return f"| {m['robot']} | error: {m['error']} | | | | | |"
    drift = m.get("base_position_drift_fraction")
    drift_s = "—" if drift is None or drift != drift else f"{100 * drift:.2f} %"
    speed = (
        f"{m['speed_cmd_mps']:.3f} → fell at {m['fall_time_s']:.1f} s" if m["fell"]
        else f"{m['speed_cmd_mps']:.3f} → {m['mean_speed_mps']:.3f}"
    )  # fmt: skip
    return (
        f"| {m['robot']} | {speed} | {'**yes**' if m['fell'] else 'no'} | "
        f"{m['min_stability_margin_m']:.3f} | {m['max_leg_torque_ratio']:.2f} | "
        f"{m['qp_failures']} | {drift_s} |"
    )


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--world", default="realistic", choices=("realistic", "oracle"))
    p.add_argument("--duration-s", type=float, default=12.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default="runs/composition-walks")
    p.add_argument("--robots", default="", help="comma-separated names (default: all listed)")
    args = p.parse_args()
    names = [n for n in args.robots.split(",") if n] or robot_names()
    with ThreadPoolExecutor(max_workers=max(1, args.workers)) as pool:
        results = list(pool.map(lambda n: walk(n, args), names))
    print(
        f"{args.duration_s:g} s crawl at each robot's derived speed, arm swinging, {args.world} "
        f"world, seed {args.seed}\n"
    )
    print("| robot | speed cmd → mean [m/s] | fell | min margin [m] | leg torque / limit "
          "| QP failures | estimator drift / distance |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for m in results:
        print(row(m))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
