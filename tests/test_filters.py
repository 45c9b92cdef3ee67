"""Butterworth low-pass filters and the filtered differentiator (quadarm.estimation.filters)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from quadarm.errors import ConfigError
from quadarm.estimation.filters import (
    ButterworthLowPass1,
    ButterworthLowPass2,
    DifferentiatorConfig,
    FilteredDifferentiator,
    LowPassConfig,
)

FS = 1000.0


@pytest.mark.parametrize("cutoff", [0.1, 1.0, 5.0, 50.0, 100.0, 400.0])
def test_first_order_coefficients_match_scipy(cutoff: float) -> None:
    f = ButterworthLowPass1(LowPassConfig(cutoff_hz=cutoff, fs_hz=FS))
    b, a = signal.butter(1, cutoff, btype="low", fs=FS)
    np.testing.assert_allclose(f.b, b, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(f.a, a, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("cutoff", [1.0, 20.0, 50.0, 100.0, 300.0])
def test_second_order_coefficients_match_scipy(cutoff: float) -> None:
    f = ButterworthLowPass2(LowPassConfig(cutoff_hz=cutoff, fs_hz=FS))
    b, a = signal.butter(2, cutoff, btype="low", fs=FS)
    np.testing.assert_allclose(f.b, b, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(f.a, a, rtol=1e-12, atol=1e-15)


def test_defaults_are_the_paper_payload_filter() -> None:
    f = ButterworthLowPass1()
    assert f.config.cutoff_hz == 1.0 and f.config.fs_hz == 1000.0
    b, a = signal.butter(1, 1.0, fs=1000.0)
    np.testing.assert_allclose(f.b, b, rtol=1e-12)
    np.testing.assert_allclose(f.a, a, rtol=1e-12)
    # -3 dB at the cutoff, unity DC gain
    assert abs(f.frequency_response(1.0)) == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    assert f.frequency_response(0.0) == pytest.approx(1.0)


@pytest.mark.parametrize("cls, order", [(ButterworthLowPass1, 1), (ButterworthLowPass2, 2)])
@pytest.mark.parametrize("cutoff", [1.0, 30.0])
def test_step_response_matches_lfilter(cls: type, order: int, cutoff: float) -> None:
    x = np.ones(2000)
    f = cls(LowPassConfig(cutoff_hz=cutoff, fs_hz=FS))
    f.reset(0.0)
    y = np.array([f.update(xi)[0] for xi in x])
    b, a = signal.butter(order, cutoff, fs=FS)
    # same recursion as lfilter (transposed direct form II)
    np.testing.assert_allclose(y, signal.lfilter(f.b, f.a, x), rtol=0, atol=1e-12)
    # and scipy's own design: exact to 1e-12 for order 1; for order 2 at 1 Hz the poles sit at
    # |z| = 0.9956 and last-bit differences of the designs accumulate to ~6e-12
    tol = 1e-12 if order == 1 else 1e-10
    np.testing.assert_allclose(y, signal.lfilter(b, a, x), rtol=0, atol=tol)


@pytest.mark.parametrize("cls, order", [(ButterworthLowPass1, 1), (ButterworthLowPass2, 2)])
def test_multichannel_random_input_matches_lfilter_per_channel(cls: type, order: int) -> None:
    rng = np.random.default_rng(3)
    x = rng.standard_normal((2000, 6)) * np.array([1, 10, 0.1, 5, 2, 0.5])
    f = cls(LowPassConfig(cutoff_hz=10.0, fs_hz=FS), n=6)
    y = np.array([f.update(xi) for xi in x])
    b, a = signal.butter(order, 10.0, fs=FS)
    np.testing.assert_allclose(y, signal.lfilter(b, a, x, axis=0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("cls", [ButterworthLowPass1, ButterworthLowPass2])
def test_reset_is_steady_state(cls: type) -> None:
    v = np.array([1.5, -2.0, 0.0, 3e3])
    f = cls(LowPassConfig(cutoff_hz=5.0), n=4)
    f.reset(v)
    for _ in range(50):
        y = f.update(v)
    np.testing.assert_allclose(y, v, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(f.output, v, rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("cls", [ButterworthLowPass1, ButterworthLowPass2])
def test_update_scalar_gives_the_same_bits(cls: type) -> None:
    """The float path and the array path: identical outputs and state, to the last bit."""
    x = np.random.default_rng(5).standard_normal(3000) * 4.0
    a, b = cls(LowPassConfig(cutoff_hz=1.0)), cls(LowPassConfig(cutoff_hz=1.0))
    a.reset(0.3)
    b.reset(0.3)
    ya = np.array([a.update(xi)[0] for xi in x])
    yb = np.array([b.update_scalar(float(xi)) for xi in x])
    assert np.array_equal(ya, yb) and np.array_equal(a._z, b._z)
    assert b.output[0] == yb[-1]
    with pytest.raises(ConfigError, match="one-channel"):
        cls(n=2).update_scalar(1.0)


def _numpy_biquad_step(b: np.ndarray, a: np.ndarray, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The recurrence as NumPy element-wise expressions (the filters' earlier implementation):
    the reference the compiled step must equal to the bit."""
    y = z[0] + b[0] * x
    if len(a) == 2:
        z[0] = x * b[1] - y * a[1]
    else:
        z[0] = z[1] + x * b[1] - y * a[1]
        z[1] = x * b[2] - y * a[2]
    return y


