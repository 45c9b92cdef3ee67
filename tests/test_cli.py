"""``quadarm model``: JSON fields, exports loadable by plain MuJoCo and Pinocchio, clear errors."""

from __future__ import annotations

import json
import subprocess
import sys

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from quadarm.cli import main


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "quadarm.cli", *args], capture_output=True, text=True, check=False
    )


def test_model_json(capsys) -> None:
    assert main(["model", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 99.0 <= out["total_mass_kg"] <= 100.0
    assert out["arm_mass_kg"] == pytest.approx(13.0, abs=0.01)
    assert out["nv"] == 24 and out["nq"] == 25 and out["mount"] == "elbow-up"
    assert len(out["com_B"]) == 3 and 0.0 < out["com_B"][0] < 0.3
    arm = {j["name"]: j for j in out["joints"] if j["group"] == "arm"}
    assert list(arm) == [f"arm_{n}" for n in ("saa", "sfe", "hr", "efe", "wr", "wfe")]
    assert (arm["arm_hr"]["lower"], arm["arm_hr"]["upper"], arm["arm_hr"]["effort"]) == (
        -1.598,
        0.068,
        120.0,
    )
    assert arm["arm_efe"]["effort"] == 225.0


def test_payload_moves_com_forward(capsys) -> None:
    main(["model", "--json"])
    base = json.loads(capsys.readouterr().out)
    main(["model", "--json", "--payload-kg", "5"])
    loaded = json.loads(capsys.readouterr().out)
    assert loaded["total_mass_kg"] == pytest.approx(base["total_mass_kg"] + 5)
    assert loaded["com_B"][0] > base["com_B"][0] + 0.02


def test_unknown_mount_one_line_exit_2() -> None:
    res = _run("model", "--mount", "sideways")
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    assert "sideways" in lines[0] and "elbow-up" in lines[0] and "elbow-down-aligned" in lines[0]


def test_payload_over_rating_refused() -> None:
    res = _run("model", "--payload-kg", "15")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "15.0" in res.stderr and "10.0" in res.stderr


def test_exports_load_in_plain_engines(tmp_path) -> None:
    xml, urdf = tmp_path / "r.xml", tmp_path / "r.urdf"
    assert main(["model", "--export-mjcf", str(xml), "--export-urdf", str(urdf)]) == 0
    m = mujoco.MjModel.from_xml_path(str(xml))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    for _ in range(200):
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos)) and m.nv == 24 and m.nu == 18
    pm = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    mass_pin = sum(i.mass for i in pm.inertias)
    assert mass_pin == pytest.approx(float(np.sum(m.body_mass)), rel=1e-12)
    assert pm.nv == 24
