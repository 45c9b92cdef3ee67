"""Payload estimation, eq. (20): static poses, a point mass at the end effector (Pinocchio)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pinocchio as pin
import pytest

from quadarm.errors import ConfigError
from quadarm.estimation.payload import (
    RATED_PAYLOAD_KG,
    PayloadConfig,
    PayloadEstimate,
    PayloadEstimator,
    _damping_sq,
    _sigma_min6,
    _wrench6,
)
from quadarm.robots.hyarm import EE_LINK, arm_urdf

G = 9.81
FS = 1000
SETTLE_TICKS = 5 * FS  # 5 s at 1 kHz

POSES_REGULAR = {
    "elbow_bent": np.array([-0.5, 0.3, -0.8, 1.2, 0.3, 0.5]),
    "reach_down": np.array([0.2, -0.3, -0.5, 1.8, -1.0, 1.0]),
    "side": np.array([-1.2, 0.6, -1.2, 0.8, 0.9, -0.3]),
}
POSES_SINGULAR = {
    "stretched_zero": np.zeros(6),  # EFE = 0: arm fully stretched (and wrist aligned)
    "stretched": np.array([-0.5, 0.3, -0.8, 0.0, 0.3, 0.5]),
    "almost_stretched": np.array([-0.5, 0.3, -0.8, 0.02, 0.3, 0.5]),
    "wrist_aligned": np.array([-0.5, 0.3, -0.8, 1.2, 0.0, 0.0]),  # WR = WFE = 0
}
#: Arm base upright, and upside down (rotation of 180° about x, the elbow-up mount).
ROTATIONS = {"upright": np.eye(3), "upside_down": np.diag([1.0, -1.0, -1.0])}


@pytest.fixture(scope="module")
def base_model() -> pin.Model:
    return pin.buildModelFromXML(arm_urdf())


class StaticArm:
    """τ_ID from the model without payload, τ_meas from a copy with the point mass at the EE.

    Both models get gravity expressed in the arm-base frame, ``R_bwᵀ (0, 0, −g)``.
    """

    def __init__(self, model: pin.Model, mass: float, R_bw: np.ndarray) -> None:
        g_base = R_bw.T @ np.array([0.0, 0.0, -G])
        self.m0 = model.copy()
        self.m1 = model.copy()
        for m in (self.m0, self.m1):
            m.gravity = pin.Motion(g_base, np.zeros(3))
        self.fid = self.m0.getFrameId(EE_LINK)
        frame = self.m0.frames[self.fid]
        wfe = frame.parentJoint  # the EE frame hangs on the WFE joint
        lever = frame.placement.translation.copy()  # EE point in the WFE joint frame
        self.m1.inertias[wfe] = self.m1.inertias[wfe] + pin.Inertia(mass, lever, np.zeros((3, 3)))
        self.d0 = self.m0.createData()
        self.d1 = self.m1.createData()
        self.R = R_bw

    def signals(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(J_ee_B, τ_ID, τ_meas) at rest in pose ``q``."""
        z = np.zeros(6)
        tau_id = pin.rnea(self.m0, self.d0, q, z, z).copy()
        tau_meas = pin.rnea(self.m1, self.d1, q, z, z).copy()
        pin.computeJointJacobians(self.m0, self.d0, q)
        pin.updateFramePlacements(self.m0, self.d0)
        J = pin.getFrameJacobian(self.m0, self.d0, self.fid, pin.LOCAL_WORLD_ALIGNED).copy()
        return J, tau_id, tau_meas


def _settle(
    est: PayloadEstimator,
    arm: StaticArm,
    q: np.ndarray,
    ticks: int = SETTLE_TICKS,
    noise_nm: float = 0.0,
) -> PayloadEstimate:
    J, tau_id, tau_meas = arm.signals(q)
    rng = np.random.default_rng(0)
    r = None
    for _ in range(ticks):
        tm = tau_meas + noise_nm * rng.standard_normal(6) if noise_nm else tau_meas
        r = est.update(J, tau_id, tm, arm.R)
    assert r is not None
    return r


@pytest.mark.parametrize("rot", list(ROTATIONS))
@pytest.mark.parametrize("pose", list(POSES_REGULAR))
@pytest.mark.parametrize("mass", [0.0, 0.5, 2.0, 5.0, 10.0])
def test_regular_pose_estimate_within_2_percent(
    base_model: pin.Model, mass: float, pose: str, rot: str
) -> None:
    arm = StaticArm(base_model, mass, ROTATIONS[rot])
    r = _settle(PayloadEstimator(), arm, POSES_REGULAR[pose])
    assert not r.near_singular
    assert r.mass_kg == pytest.approx(mass, rel=0.02, abs=1e-6)
    # the exact inverse is used: the raw value is exact, and the wrench is the weight
    assert r.raw_mass_kg == pytest.approx(mass, rel=1e-6, abs=1e-6)
    np.testing.assert_allclose(r.wrench_W, [0, 0, -mass * G, 0, 0, 0], atol=1e-6 + 1e-6 * mass)


