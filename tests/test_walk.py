"""Experiment D in shortened form: a 10 s crawl with the arm moving must go ≥ 0.5 m forward."""

from __future__ import annotations

import json

import h5py
import numpy as np

from quadarm.cli import main
from quadarm.planning.crawl import CrawlConfig


def test_short_walk_moves_forward(tmp_path) -> None:
    out = tmp_path / "walk"
    args = ["experiment", "walk", "--duration-s", "10", "--arm-motion", "sine"]
    assert main([*args, "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["fell"] is False
    assert m["distance_m"] >= 0.5
    assert m["qp_failures"] == 0
    assert m["min_stability_margin_m"] >= 0.02
    assert m["max_leg_torque_ratio"] <= 1.0
    assert m["lateral_drift_m"] <= 0.1
    assert m["steps"] >= 16
    # experiment D's goal, mean speed ≥ 0.10 m/s, is for the 60 s walk, whose mean the first
    # cycle (starting from standing) weighs 1/36; here it would weigh 1/5 (the whole run's mean
    # is 0.090 m/s). The goal's threshold on the whole cycles after the first (measured 0.121)
    crawl = CrawlConfig()
    with h5py.File(out / "log.h5", "r") as f:
        t, base, yaw0 = f["t"][:], f["base_pos_W"][:, :2], float(f["base_rpy"][0, 2])
    t0 = crawl.start_s + crawl.cycle_s
    n = int((t[-1] - t0) // crawl.cycle_s)
    i0, i1 = np.searchsorted(t, [t0, t0 + n * crawl.cycle_s])
    speed = (base[i1] - base[i0]) @ [np.cos(yaw0), np.sin(yaw0)] / (t[i1] - t[i0])
    assert n >= 4 and speed >= 0.10, f"{speed:.3f} m/s over {n} cycles after the first (≥ 0.10)"
    for key in ("mean_speed_mps", "heading_drift_rad", "steps"):
        assert key in m
    assert (out / "fig_walk.png").stat().st_size > 20_000


def test_bad_walk_input_is_one_line(capsys) -> None:
    assert main(["experiment", "walk", "--speed-mps", "0.4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "speed_mps" in err
    assert main(["experiment", "walk", "--payload-kg", "11"]) == 2
    assert "10.0 kg" in capsys.readouterr().err


def test_walk_speed_defaults_to_the_robots_own() -> None:
    """Without --speed-mps a walk runs at its robot's derived crawl speed (HyQ's 0.12 m/s
    would be a 19 % faster gait for ANYmal's shorter legs); a given speed is kept."""
    from quadarm.commands.experiment import parse
    from quadarm.control.tuning import tuning
    from quadarm.robots.registry import load_robot

    for robot in ("hyq-hyarm", "anymal-kinova"):
        cfg = parse(["walk", "--robot", robot]).config()
        derived = tuning(load_robot(robot)).crawl.speed_mps
        assert cfg.speed_mps == derived == cfg.gait.speed_mps
    assert parse(["walk"]).config().speed_mps == 0.12
    cfg = parse(["walk", "--robot", "anymal-kinova", "--speed-mps", "0.11"]).config()
    assert cfg.speed_mps == cfg.gait.speed_mps == 0.11


def test_anymal_walks_in_the_realistic_world(tmp_path) -> None:
    """ANYmal + Kinova, realistic world (estimator on real sensors, 5 % model error), seed 0,
    12 s at its derived speed: no fall, the walking margin goal (≥ 0.02 m), the estimator's
    velocity goal (≤ 0.02 m/s). With HyQ's absolute torque sensor offsets (1 Nm on 80 Nm
    joints) the same run left its support polygon (margin −0.098 m, RMSE 0.027 m/s)."""
    out = tmp_path / "w"
    args = ["experiment", "walk", "--robot", "anymal-kinova", "--duration-s", "12"]
    assert main([*args, "--no-meshes", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["world"] == "realistic" and m["base_state"] == "estimator"
    assert m["fell"] is False
    assert m["min_stability_margin_m"] >= 0.02, m["min_stability_margin_m"]
    assert m["base_velocity_rmse_mps"] <= 0.02, m["base_velocity_rmse_mps"]
