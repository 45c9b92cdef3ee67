"""CoM / base-orientation PD law (eqs. 3–4) against closed forms, and gain validation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quadarm.control.centroidal import CentroidalGains, desired_accelerations
from quadarm.control.so3 import exp_map, orientation_error
from quadarm.errors import ConfigError

Z = np.zeros(3)
I3 = np.eye(3)


def rot_z(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_defaults_are_critically_damped() -> None:
    g = CentroidalGains()
    assert g.kp_com == (100.0, 100.0, 100.0)
    assert g.kd_com == (20.0, 20.0, 20.0)
    for kp, kd in ((g.kp_com, g.kd_com), (g.kp_base, g.kd_base)):
        omega = np.sqrt(np.array(kp))
        np.testing.assert_allclose(np.array(kd) / (2.0 * omega), 1.0)  # ζ = 1


def test_position_error_only_gives_kp_times_error() -> None:
    g = CentroidalGains(kp_com=(50.0, 60.0, 70.0), kd_com=(1.0, 2.0, 3.0))
    x_des = np.array([0.1, -0.2, 0.55])
    x = np.array([0.08, -0.15, 0.6])
    xd = np.array([0.3, -0.1, 0.2])  # equal desired and actual velocity: ė = 0
    xdd, wd = desired_accelerations(g, x_des, x, xd, xd, I3, I3, Z, Z)
    np.testing.assert_array_equal(xdd, np.array([50.0, 60.0, 70.0]) * (x_des - x))
    np.testing.assert_array_equal(wd, Z)


def test_velocity_error_only_gives_kd_times_error() -> None:
    g = CentroidalGains(kd_com=7.0, kd_base=(3.0, 4.0, 5.0))
    x = np.array([0.0, 0.0, 0.6])
    xd_des, xd = np.array([0.2, 0.0, 0.0]), np.array([0.1, 0.1, -0.1])
    w_des, w = np.array([0.0, 0.1, 0.3]), np.array([0.2, 0.0, 0.0])
    xdd, wd = desired_accelerations(g, x, x, xd_des, xd, I3, I3, w_des, w)
    np.testing.assert_allclose(xdd, 7.0 * (xd_des - xd), atol=1e-15)
    np.testing.assert_allclose(wd, np.array([3.0, 4.0, 5.0]) * (w_des - w), atol=1e-15)


@pytest.mark.parametrize("theta", [-2.5, -0.1, 1e-8, 0.2, 1.0, 3.0])
def test_orientation_pd_closed_form(theta: float) -> None:
    kp_base = 80.0
    g = CentroidalGains(kp_base=kp_base)
    R = Rotation.from_euler("xyz", [0.1, -0.2, 0.7]).as_matrix()
    R_des = rot_z(theta) @ R  # desired = actual turned by θ about world z
    x = np.array([0.0, 0.0, 0.6])
    _, wd = desired_accelerations(g, x, x, Z, Z, R_des, R, Z, Z)
    np.testing.assert_allclose(wd, kp_base * np.array([0.0, 0.0, theta]), atol=1e-10)


def test_orientation_error_is_world_frame_about_any_axis() -> None:
    g = CentroidalGains(kp_base=(10.0, 20.0, 30.0))
    R = Rotation.from_euler("zyx", [1.0, 0.3, -0.4]).as_matrix()
    e = np.array([0.2, -0.1, 0.05])
    _, wd = desired_accelerations(g, Z, Z, Z, Z, exp_map(e) @ R, R, Z, Z)
    np.testing.assert_allclose(wd, np.array([10.0, 20.0, 30.0]) * e, atol=1e-12)


def test_feed_forward_terms_add() -> None:
    g = CentroidalGains()
    ff_x, ff_w = np.array([0.1, 0.2, 0.3]), np.array([-1.0, 0.5, 2.0])
    xdd, wd = desired_accelerations(g, Z, Z, Z, Z, I3, I3, Z, Z, xdd_com_ff=ff_x, wd_ff=ff_w)
    np.testing.assert_array_equal(xdd, ff_x)
    np.testing.assert_array_equal(wd, ff_w)
    # The feed-forward inputs are not modified in place.
    np.testing.assert_array_equal(ff_x, [0.1, 0.2, 0.3])


def test_accepts_lists_and_returns_fresh_arrays() -> None:
    g = CentroidalGains()
    xdd, wd = desired_accelerations(g, [0, 0, 1], [0, 0, 0.99], [0] * 3, [0] * 3, I3, I3, Z, Z)
    np.testing.assert_allclose(xdd, [0.0, 0.0, 1.0], atol=1e-12)
    assert xdd.dtype == np.float64 and wd.shape == (3,)


def test_from_frequency() -> None:
    g = CentroidalGains.from_frequency(omega_com=5.0, omega_base=8.0, zeta=0.7)
    assert g.kp_com == (25.0, 25.0, 25.0)
    assert g.kd_com == pytest.approx((7.0, 7.0, 7.0))
    assert g.kp_base == (64.0, 64.0, 64.0)


def test_gains_frozen_and_hashable() -> None:
    g = CentroidalGains(kp_com=(1.0, 2.0, 3.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.kp_com = 5.0  # type: ignore[misc]
    assert hash(g) == hash(CentroidalGains(kp_com=np.array([1.0, 2.0, 3.0])))  # type: ignore[arg-type]
    assert g == CentroidalGains(kp_com=[1.0, 2.0, 3.0])  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"kp_com": -1.0}, "kp_com[x]"),
        ({"kd_com": (1.0, 0.0, 1.0)}, "kd_com[y]"),
        ({"kp_base": float("nan")}, "kp_base[x]"),
        ({"kd_base": (1.0, 2.0)}, "kd_base"),
    ],
)
def test_gain_validation(kwargs: dict[str, object], needle: str) -> None:
    with pytest.raises(ConfigError) as exc:
        CentroidalGains(**kwargs)  # type: ignore[arg-type]
    assert needle in str(exc.value)


def test_compiled_law_gives_the_numpy_expressions_bits() -> None:
    """The one-call path of desired_accelerations against eqs. (3)–(4) as NumPy expressions
    (orientation_error for e(R_d Rᵀ)), to the last bit, on random states and gains."""
    rng = np.random.default_rng(2)
    for _ in range(2000):
        g = CentroidalGains(
            kp_com=tuple(rng.uniform(1, 900, 3)), kd_com=tuple(rng.uniform(1, 60, 3)),
            kp_base=tuple(rng.uniform(1, 900, 3)), kd_base=tuple(rng.uniform(1, 60, 3)),
        )  # fmt: skip
        x_d, x, xd_d, xd, w_d, w = rng.standard_normal((6, 3)) * 10.0 ** rng.uniform(-4, 1, (6, 1))
        R_d, R = exp_map(rng.standard_normal((2, 3)))
        xdd, wd = desired_accelerations(g, x_d, x, xd_d, xd, R_d, R, w_d, w)
        e_R = orientation_error(R_d, R)
        assert np.array_equal(xdd, g._kp_com * (x_d - x) + g._kd_com * (xd_d - xd))
        assert np.array_equal(wd, g._kp_base * e_R + g._kd_base * (w_d - w))