@pytest.mark.parametrize("rot", list(ROTATIONS))
def test_sign_convention_positive_mass(base_model: pin.Model, rot: str) -> None:
    """With τ = Mq̈ + h, the held payload raises the measured torque: τ_meas − τ_ID = Jᵀ(m g_up).

    So J⁻ᵀ(τ_ID − τ_meas) (the paper's wrench) is the weight on the arm, F_z = −m g, and
    m_p = −F_z/g > 0. Forgetting the base rotation for the upside-down base flips the sign.
    """
    arm = StaticArm(base_model, 5.0, ROTATIONS[rot])
    J, tau_id, tau_meas = arm.signals(POSES_REGULAR["elbow_bent"])
    F_B = np.linalg.solve(J.T, tau_id - tau_meas)
    F_W = np.r_[arm.R @ F_B[:3], arm.R @ F_B[3:]]
    assert F_W[2] == pytest.approx(-5.0 * G, rel=1e-9)
    r = PayloadEstimator().update(J, tau_id, tau_meas, arm.R)
    assert r.raw_mass_kg == pytest.approx(5.0, rel=1e-9)
    wrong = PayloadEstimator().update(J, tau_id, tau_meas, np.eye(3))
    expected_wrong = 5.0 if rot == "upright" else -5.0
    assert wrong.raw_mass_kg == pytest.approx(expected_wrong, rel=1e-9)


@pytest.mark.parametrize("rot", list(ROTATIONS))
@pytest.mark.parametrize("pose", list(POSES_SINGULAR))
def test_singular_pose_is_flagged_and_reasonable(
    base_model: pin.Model, pose: str, rot: str
) -> None:
    """Damped least squares: finite, flagged, and biased low by the weight's share along the
    lost direction (measured 4.60–4.98 kg of 5 kg in the poses here)."""
    mass = 5.0
    arm = StaticArm(base_model, mass, ROTATIONS[rot])
    r = _settle(PayloadEstimator(), arm, POSES_SINGULAR[pose])
    assert r.near_singular
    assert r.sigma_min < PayloadConfig().sigma_threshold
    assert np.all(np.isfinite(r.wrench_W)) and math.isfinite(r.mass_kg)
    assert 0.85 * mass <= r.mass_kg <= 1.01 * mass


def test_force_mode_survives_wrist_singularity(base_model: pin.Model) -> None:
    """The point-mass structure (force only, 3×6 least squares) ignores the wrist singularity."""
    arm = StaticArm(base_model, 5.0, ROTATIONS["upside_down"])
    q = POSES_SINGULAR["wrist_aligned"]
    wrench = _settle(PayloadEstimator(), arm, q)
    force = _settle(PayloadEstimator(PayloadConfig(mode="force")), arm, q)
    assert wrench.near_singular and not force.near_singular
    assert force.mass_kg == pytest.approx(5.0, rel=1e-6)
    # at the elbow singularity the force mode is flagged too, but closer than the wrench mode
    q = POSES_SINGULAR["stretched"]
    wrench = _settle(PayloadEstimator(), arm, q)
    force = _settle(PayloadEstimator(PayloadConfig(mode="force")), arm, q)
    assert force.near_singular
    assert abs(force.mass_kg - 5.0) < abs(wrench.mass_kg - 5.0)


def test_exact_singularity_does_not_crash(base_model: pin.Model) -> None:
    """σ_min = 0 to machine precision (stretched, wrist aligned): damping is λ_max."""
    arm = StaticArm(base_model, 2.0, np.eye(3))
    J, tau_id, tau_meas = arm.signals(np.zeros(6))
    r = PayloadEstimator().update(J, tau_id, tau_meas, np.eye(3))
    assert r.sigma_min < 1e-12 and r.near_singular
    assert math.isfinite(r.raw_mass_kg)


