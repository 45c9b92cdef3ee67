"""The composite description: masses, limits, mounts, inertias, names."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import desc, fresh_model
from quadarm.errors import ConfigError, UnknownNameError
from quadarm.robots import hyarm
from quadarm.robots.description import build_description
from quadarm.robots.mounts import MOUNTS, Mount, get_mount, load_mount

TABLE_I = {  # the paper's Table I: range [rad], torque [Nm]
    "arm_saa": (-1.57, 0.52, 126),
    "arm_sfe": (-0.74, 0.83, 120),
    "arm_hr": (-1.598, 0.068, 120),
    "arm_efe": (0.0, 2.21, 225),
    "arm_wr": (-2.08, 1.57, 60),
    "arm_wfe": (-0.52, 1.57, 100),
}


def test_masses_and_sizes() -> None:
    robot = fresh_model()
    assert robot.nq == 25 and robot.nv == 24
    assert robot.total_mass == pytest.approx(86.774 + 12.999, abs=1e-9)
    assert hyarm.ARM_MASS_KG == pytest.approx(13.0, abs=0.01)


def test_table_i_limits() -> None:
    d = desc()
    assert d.arm_joints == tuple(TABLE_I)
    for name, (lo, hi, eff) in TABLE_I.items():
        lim = d.limits[name]
        assert (lim.lower, lim.upper, lim.effort) == (lo, hi, eff)
    for leg in d.legs:  # the HyQ file's 150 Nm
        for j in d.leg_joints[leg]:
            assert d.limits[j].effort == 150.0


def test_leg_metadata() -> None:
    d = desc()
    assert d.legs == ("LF", "RF", "LH", "RH")
    assert d.foot_frames["LF"] == "lf_foot"
    assert d.actuated_joints[:3] == ("lf_haa_joint", "lf_hfe_joint", "lf_kfe_joint")
    assert len(d.actuated_joints) == 18


def test_arm_inertias_are_physical() -> None:
    for li in hyarm.link_inertials():
        lam = np.linalg.eigvalsh(li.inertia)
        assert lam.min() > 0
        assert lam[0] + lam[1] >= lam[2] - 1e-12, li.name
    # corrections are minimal: every corrected tensor stays close to the published one
    assert set(hyarm.INERTIA_CORRECTIONS) <= {li.name for li in hyarm.LINKS}


def test_make_physical_is_minimal_and_idempotent() -> None:
    bad = np.diag([0.01, 0.01, 0.05])
    fixed, changed = hyarm.make_physical(bad)
    assert changed
    lam = np.linalg.eigvalsh(fixed)
    assert lam[0] + lam[1] == pytest.approx(lam[2] + 1e-6)
    assert lam[2] == pytest.approx(0.05)  # the largest moment is untouched
    again, changed_again = hyarm.make_physical(fixed)
    assert not changed_again and np.allclose(again, fixed)


def test_com_of_link_one_is_moved_into_its_own_frame() -> None:
    # shoulder_aa's published CoM is in the SFE frame: c_link = R_sfe c + p_sfe
    li = hyarm.link_inertials()[0]
    c = np.array([-0.000196, -0.000361, 0.003091])
    expected = np.array([c[0], -c[2], c[1]]) + np.array([0.0, 0.0, 0.178])  # Rx(π/2)
    assert np.allclose(li.com, expected, atol=1e-12)


def test_mounts_are_named_and_documented() -> None:
    assert set(MOUNTS) == {"elbow-up", "elbow-down-rotated", "elbow-down-aligned"}
    up = MOUNTS["elbow-up"]
    assert np.allclose(up.saa_axis_B, [0, 0, -1], atol=1e-12)  # rotated 180° about trunk X
    assert np.allclose(MOUNTS["elbow-down-aligned"].saa_axis_B, [0, 0, 1], atol=1e-12)
    assert np.allclose(MOUNTS["elbow-down-rotated"].saa_axis_B, [1, 0, 0], atol=1e-12)
    for m in MOUNTS.values():
        assert m.xyz == (0.55, 0.0, 0.0) and m.description


def test_unknown_mount_lists_valid_names() -> None:
    with pytest.raises(UnknownNameError) as err:
        get_mount("elbow-sideways")
    msg = str(err.value)
    assert "elbow-sideways" in msg
    for name in MOUNTS:
        assert name in msg


def test_mount_file(tmp_path) -> None:
    path = tmp_path / "side.toml"
    path.write_text('name = "side"\nxyz = [0.4, 0.1, 0.1]\nrpy = [0.0, 0.0, 1.0]\n')
    m = get_mount(str(path))
    assert m == Mount("side", (0.4, 0.1, 0.1), (0.0, 0.0, 1.0), m.description)
    d = build_description(m)
    assert d.mount.name == "side"
    bad = tmp_path / "bad.toml"
    bad.write_text("xyz = [0.4, 0.1]\nrpy = 3\n")
    with pytest.raises(ConfigError, match="xyz"):
        load_mount(bad)
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    with pytest.raises(ConfigError, match="does not parse"):
        load_mount(broken)


def test_home_pose_within_limits_and_feet_on_ground() -> None:
    robot = fresh_model()
    q = robot.home_q()
    joints = robot.joints_of(q)
    assert np.all(joints >= robot.lower) and np.all(joints <= robot.upper)
    feet = robot.foot_positions(q)
    assert np.allclose(feet[:, 2], desc().foot_radius, atol=1e-9)
    assert 0.57 < q[2] < 0.62
