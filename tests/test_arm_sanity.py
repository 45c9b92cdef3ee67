"""The arm data against the physical sanity checks of hyarm-parameters.md."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from quadarm.robots import hyarm


def _fixed_arm(payload_kg: float = 0.0) -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromXML(hyarm.arm_urdf())
    if payload_kg:
        fid = model.getFrameId(hyarm.EE_LINK)
        frame = model.frames[fid]
        jid = frame.parentJoint
        model.inertias[jid] = model.inertias[jid] + pin.Inertia(
            payload_kg, frame.placement.translation, np.zeros((3, 3))
        )
    return model, model.createData()


def test_arm_mass() -> None:
    model, _ = _fixed_arm()
    assert sum(i.mass for i in model.inertias) == pytest.approx(13.0, abs=0.01)


def test_reach_and_segment_lengths() -> None:
    model, data = _fixed_arm()
    q = np.zeros(model.nq)
    pin.framesForwardKinematics(model, data, q)
    sfe = data.oMi[model.getJointId("arm_sfe")].translation
    efe = data.oMi[model.getJointId("arm_efe")].translation
    wfe = data.oMi[model.getJointId("arm_wfe")].translation
    assert np.linalg.norm(efe - sfe) == pytest.approx(0.416, abs=1e-3)
    assert np.linalg.norm(wfe - efe) == pytest.approx(0.296, abs=2e-3)
    ee = data.oMf[model.getFrameId(hyarm.EE_LINK)].translation
    assert np.linalg.norm(ee - sfe) == pytest.approx(0.74, abs=0.01)


@pytest.mark.parametrize(("payload", "expected"), [(0.0, 43.0), (10.0, 116.0)])
def test_stretched_horizontal_sfe_gravity_torque(payload: float, expected: float) -> None:
    # Base upright (SAA axis vertical), all joints at zero: the arm lies stretched along x.
    model, data = _fixed_arm(payload)
    q = np.zeros(model.nq)
    pin.framesForwardKinematics(model, data, q)
    ee = data.oMf[model.getFrameId(hyarm.EE_LINK)].translation
    assert abs(ee[2] - data.oMi[model.getJointId("arm_sfe")].translation[2]) < 0.03  # horizontal
    tau = pin.computeGeneralizedGravity(model, data, q)
    sfe = model.idx_vs[model.getJointId("arm_sfe")]
    assert abs(tau[sfe]) == pytest.approx(expected, rel=0.05)
    assert abs(tau[sfe]) < 120.0  # within the SFE rating even with 10 kg