def test_filter_is_first_order_1hz(base_model: pin.Model) -> None:
    """Payload attached at t = 0 (filter at 0 kg): the estimate rises as 1 − e^{−2π f_c t}."""
    arm = StaticArm(base_model, 5.0, np.eye(3))
    est = PayloadEstimator()
    J, tau_id, tau_meas = arm.signals(POSES_REGULAR["elbow_bent"])
    out = np.array([est.update(J, tau_id, tau_meas, arm.R).mass_kg for _ in range(3000)])
    tau_c = 1 / (2 * math.pi * 1.0)
    k = round(tau_c * FS)
    assert out[k] == pytest.approx(5.0 * (1 - math.exp(-1)), rel=0.01)
    assert out[-1] == pytest.approx(5.0, rel=1e-6)
    assert est.mass_kg == pytest.approx(out[-1])


def test_noisy_torques_still_within_2_percent(base_model: pin.Model) -> None:
    """0.2 N·m torque-sensor noise (the plant's default): the 1 Hz filter averages it out."""
    arm = StaticArm(base_model, 5.0, ROTATIONS["upside_down"])
    est = PayloadEstimator()
    J, tau_id, tau_meas = arm.signals(POSES_REGULAR["elbow_bent"])
    rng = np.random.default_rng(1)
    masses = []
    for _ in range(SETTLE_TICKS):
        r = est.update(J, tau_id, tau_meas + 0.2 * rng.standard_normal(6), arm.R)
        masses.append(r.mass_kg)
    late = np.array(masses[-1000:])
    assert np.abs(late - 5.0).max() < 0.02 * 5.0


def test_hold_when_singular_freezes_the_filter(base_model: pin.Model) -> None:
    arm = StaticArm(base_model, 5.0, np.eye(3))
    est = PayloadEstimator(PayloadConfig(hold_when_singular=True))
    est.reset(3.0)
    r = _settle(est, arm, POSES_SINGULAR["stretched"], ticks=100)
    assert r.near_singular and r.mass_kg == pytest.approx(3.0)
    assert r.raw_mass_kg != pytest.approx(3.0)


def test_over_rated_is_reported_not_clamped(base_model: pin.Model) -> None:
    arm = StaticArm(base_model, 12.0, np.eye(3))
    est = PayloadEstimator()
    assert est.rated_payload_kg == RATED_PAYLOAD_KG == 10.0
    r = _settle(est, arm, POSES_REGULAR["side"])
    assert r.mass_kg == pytest.approx(12.0, rel=1e-3)
    assert r.exceeds_rated


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"cutoff_hz": 0.0}, "cutoff_hz"),
        ({"gravity": 0.0}, "gravity"),
        ({"sigma_threshold": -1.0}, "sigma_threshold"),
        ({"damping_max": 0.0}, "damping_max"),
        ({"mode": "torque"}, "mode"),
        ({"rated_payload_kg": 0.0}, "rated_payload_kg"),
    ],
)
def test_bad_config_names_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        PayloadConfig(**kwargs)  # type: ignore[arg-type]


def test_bad_shapes_are_refused() -> None:
    est = PayloadEstimator()
    with pytest.raises(ConfigError, match="J_ee_B"):
        est.update(np.eye(5), np.zeros(6), np.zeros(6), np.eye(3))
    with pytest.raises(ConfigError, match="R_base_to_world"):
        est.update(np.eye(6), np.zeros(6), np.zeros(6), np.eye(4))


