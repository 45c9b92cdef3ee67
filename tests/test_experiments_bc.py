"""Experiments B (arm tracking) and C (payload estimation) in shortened form, and the TDE
stability analysis."""

from __future__ import annotations

import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from quadarm.analysis.tde_stability import TdeStabilityConfig, analyze
from quadarm.cli import main
from quadarm.control.tde import TdeConfig
from quadarm.estimation.online_payload import OnlinePayloadEstimator
from quadarm.robots.description import build_description
from quadarm.sim.config import PlantConfig
from quadarm.sim.plant import Plant


def _metrics(path) -> dict:
    return json.loads((path / "metrics.json").read_text())


def test_arm_tracking_tde_beats_pd(tmp_path) -> None:
    for c in ("tde", "pd"):
        args = ["experiment", "arm-tracking", "--duration-s", "5", "--controller", c]
        assert main([*args, "--out", str(tmp_path / c)]) == 0
    tde, pd = _metrics(tmp_path / "tde"), _metrics(tmp_path / "pd")
    assert tde["controller"] == "tde" and not tde["fell"]
    assert set(tde["rms_error_rad"]) == {"SAA", "SFE", "HR", "EFE", "WR", "WFE"}
    for j in ("SAA", "SFE", "HR"):
        assert tde["rms_error_rad"][j] <= 0.01
        assert tde["rms_error_rad"][j] * 5 <= pd["rms_error_rad"][j]
        assert tde["max_error_rad"][j] >= tde["rms_error_rad"][j]
    assert (tmp_path / "tde" / "fig9_tracking.png").exists()


def test_payload_experiment(tmp_path) -> None:
    out = tmp_path / "c"
    args = [
        "experiment",
        "payload",
        "--mass-kg",
        "5",
        "--attach-time-s",
        "2",
        "--duration-s",
        "5.5",
    ]
    assert main([*args, "--out", str(out)]) == 0
    m = _metrics(out)
    assert m["true_mass_kg"] == 5.0
    # the report's goals for experiment C (report/goals.py: payload_goals)
    assert m["abs_error_kg"] <= 0.1, f"estimate off by {m['abs_error_kg']:.3f} kg (goal ≤ 0.1)"
    assert m["settling_time_s"] <= 1.5, m["settling_time_s"]
    assert m["com_updated"] is True and m["fell"] is False
    assert m["pre_attach_abs_error_kg"] < 0.3
    assert (out / "fig10_payload.png").exists()


@pytest.mark.parametrize("mass", ["-1", "10.5"])
def test_payload_out_of_rating_is_refused(mass: str) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "quadarm.cli", "experiment", "payload", "--mass-kg", mass],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "--mass-kg" in res.stderr and "10.0 kg" in res.stderr


def test_online_estimator_on_a_static_plant() -> None:
    """With the plant's exact gravity torques as the measurement, eq. (20) recovers the mass;
    at a wrist-singular pose it is flagged and stays finite."""
    desc = build_description()
    plant = Plant(desc, PlantConfig.ideal())
    for mass in (2.0, 8.0):
        est = OnlinePayloadEstimator(desc)
        plant.set_payload(mass)
        mujoco.mj_forward(plant.model, plant.data)
        meas = plant.measure()
        meas.tau = plant.data.qfrc_bias[plant.map.mj_v_idx].copy()
        for _ in range(6000):
            value = est.update(None, meas)  # type: ignore[arg-type]
        assert value == pytest.approx(mass, rel=0.02)
        assert est.last is not None and not est.last.near_singular
    q = plant.data.qpos.copy()
    q[plant.map.mj_q_idx[12 + 4]] = 0.0  # WR = 0: wrist singular
    plant.data.qpos[:] = q
    mujoco.mj_forward(plant.model, plant.data)
    meas = plant.measure()
    meas.tau = plant.data.qfrc_bias[plant.map.mj_v_idx].copy()
    est = OnlinePayloadEstimator(desc)
    value = est.update(None, meas)  # type: ignore[arg-type]
    assert est.last is not None and est.last.near_singular and np.isfinite(value)


def test_tde_stability_cli_and_a_failing_mbar(capsys) -> None:
    assert main(["analyze", "tde-stability", "--samples", "300", "--poses", "envelope",
                 "--json"]) == 0  # fmt: skip
    res = json.loads(capsys.readouterr().out)
    assert res["condition_holds"] and res["max_norm"] < 1.0 and len(res["m_bar"]) == 6
    too_big = TdeConfig(m_bar=tuple(3.0 * np.array(res["m22_diag_max"])))
    bad = analyze(TdeStabilityConfig(samples=50), too_big)
    assert not bad["condition_holds"] and bad["max_norm"] > 1.0