@pytest.mark.parametrize("cls", [ButterworthLowPass1, ButterworthLowPass2])
@pytest.mark.parametrize("n", [1, 24])
def test_compiled_step_gives_numpy_bits(cls: type, n: int) -> None:
    """The compiled update and differentiator against the NumPy expressions, to the last bit
    (state included), on inputs spanning 12 orders of magnitude."""
    rng = np.random.default_rng(11)
    x = rng.standard_normal((3000, n)) * 10.0 ** rng.uniform(-6, 6, (3000, n))
    f = cls(LowPassConfig(cutoff_hz=7.0), n=n)
    f.reset(0.25)
    z = f._z.copy()
    for xi in x:
        y_ref = _numpy_biquad_step(f.b, f.a, z, xi)
        assert np.array_equal(f.update(xi), y_ref)
    assert np.array_equal(f._z, z)
    assert np.array_equal(f.update(0.5), _numpy_biquad_step(f.b, f.a, z, np.full(n, 0.5)))

    order = 1 if cls is ButterworthLowPass1 else 2
    d = FilteredDifferentiator(DifferentiatorConfig(cutoff_hz=50.0, order=order), n=n)
    d.reset(x[0])
    q1, q2 = d._q1.copy(), d._q2.copy()
    fv, fa = d._vel_filter, d._acc_filter
    assert fv is not None and fa is not None
    zv, za = fv._z.copy(), fa._z.copy()
    inv_dt = 1.0 / d.dt
    for qk in np.cumsum(x, axis=0) * 1e-3:
        d1 = qk - q1
        vel = _numpy_biquad_step(fv.b, fv.a, zv, d1 * inv_dt)
        acc = _numpy_biquad_step(fa.b, fa.a, za, (d1 - (q1 - q2)) * (inv_dt * inv_dt))
        q2, q1 = q1, qk.copy()
        v, acc_c = d.update(qk)
        assert np.array_equal(v, vel) and np.array_equal(acc_c, acc)
    unfiltered = FilteredDifferentiator(DifferentiatorConfig(cutoff_hz=None), n=n)
    unfiltered.reset(0.0)
    v, acc_c = unfiltered.update(np.full(n, 2e-3))
    step = np.full(n, 2e-3)
    assert np.array_equal(v, step * inv_dt)
    assert np.array_equal(acc_c, step * (inv_dt * inv_dt))


def test_update_returns_a_copy() -> None:
    f = ButterworthLowPass1(n=2)
    y = f.update([1.0, 2.0])
    y[:] = 99.0
    assert np.all(f.output != 99.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"cutoff_hz": 0.0},
        {"cutoff_hz": -1.0},
        {"cutoff_hz": 500.0},
        {"cutoff_hz": 1.0, "fs_hz": 0.0},
        {"cutoff_hz": float("nan")},
    ],
)
def test_bad_lowpass_config_names_the_field(kwargs: dict[str, float]) -> None:
    with pytest.raises(ConfigError, match=r"cutoff_hz|fs_hz"):
        LowPassConfig(**kwargs)


def test_bad_differentiator_config() -> None:
    with pytest.raises(ConfigError, match="order"):
        DifferentiatorConfig(order=3)
    with pytest.raises(ConfigError, match="cutoff_hz"):
        DifferentiatorConfig(cutoff_hz=600.0)