@pytest.mark.parametrize("pose", [*POSES_REGULAR, *POSES_SINGULAR])
def test_compiled_wrench_matches_numpy(base_model: pin.Model, pose: str) -> None:
    """The compiled 6×6 branch against the NumPy one (``compiled=False``), regular and
    singular poses (damped there), over noisy torques: the same wrench, σ_min and flag."""
    q = {**POSES_REGULAR, **POSES_SINGULAR}[pose]
    arm = StaticArm(base_model, 5.0, ROTATIONS["upside_down"])
    J, tau_id, tau_meas = arm.signals(q)
    fast, ref = PayloadEstimator(), PayloadEstimator(compiled=False)
    rng = np.random.default_rng(1)
    for _ in range(20):
        tm = tau_meas + 0.5 * rng.standard_normal(6)
        a, b = fast.update(J, tau_id, tm, arm.R), ref.update(J, tau_id, tm, arm.R)
        np.testing.assert_allclose(a.wrench_W, b.wrench_W, rtol=1e-9, atol=1e-9)
        assert a.sigma_min == pytest.approx(b.sigma_min, rel=1e-9, abs=1e-12)
        assert a.near_singular == b.near_singular
        assert a.mass_kg == pytest.approx(b.mass_kg, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("pose", [*POSES_REGULAR, *POSES_SINGULAR])
def test_world_jacobian_path_matches_update(base_model: pin.Model, pose: str) -> None:
    """update_world (the running robot's call: world-aligned Jacobian rows, the frame change,
    eq. 20 and the wrench's rotation in one compiled call) against update on the arm-base
    Jacobian computed with NumPy: the same Jacobian, wrench, σ_min, flag and filtered mass,
    tilted trunk, regular and singular poses."""
    q = {**POSES_REGULAR, **POSES_SINGULAR}[pose]
    c, s_ = math.cos(0.3), math.sin(0.3)
    R = ROTATIONS["upside_down"] @ np.array([[c, 0.0, s_], [0.0, 1.0, 0.0], [-s_, 0.0, c]])
    arm = StaticArm(base_model, 5.0, R)
    J_B, tau_id, tau_meas = arm.signals(q)
    J_W = np.ascontiguousarray(np.vstack([R @ J_B[:3], R @ J_B[3:]]))
    fast, ref = PayloadEstimator(), PayloadEstimator()
    rng = np.random.default_rng(4)
    J_out = np.empty((6, 6))
    for _ in range(20):
        tm = tau_meas + 0.5 * rng.standard_normal(6)
        a = fast.update_world(J_W[:3], J_W[3:], R, tau_id, tm, J_out)
        J_np = np.vstack([R.T @ J_W[:3], R.T @ J_W[3:]])
        b = ref.update(J_np, tau_id, tm, R)
        np.testing.assert_allclose(J_out, J_np, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(a.wrench_W, b.wrench_W, rtol=1e-12, atol=1e-12)
        assert a.sigma_min == pytest.approx(b.sigma_min, rel=1e-12, abs=1e-14)
        assert a.near_singular == b.near_singular
        assert a.mass_kg == pytest.approx(b.mass_kg, rel=1e-12, abs=1e-13)
        assert a.raw_mass_kg == pytest.approx(b.raw_mass_kg, rel=1e-12, abs=1e-13)
    # another mode takes update's own path, with the same Jacobian handed back
    force = PayloadEstimator(PayloadConfig(mode="force"))
    est = force.update_world(J_W[:3], J_W[3:], R, tau_id, tau_meas, J_out)
    np.testing.assert_allclose(J_out, np.vstack([R.T @ J_W[:3], R.T @ J_W[3:]]), rtol=1e-13)
    assert est.mass_kg == pytest.approx(
        PayloadEstimator(PayloadConfig(mode="force")).update(J_out, tau_id, tau_meas, R).mass_kg
    )


@nb.njit(cache=False)
def _wrench6_unscreened(J, dtau, sigma_threshold, damping_max, out):  # type: ignore[no-untyped-def]
    """_wrench6 as it was before its screen: σ_min from eigvalsh at every call."""
    JJt = J @ J.T
    sigma_min = math.sqrt(max(np.linalg.eigvalsh(JJt)[0], 0.0))
    lam2 = _damping_sq(sigma_min, sigma_threshold, damping_max)
    if lam2 == 0.0:
        out[:] = np.linalg.solve(np.ascontiguousarray(J.T), dtau)
    else:
        for i in range(6):
            JJt[i, i] += lam2
        out[:] = np.linalg.solve(JJt, J @ dtau)
    return sigma_min


def test_cholesky_screen_changes_no_bit() -> None:
    """_wrench6's Cholesky screen against eigvalsh at every call: the same wrench bits, and
    where it screens (NaN) the unscreened σ_min is at least σ_0 and _sigma_min6 gives its
    bits. Jacobians whose σ_min lies on both sides of σ_0 and within 1e-12 of it (the screen's
    margin band), and a σ_0 of 0."""
    rng = np.random.default_rng(7)
    screened = computed = 0
    for k in range(400):
        U, _, Vt = np.linalg.svd(rng.standard_normal((6, 6)))
        sv = rng.uniform(0.3, 1.9, 6)
        s0 = 0.02
        sv[-1] = s0 * (1.0 + rng.choice([-0.5, -1e-9, -1e-13, 0.0, 1e-13, 1e-9, 1e-6, 0.5, 20.0]))
        J = np.ascontiguousarray(U @ np.diag(sv) @ Vt)
        dtau = rng.standard_normal(6)
        thr = 0.0 if k % 50 == 0 else s0
        a, b = np.empty(6), np.empty(6)
        sa = _wrench6(J, dtau, thr, 0.02, a)
        sb = _wrench6_unscreened(J, dtau, thr, 0.02, b)
        assert a.tobytes() == b.tobytes(), (k, sv[-1])
        if sa != sa:
            screened += 1
            assert sb >= thr
            assert _sigma_min6(J) == sb
        else:
            computed += 1
            assert sa == sb
    assert screened > 50 and computed > 50  # both branches were taken
