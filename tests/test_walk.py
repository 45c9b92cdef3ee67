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
