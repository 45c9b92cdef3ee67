"""What each of the platform controller's additions beyond the paper buys, on Table II and on
walking (the ablation table of docs/experiment-a.md).

    python benchmarks/ablation_platform.py [--walk-s 20] [--static-s 12] [--world oracle|realistic]
        [--json out.json]

The additions (each a :class:`~quadarm.control.platform.PlatformConfig` switch, on by default):

* ``stance_ik_compensation``: stance-leg PD targets from the compensated trunk pose;
* ``leg_gravity``: the legs' own gravity torques in eq. (7);
* ``torque_limit_ratio``: leg torque-limit rows in the GRF QP (``None``: off).

For hyq-hyarm (``--world oracle``, the default: ground-truth base state, no model error;
seed 0), each
variant — all on, one off at a time, all off (the paper's controller) — runs experiment A at
0.7 Hz with the optimization, on the paper pose (the default) and on the ``home`` variant, and
experiment D (crawl, arm swinging, ``--walk-s`` seconds), without and with 5 kg attached at
5 s (estimated online). The *without*-optimization cell is
the joint-PD baseline, the same for every variant, run once per pose. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

from quadarm.control.platform import PlatformConfig
from quadarm.experiments.common import RobotSetup, robot_configs
from quadarm.experiments.registry import get_experiment
from quadarm.experiments.runner import run
from quadarm.experiments.static_arm import StaticArmConfig
from quadarm.experiments.walk import WalkConfig


def variants(base: PlatformConfig) -> dict[str, PlatformConfig]:
    """All on, each addition off alone, all off."""
    return {
        "all on (default)": base,
        "no stance IK compensation": replace(base, stance_ik_compensation=False),
        "no leg gravity in eq. 7": replace(base, leg_gravity=False),
        "no torque-limit rows": replace(base, torque_limit_ratio=None),
        "all off (the paper's controller)": replace(
            base, stance_ik_compensation=False, leg_gravity=False, torque_limit_ratio=None
        ),
    }


def _run(name: str, config: Any) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="quadarm-ablation-") as tmp:
        return run(get_experiment(name), config, Path(tmp) / "run", progress=False)


WORLD = "oracle"  # set by --world


def _setup(platform: PlatformConfig | None = None) -> RobotSetup:
    s = RobotSetup(world=WORLD)  # type: ignore[arg-type]
    s = replace(s, plant=replace(s.plant, meshes=False))
    return s if platform is None else replace(s, platform=platform)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--walk-s", type=float, default=20.0)
    ap.add_argument("--static-s", type=float, default=12.0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--world", choices=("oracle", "realistic"), default="oracle")
    a = ap.parse_args()
    global WORLD
    WORLD = a.world

    _, base, _ = robot_configs(_setup())
    poses = ("paper", "home")
    without = {
        p: _run(
            "static-arm",
            StaticArmConfig(duration_s=a.static_s, optimization=False, arm_pose=p, setup=_setup()),
        )["com_y_rms_p2p_m"]
        for p in poses
    }
    rows = []
    for label, platform in variants(base).items():
        row: dict[str, Any] = {"variant": label}
        for p in poses:
            m = _run(
                "static-arm",
                StaticArmConfig(duration_s=a.static_s, arm_pose=p, setup=_setup(platform)),
            )
            row[f"with_{p}_m"] = m["com_y_rms_p2p_m"]
            row[f"ratio_{p}"] = without[p] / m["com_y_rms_p2p_m"]
            row[f"fell_{p}"] = m["fell"]
        for key, payload in (("walk", 0.0), ("walk5kg", 5.0)):
            w = _run(
                "walk", WalkConfig(duration_s=a.walk_s, payload_kg=payload, setup=_setup(platform))
            )
            row.update(
                {
                    f"{key}_mean_speed_mps": w["mean_speed_mps"],
                    f"{key}_min_margin_m": w["min_stability_margin_m"],
                    f"{key}_max_leg_torque_ratio": w["max_leg_torque_ratio"],
                    f"{key}_fell": w["fell"],
                    f"{key}_qp_failures": w["qp_failures"],
                }
            )
        rows.append(row)
        print(f"{label}: done", flush=True)
    print(
        f"\nWithout optimization (joint PD, every variant): paper pose {without['paper']:.4f} m, "
        f"home variant {without['home']:.4f} m (0.7 Hz; paper 0.0144 m)\n"
    )
    print(
        "| variant | A 0.7 Hz with, paper pose [m] (ratio) | A 0.7 Hz with, home variant [m] "
        "(ratio) | walk: mean speed [m/s] / min margin [m] / max leg torque÷limit / fell "
        "| walk, 5 kg at 5 s: the same |\n|---|---|---|---|---|"
    )
    for r in rows:
        walks = [
            f"{r[k + '_mean_speed_mps']:.3f} / {r[k + '_min_margin_m']:.3f} / "
            f"{r[k + '_max_leg_torque_ratio']:.2f} / {'fell' if r[k + '_fell'] else 'no'}"
            for k in ("walk", "walk5kg")
        ]
        print(
            f"| {r['variant']} | {r['with_paper_m']:.4f} ({r['ratio_paper']:.1f}×) "
            f"| {r['with_home_m']:.4f} ({r['ratio_home']:.1f}×) | {walks[0]} | {walks[1]} |"
        )
    if a.json:
        Path(a.json).write_text(json.dumps({"without": without, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
