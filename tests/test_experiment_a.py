"""Experiment A and Table II in shortened form, through the CLI."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import ARM_ROBOTS, desc
from quadarm.cli import main
from quadarm.errors import ConfigError
from quadarm.experiments.static_arm import StaticArmConfig, arm_trajectory
from quadarm.planning.arm_trajectories import FIT_MARGIN_RAD, JointSine, fit_sines
from quadarm.robots.description import HOME_ARM, STATIC_ARM_POSE


def test_table2_short(tmp_path, capsys) -> None:
    out = tmp_path / "t2"
    assert main(["experiment", "table2", "--duration-s", "5.5", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "paper" in printed and "0.7 Hz" in printed
    rows = list(csv.DictReader((out / "table2.csv").open()))
    assert [float(r["freq_hz"]) for r in rows] == [0.5, 0.6, 0.7]
    from quadarm.experiments.static_arm import PAPER_TABLE_II

    for r in rows:
        with_opt, without = float(r["with_opt_m"]), float(r["without_opt_m"])
        assert with_opt < 0.5 * without, (with_opt, without)
        paper_with = PAPER_TABLE_II[float(r["freq_hz"])][0]
        assert with_opt <= paper_with, f"{r['freq_hz']} Hz: {with_opt:.4f} m > paper {paper_with}"
        # the baseline within a factor 1.5 of the paper's (the home variant's is 3–5×)
        paper_without = PAPER_TABLE_II[float(r["freq_hz"])][1]
        assert paper_without / 1.5 <= without <= 1.5 * paper_without, (without, paper_without)
        assert r["fell"] == "False"
    assert (out / "fig8_com_y.png").stat().st_size > 10_000
    case = json.loads((out / "0.7hz-with" / "metrics.json").read_text())
    for key in (
        "experiment", "freq_hz", "amplitude_rad", "optimization", "com_y_rms_p2p_m",
        "base_roll_pitch_rms_rad", "fell", "qp_failures", "max_torque_ratio", "sim_time_s",
        "wall_time_s",
    ):  # fmt: skip
        assert key in case
    assert case["optimization"] is True and case["qp_failures"] == 0
    assert case["base_roll_pitch_rms_rad"] < 0.01
    assert (out / "0.7hz-with" / "log.h5").exists()
    assert (out / "0.7hz-with" / "config.toml").read_text().startswith("freq_hz = 0.7")


def _static_arm(*flags: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "quadarm.cli", "experiment", "static-arm", *flags],
        capture_output=True, text=True, check=False,
    )  # fmt: skip


def test_bad_frequency_is_one_line() -> None:
    res = _static_arm("--freq-hz", "9")
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "--freq-hz" in res.stderr and "2.0 Hz" in res.stderr


def test_bad_frequency_with_the_old_flag() -> None:
    """The old spelling still works; refused, its value gives the same one-line error and no
    deprecation note (the note comes only with a valid config)."""
    res = _static_arm("--freq", "9")
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "deprecated" not in res.stderr
    assert "--freq-hz" in res.stderr and "2.0 Hz" in res.stderr


def test_the_paper_pose_swings_within_table_i() -> None:
    """hyq-hyarm's experiment-A pose: SAA ±0.5 rad about its zero inside Table I's SAA range
    (−1.57 … 0.52 rad, 0.02 rad off the limits), the other joints at home, reached from home
    during the first second."""
    d = desc()
    traj, info = arm_trajectory(StaticArmConfig(), d)
    assert info == {"arm_pose": "paper", "swing_centre_rad": 0.0, "swing_amplitude_rad": 0.5}
    assert STATIC_ARM_POSE == {**HOME_ARM, "saa": 0.0}
    c, a = info["swing_centre_rad"], info["swing_amplitude_rad"]
    assert -1.57 + FIT_MARGIN_RAD <= c - a and c + a <= 0.52 - FIT_MARGIN_RAD
    home = np.array([HOME_ARM[k] for k in ("saa", "sfe", "hr", "efe", "wr", "wfe")])
    assert np.allclose(traj(0.0)[0], home)
    t = np.arange(1.0, 12.0, 1e-3)
    saa = np.array([traj(x)[0][0] for x in t])
    assert saa.min() == pytest.approx(c - a) and saa.max() == pytest.approx(c + a, abs=1e-6)
    assert np.allclose(traj(5.0)[0][1:], home[1:])


def test_the_home_variant_is_the_earlier_swing() -> None:
    d = desc()
    traj, info = arm_trajectory(StaticArmConfig(arm_pose="home"), d)
    home = np.array([d.home[j] for j in d.arm_joints])
    assert np.array_equal(traj.q_hold, home) and traj.approach is None
    assert traj.sines == fit_sines((JointSine(0, 0.5, 0.7, 1.0),), d)
    assert info["arm_pose"] == "home" and info["swing_centre_rad"] == pytest.approx(-1.05)


@pytest.mark.parametrize("name", [r for r in ARM_ROBOTS if r != "hyq-hyarm"])
def test_robots_without_a_documented_pose_swing_from_home(name: str) -> None:
    d = desc(None, name)
    assert not d.static_arm_pose
    paper, info = arm_trajectory(StaticArmConfig(), d)
    home, _ = arm_trajectory(StaticArmConfig(arm_pose="home"), d)
    assert info["arm_pose"] == "home"
    assert np.array_equal(paper.q_hold, home.q_hold) and paper.sines == home.sines


def test_a_swing_that_leaves_the_range_is_refused_in_one_line() -> None:
    d = desc()
    with pytest.raises(ConfigError, match=r"--amplitude-rad.*valid: ≤ 0\.500 rad") as exc:
        arm_trajectory(StaticArmConfig(amplitude_rad=0.6), d)
    assert "\n" not in str(exc.value)
    with pytest.raises(ConfigError, match="motion_start_s"):
        arm_trajectory(StaticArmConfig(motion_start_s=0.2), d)
    with pytest.raises(ConfigError, match="arm_q has 2 angles"):
        arm_trajectory(StaticArmConfig(arm_q=(0.0, 0.0)), d)
    with pytest.raises(ConfigError, match="arm pose"):
        StaticArmConfig(arm_pose="sideways")  # type: ignore[arg-type]
