"""The Table II sensitivity analysis: the rigid-trunk swing against the closed form of a mass
turning about a vertical axis, the centre range against Table I, the calibration's search, the
command."""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from conftest import desc
from quadarm.analysis import table2_sensitivity as t2s
from quadarm.cli import main


def test_the_centre_range_is_table_i_less_the_amplitude() -> None:
    """SAA −1.57 … 0.52 rad (Table I): a ±0.5 rad swing 0.02 rad off the limits fits centres
    −1.05 … 0.0 rad."""
    lo, hi = t2s.centre_range(desc(), 0.5)
    assert lo == pytest.approx(-1.05) and hi == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(t2s.ConfigError, match=r"valid: ≤ 1\.025"):
        t2s.centre_range(desc(), 1.1)


def _sin_range(a: float, b: float) -> float:
    """max − min of sin over [a, b] (closed form)."""
    vals = [math.sin(a), math.sin(b)]
    for k in range(math.floor((a - math.pi / 2) / (2 * math.pi)) - 1, 3):
        for peak, v in ((math.pi / 2, 1.0), (-math.pi / 2, -1.0)):
            if a <= peak + 2 * math.pi * k <= b:
                vals.append(v)
    return max(vals) - min(vals)


@pytest.mark.parametrize("centre", [-1.05, -0.5, -0.08, 0.0])
def test_rigid_trunk_swing_is_the_arm_com_turning_on_a_circle(centre: float) -> None:
    """With the trunk held, turning SAA moves only the CoM of the links after it, on a
    horizontal circle about SAA's (vertical, elbow-up) axis: the whole-body CoM-Y peak to peak
    is (m_after / M) ρ (max − min of sin φ over the swept arc)."""
    d = desc()
    rigid = t2s.RigidTrunk(d)
    pose = t2s.experiment_pose(d, 0.5)
    p2p, clearance = rigid.swing(pose, centre, 0.5, samples=801)
    r = rigid.robot
    joints = rigid.joints0.copy()
    joints[rigid.arm] = pose
    joints[rigid.arm.start] = centre
    q = r.q_from(joints, rigid.q0[:3], rigid.q0[3:7])
    pin.centerOfMass(r.model, r.data, q, True)
    jid = r.model.getJointId(d.arm_joints[0])
    axis = r.data.oMi[jid].rotation[:, 2]
    assert abs(abs(axis[2]) - 1.0) < 1e-9
    # Pinocchio keeps a subtree's CoM in its joint's frame; the test needs it in the world
    rel = r.data.oMi[jid].act(r.data.com[jid]) - r.data.oMi[jid].translation
    rho, phi = math.hypot(rel[0], rel[1]), math.atan2(rel[1], rel[0])
    s = math.copysign(1.0, axis[2])  # joint angle → angle about world +Z
    arc = sorted((phi - s * 0.5, phi + s * 0.5))
    expected = r.data.mass[jid] / r.total_mass * rho * _sin_range(*arc)
    assert p2p == pytest.approx(expected, rel=1e-5)
    assert clearance > t2s.FLOOR_CLEARANCE_M  # the experiment pose stays off the floor


def test_calibration_finds_the_crossing(monkeypatch) -> None:
    """The bisection against a value linear in the centre (root at −0.3137 rad)."""
    calls = []

    def fake(
        robot,
        pose,
        freq_hz,
        optimization,
        duration_s=12.0,
        amplitude_rad=0.5,
        setup=None,
        world="oracle",
    ):
        calls.append(float(pose[0]))
        return {"com_y_rms_p2p_m": 0.01 - 0.05 * (pose[0] + 0.3137)}

    monkeypatch.setattr(t2s, "closed_loop_p2p", fake)
    res = t2s.calibrate_centre(target_m=0.01)
    assert res["matched"] and res["centre_rad"] == pytest.approx(-0.31, abs=1e-9)
    assert len(calls) < 20
    # beyond both ends' values: no crossing, the end nearer the target, said so
    calls.clear()
    high = t2s.calibrate_centre(target_m=0.5)  # the forward end gives 0.0469 m, the most
    assert not high["matched"] and high["centre_rad"] == -1.05 and len(calls) == 2
    assert high["value_m"] == pytest.approx(0.01 - 0.05 * (-1.05 + 0.3137))
    low = t2s.calibrate_centre(target_m=-0.01)  # the side end gives −0.0057 m, the least
    assert not low["matched"] and low["centre_rad"] == 0.0
    assert low["value_m"] == pytest.approx(0.01 - 0.05 * 0.3137)


def test_the_command_writes_the_figure_and_the_numbers(tmp_path, capsys) -> None:
    out = tmp_path / "sens"
    args = ["analyze", "table2-sensitivity", "--centres", "5", "--joint-samples", "3",
            "--pose-samples", "20", "--closed-loop", "1", "--duration-s", "5", "--out", str(out),
            "--json"]  # fmt: skip
    assert main(args) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["pose_rad"]["arm_saa"] == 0.0 and res["home_variant_centre_rad"] == -1.05
    (row,) = res["closed_loop"]
    assert row["centre_rad"] == 0.0 and row["with"] < 0.5 * row["without"]
    assert (out / "table2_sensitivity.png").stat().st_size > 20_000
    saved = json.loads((out / "table2_sensitivity.json").read_text())
    assert len(saved["rigid_by_centre"]["experiment pose"]["p2p_m"]) == 5
    assert np.isclose(saved["rigid_by_centre"]["experiment pose"]["p2p_m"][0], 0.029, atol=1e-3)
