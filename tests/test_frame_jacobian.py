"""The compiled world-aligned frame Jacobians against Pinocchio's getFrameJacobian, to the bit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from quadarm.errors import DescriptionError
from quadarm.model.frame_jacobian import frame_jacobians, support_columns
from quadarm.model.robot_model import RobotModel
from quadarm.robots.registry import load_robot, robot_names

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _robots() -> list[str]:
    names = []
    for name in robot_names():
        try:
            load_robot(name)
        except DescriptionError:  # a composition the registry refuses (cannot stand)
            continue
        names.append(name)
    return names


@pytest.mark.parametrize("name", _robots())
def test_frame_jacobians_are_pinocchios_bits(name: str) -> None:
    """Feet and end effector, 6 and 3 rows, random configurations (base included)."""
    r = RobotModel(load_robot(name))
    m, d = r.model, r.data
    ids = [*r.foot_frame_ids, int(r.ee_frame_id)]
    cols = support_columns(m, ids)
    assert np.array_equal(support_columns(m, r.foot_frame_ids), r.foot_columns)
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = pin.randomConfiguration(m)
        q[:3] = rng.uniform(-3.0, 3.0, 3)
        pin.ccrba(m, d, q, rng.standard_normal(m.nv))
        pin.computeJointJacobians(m, d)
        pin.updateFramePlacements(m, d)
        p = np.array([d.oMf[f].translation for f in ids])
        ref = np.vstack([pin.getFrameJacobian(m, d, f, LWA) for f in ids])
        out6 = np.full((6 * len(ids), m.nv), np.nan)
        frame_jacobians(d.J, p, cols, 6, out6)
        assert np.array_equal(out6, ref)
        out3 = np.full((3 * len(ids), m.nv), np.nan)
        frame_jacobians(d.J, p, cols, 3, out3)
        assert np.array_equal(out3, ref.reshape(len(ids), 6, m.nv)[:, :3].reshape(-1, m.nv))