# --- differentiator -------------------------------------------------------------------------


def _run_sine(cfg: DifferentiatorConfig, f_hz: float, amp: float, seconds: float) -> tuple:
    d = FilteredDifferentiator(cfg, n=2)
    w = 2 * math.pi * f_hz
    t = np.arange(int(seconds * cfg.fs_hz)) / cfg.fs_hz
    q = np.stack([amp * np.sin(w * t), -0.5 * amp * np.sin(w * t)], axis=1)
    d.reset(q[0], qd=np.array([amp * w, -0.5 * amp * w]))
    out = [d.update(qi) for qi in q]
    vel = np.array([o[0] for o in out])
    acc = np.array([o[1] for o in out])
    return d, t, w, vel, acc


@pytest.mark.parametrize("f_hz", [1.0, 2.0, 5.0])
@pytest.mark.parametrize(
    "cfg",
    [DifferentiatorConfig(), DifferentiatorConfig(order=1), DifferentiatorConfig(cutoff_hz=None)],
    ids=["default-2nd-50Hz", "1st-50Hz", "raw"],
)
def test_acceleration_of_a_sinusoid_converges_with_documented_lag(
    cfg: DifferentiatorConfig, f_hz: float
) -> None:
    amp = 0.3
    d, t, w, vel, acc = _run_sine(cfg, f_hz, amp, seconds=3.0)
    g2 = d.frequency_response(f_hz, 2)
    g1 = d.frequency_response(f_hz, 1)
    # steady state predicted by the exact discrete response
    acc_pred = -abs(g2) * amp * w**2 * np.sin(w * t + math.atan2(g2.imag, g2.real))
    vel_pred = abs(g1) * amp * w * np.cos(w * t + math.atan2(g1.imag, g1.real))
    late = t > 1.0  # transients (filter time constants of ms) are long gone
    scale_a, scale_v = amp * w**2, amp * w
    assert np.abs(acc[late, 0] - acc_pred[late]).max() < 1e-6 * scale_a
    assert np.abs(vel[late, 0] - vel_pred[late]).max() < 1e-6 * scale_v
    assert np.abs(acc[late, 1] + 0.5 * acc_pred[late]).max() < 1e-6 * scale_a
    # the documented lag: about 5.5 ms (2nd order, 50 Hz), 4.2 ms (1st order), 1 ms (raw),
    # nearly constant over 1–5 Hz; gain within 0.5 %
    expected_lag = {2: 5.47e-3, 1: 4.16e-3}[cfg.order] if cfg.cutoff_hz else 1.0e-3
    assert d.lag_s(f_hz) == pytest.approx(expected_lag, abs=0.05e-3)
    assert abs(g2) == pytest.approx(1.0, abs=5e-3)
    # and the estimate is close to the true acceleration shifted by that lag
    true_lagged = -amp * w**2 * np.sin(w * (t - d.lag_s(f_hz)))
    assert np.abs(acc[late, 0] - true_lagged[late]).max() < 6e-3 * scale_a


def test_raw_second_difference_is_exact_for_semi_implicit_euler() -> None:
    """On q_k = q_{k-1} + T v_k, v_k = v_{k-1} + T a_{k-1}: the estimate is a_{k-1} exactly."""
    rng = np.random.default_rng(0)
    dt = 1e-3
    d = FilteredDifferentiator(DifferentiatorConfig(cutoff_hz=None), n=3)
    q = rng.standard_normal(3)
    v = rng.standard_normal(3)
    d.reset(q, qd=v)
    for _ in range(100):
        a = rng.standard_normal(3) * 50
        v = v + dt * a
        q = q + dt * v
        vel, acc = d.update(q)
        np.testing.assert_allclose(acc, a, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(vel, v, rtol=1e-9, atol=1e-9)


def test_constant_velocity_after_reset_gives_zero_acceleration() -> None:
    d = FilteredDifferentiator(n=2)
    q0 = np.array([0.1, -0.2])
    v0 = np.array([0.5, 1.0])
    d.reset(q0, qd=v0)
    for k in range(1, 200):
        vel, acc = d.update(q0 + v0 * k * 1e-3)
    np.testing.assert_allclose(vel, v0, atol=1e-9)
    np.testing.assert_allclose(acc, 0.0, atol=1e-6)
    np.testing.assert_allclose(d.velocity, v0, atol=1e-9)
