"""SO(3) helpers: exp/log round trips over the whole angle range, closed forms, batching."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from quadarm.control.so3 import exp_map, log_map, orientation_error, skew, vee

AXES = [
    (1.0, 0.0, 0.0),
    (0.0, 1.0, 0.0),
    (0.0, 0.0, 1.0),
    (1.0, 1.0, 1.0),
    (1.0, -2.0, 0.5),
    (-0.3, 0.1, -0.9),
]


def unit(v: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    return a / np.linalg.norm(a)


def rot_z(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_x(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def assert_rotation(R: np.ndarray) -> None:
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def test_skew_and_vee() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(2, 3))
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(skew(a), -skew(a).T)
    np.testing.assert_allclose(vee(skew(a)), a)
    batch = rng.normal(size=(4, 5, 3))
    assert skew(batch).shape == (4, 5, 3, 3)
    np.testing.assert_allclose(vee(skew(batch)), batch)


@settings(max_examples=200, deadline=None)
@given(
    axis=st.tuples(*[st.floats(-1.0, 1.0) for _ in range(3)]).filter(
        lambda v: float(np.linalg.norm(v)) > 1e-3
    ),
    theta=st.floats(0.0, np.pi - 1e-6),
)
def test_round_trip_random(axis: tuple[float, float, float], theta: float) -> None:
    w = theta * unit(axis)
    R = exp_map(w)
    assert_rotation(R)
    np.testing.assert_allclose(log_map(R), w, atol=1e-9)
    np.testing.assert_allclose(exp_map(log_map(R)), R, atol=1e-12)
    # Independent reference.
    np.testing.assert_allclose(R, Rotation.from_rotvec(w).as_matrix(), atol=1e-12)


def test_random_rotations_match_scipy() -> None:
    Rs = Rotation.random(500, random_state=1).as_matrix()
    w = log_map(Rs)
    assert np.all(np.linalg.norm(w, axis=-1) <= np.pi + 1e-12)
    np.testing.assert_allclose(exp_map(w), Rs, atol=1e-12)
    ref = Rotation.from_matrix(Rs).as_rotvec()
    np.testing.assert_allclose(w, ref, atol=1e-9)


@pytest.mark.parametrize("theta", [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-4, 1.0001e-4, 1e-3])
@pytest.mark.parametrize("axis", AXES)
def test_small_angles(theta: float, axis: tuple[float, float, float]) -> None:
    w = theta * unit(axis)
    R = exp_map(w)
    assert_rotation(R)
    # Relative accuracy must hold down to tiny angles (no 0/0, no cancellation).
    np.testing.assert_allclose(log_map(R), w, rtol=1e-9, atol=1e-300)
    np.testing.assert_allclose(log_map(R[None])[0], w, rtol=1e-9, atol=1e-300)


def test_small_angle_exp_first_order() -> None:
    w = np.array([1e-9, -2e-9, 3e-9])
    np.testing.assert_allclose(exp_map(w), np.eye(3) + skew(w), atol=1e-17)


@pytest.mark.parametrize("axis", AXES)
def test_near_pi(axis: tuple[float, float, float]) -> None:
    theta = np.pi - 1e-6
    w = theta * unit(axis)
    R = exp_map(w)
    np.testing.assert_allclose(log_map(R), w, atol=1e-9)
    np.testing.assert_allclose(log_map(R[None])[0], w, atol=1e-9)


@pytest.mark.parametrize("axis", AXES)
def test_exactly_pi(axis: tuple[float, float, float]) -> None:
    u = unit(axis)
    R = 2.0 * np.outer(u, u) - np.eye(3)  # rotation by π about u, built without exp_map
    for w in (log_map(R), log_map(R[None])[0]):
        assert np.linalg.norm(w) == pytest.approx(np.pi, abs=1e-12)
        # ±π u are the same rotation; the axis must be right.
        assert min(np.linalg.norm(w - np.pi * u), np.linalg.norm(w + np.pi * u)) < 1e-9
        np.testing.assert_allclose(exp_map(w), R, atol=1e-12)


@pytest.mark.parametrize("theta", [-3.0, -1.0, -1e-7, 0.0, 0.3, 1.5, 3.0, np.pi - 1e-9])
def test_closed_form_axis_rotations(theta: float) -> None:
    np.testing.assert_allclose(log_map(rot_z(theta)), [0.0, 0.0, theta], atol=1e-12)
    np.testing.assert_allclose(log_map(rot_x(theta)), [theta, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(exp_map([0.0, 0.0, theta]), rot_z(theta), atol=1e-15)


def test_batch_matches_single() -> None:
    rng = np.random.default_rng(2)
    scales = rng.choice([1e-10, 1e-5, 1.0, np.pi - 1e-7], size=(300, 1))
    dirs = rng.normal(size=(300, 3))
    W = dirs / np.linalg.norm(dirs, axis=1, keepdims=True) * scales
    Rb = exp_map(W)
    assert Rb.shape == (300, 3, 3)
    np.testing.assert_allclose(Rb, np.array([exp_map(w) for w in W]), atol=1e-15)
    wb = log_map(Rb)
    np.testing.assert_allclose(wb, np.array([log_map(R) for R in Rb]), atol=1e-14)
    np.testing.assert_allclose(wb, W, atol=1e-9)
    assert log_map(Rb.reshape(30, 10, 3, 3)).shape == (30, 10, 3)


def test_orientation_error_world_frame() -> None:
    rng = np.random.default_rng(3)
    R = Rotation.random(random_state=4).as_matrix()
    e = rng.normal(size=3)
    e *= 0.7 / np.linalg.norm(e)
    R_des = exp_map(e) @ R  # rotate the actual orientation by e about world axes
    np.testing.assert_allclose(orientation_error(R_des, R), e, atol=1e-12)
    np.testing.assert_allclose(orientation_error(R, R), np.zeros(3), atol=1e-15)


def test_bad_shapes() -> None:
    with pytest.raises(ValueError, match="3, 3"):
        log_map(np.eye(4))
    with pytest.raises(ValueError, match="3"):
        skew([1.0, 2.0])


def _float_log_map(R: np.ndarray) -> np.ndarray:
    """The log map on Python floats (quadarm's earlier single-matrix path): the reference."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    d21, d02, d10 = r21 - r12, r02 - r20, r10 - r01
    s01, s02, s12 = r01 + r10, r02 + r20, r12 + r21
    m00 = 1.0 + r00 + r11 + r22
    m11 = 1.0 + r00 - r11 - r22
    m22 = 1.0 - r00 + r11 - r22
    m33 = 1.0 - r00 - r11 + r22
    # Shepperd: the column of M = 4 q qᵀ with the largest diagonal entry (see log_map).
    mx = max(m00, m11, m22, m33)
    if mx == m00:
        qw, qx, qy, qz = m00, d21, d02, d10
    elif mx == m11:
        qw, qx, qy, qz = d21, m11, s01, s02
    elif mx == m22:
        qw, qx, qy, qz = d02, s01, m22, s12
    else:
        qw, qx, qy, qz = d10, s02, s12, m33
    if qw < 0.0:
        qw, qx, qy, qz = -qw, -qx, -qy, -qz
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    s = math.sqrt(qx * qx + qy * qy + qz * qz)
    if s < 1e-8:
        w_ = max(qw, 0.5)
        factor = 2.0 / w_ * (1.0 - s * s / (3.0 * w_ * w_))
    else:
        factor = 2.0 * math.atan2(s, qw) / s
    return np.array([factor * qx, factor * qy, factor * qz])


def test_compiled_log_map_gives_the_float_paths_bits() -> None:
    """log_map_into (compiled; what log_map runs on one matrix) against the Python-float path
    to the last bit: random rotations, angles near 0 (the series branch) and near π (every
    Shepperd column)."""
    from quadarm.control.so3 import exp_map, log_map_into

    rng = np.random.default_rng(8)
    axes = rng.standard_normal((3000, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([
        rng.uniform(0.0, np.pi, 1000), 10.0 ** rng.uniform(-12, -3, 1000),
        np.pi - 10.0 ** rng.uniform(-12, -1, 1000),
    ])  # fmt: skip
    out = np.empty(3)
    for R in exp_map(axes * angles[:, None]):
        R = R + rng.standard_normal((3, 3)) * 1e-12  # slightly non-orthonormal, as measured
        log_map_into(R, out)
        assert np.array_equal(out, _float_log_map(R))
        assert np.array_equal(log_map(R), out)


def test_cross3_and_cross_rows_are_numpys_bits() -> None:
    """cross3 and cross_rows against np.cross, to the bit, over magnitudes 1e-5 … 1e5."""
    from quadarm.control.so3 import cross3, cross_rows

    rng = np.random.default_rng(11)
    a = rng.standard_normal((4000, 3)) * 10.0 ** rng.integers(-5, 6, (4000, 1))
    b = rng.standard_normal((4000, 3)) * 10.0 ** rng.integers(-5, 6, (4000, 1))
    np.testing.assert_array_equal(cross_rows(a, b), np.cross(a, b))
    np.testing.assert_array_equal(cross_rows(a[:1], b), np.cross(a[:1], b))
    for x, y in zip(a[:500], b[:500], strict=True):
        np.testing.assert_array_equal(cross3(x, y), np.cross(x, y))
