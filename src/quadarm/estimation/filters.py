"""Discrete low-pass filters and a filtered differentiator, vectorised over channels.

All filters run at a fixed sample rate ``fs_hz`` (1 kHz, the control loop of the paper) and
process one sample of ``n`` channels per :meth:`update` call, without Python loops over
channels. They are implemented in transposed direct form II, the form that
``scipy.signal.lfilter`` uses, so their outputs match ``lfilter`` to rounding. One sample of
every channel is one compiled (Numba) call: the recurrence's few multiply-adds per channel,
each the IEEE operation NumPy's element-wise expression does, in its order (Numba compiles
without fast-math: no reassociation, no fused multiply-add), so the bits are NumPy's
(tests/test_filters.py); the NumPy expressions cost ≈ 16 µs a call in the 1 kHz loop.

* :class:`ButterworthLowPass1` — first-order Butterworth (the paper's 1 Hz payload filter,
  Section VI-C).
* :class:`ButterworthLowPass2` — second-order Butterworth.
* :class:`FilteredDifferentiator` — joint velocity and acceleration from encoder positions
  (backward differences followed by a Butterworth low-pass) for the time-delay controller,
  eqs. (17)–(19).

Both Butterworth designs use the bilinear transform with prewarping at the cutoff, i.e. they
are identical to ``scipy.signal.butter(order, cutoff_hz, btype="low", fs=fs_hz)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from quadarm.errors import ConfigError, check_positive

FloatArray = NDArray[np.float64]

#: Largest cutoff accepted, as a fraction of the sample rate (Nyquist is 0.5).
MAX_CUTOFF_FRACTION = 0.45


def _check_cutoff(name: str, cutoff_hz: float, fs_hz: float) -> None:
    check_positive("fs_hz", fs_hz, "Hz")
    high = MAX_CUTOFF_FRACTION * fs_hz
    if not (0.0 < cutoff_hz <= high):
        raise ConfigError(
            f"{name}={cutoff_hz!r} Hz is out of range; valid: 0 < {name} <= {high:g} Hz "
            f"({MAX_CUTOFF_FRACTION} · fs_hz, fs_hz={fs_hz:g} Hz)"
        )


@dataclass(frozen=True)
class LowPassConfig:
    """Butterworth low-pass settings.

    Attributes:
        cutoff_hz: -3 dB cutoff frequency [Hz]; default 1 Hz, the paper's payload filter.
        fs_hz: sample rate [Hz]; default 1 kHz, the control loop rate.
    """

    cutoff_hz: float = 1.0
    fs_hz: float = 1000.0

    def __post_init__(self) -> None:
        _check_cutoff("cutoff_hz", self.cutoff_hz, self.fs_hz)


def _prewarped(cutoff_hz: float, fs_hz: float) -> float:
    """Prewarped analog cutoff of the bilinear transform, ``K = tan(π f_c / f_s)`` [-]."""
    return math.tan(math.pi * cutoff_hz / fs_hz)


def butter1_coefficients(cutoff_hz: float, fs_hz: float) -> tuple[FloatArray, FloatArray]:
    """(b, a) of the first-order Butterworth low-pass, as ``scipy.signal.butter(1, …)``.

    ``H(s) = 1/(1 + s/ω_c)`` mapped with ``s = (2/T)(1 − z⁻¹)/(1 + z⁻¹)`` and prewarping:
    ``b = K/(1+K) [1, 1]``, ``a = [1, (K−1)/(K+1)]`` with ``K = tan(π f_c/f_s)``.
    """
    _check_cutoff("cutoff_hz", cutoff_hz, fs_hz)
    k = _prewarped(cutoff_hz, fs_hz)
    g = k / (1.0 + k)
    return np.array([g, g]), np.array([1.0, (k - 1.0) / (k + 1.0)])


def butter2_coefficients(cutoff_hz: float, fs_hz: float) -> tuple[FloatArray, FloatArray]:
    """(b, a) of the second-order Butterworth low-pass, as ``scipy.signal.butter(2, …)``.

    ``H(s) = 1/(1 + √2 s/ω_c + (s/ω_c)²)`` through the prewarped bilinear transform.
    """
    _check_cutoff("cutoff_hz", cutoff_hz, fs_hz)
    k = _prewarped(cutoff_hz, fs_hz)
    k2 = k * k
    r2 = math.sqrt(2.0)
    norm = 1.0 / (1.0 + r2 * k + k2)
    b0 = k2 * norm
    b = np.array([b0, 2.0 * b0, b0])
    a = np.array([1.0, 2.0 * (k2 - 1.0) * norm, (1.0 - r2 * k + k2) * norm])
    return b, a


def _freq_response(b: FloatArray, a: FloatArray, f_hz: float, fs_hz: float) -> complex:
    """``H(e^{jωT}) = Σ b_i z⁻ⁱ / Σ a_i z⁻ⁱ`` at ``f_hz`` [Hz] (complex, dimensionless)."""
    zinv = complex(math.cos(2 * math.pi * f_hz / fs_hz), -math.sin(2 * math.pi * f_hz / fs_hz))
    num = sum(complex(bi) * zinv**i for i, bi in enumerate(b))
    den = sum(complex(ai) * zinv**i for i, ai in enumerate(a))
    return num / den


@nb.njit(cache=True)
def _iir_channel(x: float, c: np.ndarray, z: np.ndarray, i: int) -> float:
    """One sample of channel ``i`` of a DF-II-T filter of order ``z.shape[0]`` (1 or 2) with
    coefficients ``c = (b0, b1[, b2], a0, a1[, a2])``; updates the state ``z[:, i]``."""
    y = z[0, i] + c[0] * x
    if z.shape[0] == 1:  # b0, b1, a0, a1
        z[0, i] = x * c[1] - y * c[3]
    else:  # b0, b1, b2, a0, a1, a2
        z[0, i] = z[1, i] + x * c[1] - y * c[4]
        z[1, i] = x * c[2] - y * c[5]
    return y


@nb.njit(cache=True)
def _iir_step(x: np.ndarray, c: np.ndarray, z: np.ndarray, y: np.ndarray) -> None:
    """:meth:`_Biquad.update` of every channel: input ``x`` (n,), output into ``y`` (n,)."""
    for i in range(y.shape[0]):
        y[i] = _iir_channel(x[i], c, z, i)


@nb.njit(cache=True)
def _diff_step(
    q: np.ndarray,
    q1: np.ndarray,
    q2: np.ndarray,
    inv_dt: float,
    inv_dt2: float,
    cv: np.ndarray,
    zv: np.ndarray,
    yv: np.ndarray,
    ca: np.ndarray,
    za: np.ndarray,
    ya: np.ndarray,
    filtered: bool,
    vel: np.ndarray,
    acc: np.ndarray,
) -> None:
    """:meth:`FilteredDifferentiator.update` of every channel (the raw differences, the
    history's shift and both low-passes, whose outputs ``yv``, ``ya`` are kept as theirs)."""
    for i in range(q.shape[0]):
        d1 = q[i] - q1[i]
        v_raw = d1 * inv_dt
        a_raw = (d1 - (q1[i] - q2[i])) * inv_dt2
        q2[i] = q1[i]
        q1[i] = q[i]
        if filtered:
            yv[i] = _iir_channel(v_raw, cv, zv, i)
            ya[i] = _iir_channel(a_raw, ca, za, i)
            vel[i] = yv[i]
            acc[i] = ya[i]
        else:
            vel[i] = v_raw
            acc[i] = a_raw


class _Biquad:
    """Shared machinery: an IIR filter of order 1 or 2, transposed direct form II, n channels."""

    order: int

    def __init__(self, b: FloatArray, a: FloatArray, n: int, fs_hz: float) -> None:
        if n < 1:
            raise ConfigError(f"n={n!r} channels must be >= 1")
        self.b: FloatArray = b
        self.a: FloatArray = a
        self.n = int(n)
        self.fs_hz = float(fs_hz)
        self._z = np.zeros((len(a) - 1, self.n))
        self._y = np.zeros(self.n)
        self._c = np.array([float(c) for c in (*b, *a)])  # b0, b1[, b2], a0, a1[, a2]

    def reset(self, value: ArrayLike = 0.0) -> None:
        """Initialise to the steady state of a constant input ``value`` (scalar or (n,)).

        After the reset the output equals ``value`` and stays there while the input does.
        """
        v = np.broadcast_to(np.asarray(value, dtype=float), (self.n,))
        b, a = self.b, self.a
        # steady state of DF-II-T: z_i = Σ_{j>i} (b_j − a_j) · v
        for i in range(len(a) - 1):
            self._z[i] = (b[i + 1 :] - a[i + 1 :]).sum() * v
        self._y[:] = v

    def update(self, x: ArrayLike) -> FloatArray:
        """Filter one sample ``x`` (scalar or shape (n,)); return the output, a new (n,) array.

        The same operations in the same order as ``scipy.signal.lfilter`` (so results agree
        to the last bit), in one compiled call (:func:`_iir_step`)."""
        xv = np.asarray(x, dtype=float)
        if xv.shape != self._y.shape:
            xv = np.broadcast_to(xv, self._y.shape)
        _iir_step(xv, self._c, self._z, self._y)
        return self._y.copy()

    def update_scalar(self, x: float) -> float:
        """:meth:`update` of a one-channel filter on a float, returning a float: the same
        compiled recurrence (:func:`_iir_channel`), so the same bits (tests/test_filters.py),
        without the array's wrapping."""
        if self.n != 1:
            raise ConfigError(f"update_scalar needs a one-channel filter; this one has {self.n}")
        y = float(_iir_channel(float(x), self._c, self._z, 0))
        self._y[0] = y
        return y

    @property
    def output(self) -> FloatArray:
        """Last output (a copy), shape (n,)."""
        return np.array(self._y)

    def frequency_response(self, f_hz: float) -> complex:
        """Exact discrete frequency response at ``f_hz`` [Hz] (complex gain)."""
        return _freq_response(self.b, self.a, f_hz, self.fs_hz)


class ButterworthLowPass1(_Biquad):
    """First-order Butterworth low-pass, discrete (prewarped bilinear), ``n`` channels.

    Identical to ``scipy.signal.butter(1, cutoff_hz, btype="low", fs=fs_hz)`` applied with
    ``lfilter``. Default: 1 Hz at 1 kHz, the paper's payload filter (Section VI-C). Phase lag of
    the default at frequency f ≈ atan(f / f_c): 45° at 1 Hz, 63° at 2 Hz; time constant
    1/(2π f_c) ≈ 0.16 s.
    """

    order = 1

    def __init__(self, config: LowPassConfig | None = None, n: int = 1) -> None:
        self.config = config if config is not None else LowPassConfig()
        b, a = butter1_coefficients(self.config.cutoff_hz, self.config.fs_hz)
        super().__init__(b, a, n, self.config.fs_hz)


class ButterworthLowPass2(_Biquad):
    """Second-order Butterworth low-pass, discrete (prewarped bilinear), ``n`` channels.

    Identical to ``scipy.signal.butter(2, cutoff_hz, btype="low", fs=fs_hz)`` with ``lfilter``.
    """

    order = 2

    def __init__(self, config: LowPassConfig | None = None, n: int = 1) -> None:
        self.config = config if config is not None else LowPassConfig()
        b, a = butter2_coefficients(self.config.cutoff_hz, self.config.fs_hz)
        super().__init__(b, a, n, self.config.fs_hz)


def make_lowpass(
    order: int, config: LowPassConfig, n: int
) -> ButterworthLowPass1 | ButterworthLowPass2:
    """A Butterworth low-pass of ``order`` 1 or 2."""
    if order == 1:
        return ButterworthLowPass1(config, n)
    if order == 2:
        return ButterworthLowPass2(config, n)
    raise ConfigError(f"order={order!r} is out of range; valid: 1, 2")


@dataclass(frozen=True)
class DifferentiatorConfig:
    """Settings of :class:`FilteredDifferentiator`.

    Attributes:
        cutoff_hz: Butterworth cutoff applied to both derivative estimates [Hz], or ``None``
            for the raw differences (exact on a noise-free, semi-implicit-Euler plant). Default
            50 Hz: above the hydraulic torque-loop bandwidth (30–50 Hz) so it adds little lag
            in the TDE loop, low enough to cut the ~(2/T)² = 4·10⁶ noise gain of the raw
            second difference near Nyquist.
        order: Butterworth order, 1 or 2 (default 2: −40 dB/decade against encoder noise).
        fs_hz: sample rate [Hz] (default 1 kHz).
    """

    cutoff_hz: float | None = 50.0
    order: int = 2
    fs_hz: float = 1000.0

    def __post_init__(self) -> None:
        check_positive("fs_hz", self.fs_hz, "Hz")
        if self.cutoff_hz is not None:
            _check_cutoff("cutoff_hz", self.cutoff_hz, self.fs_hz)
        if self.order not in (1, 2):
            raise ConfigError(f"order={self.order!r} is out of range; valid: 1, 2")

    def lowpass(self) -> LowPassConfig | None:
        """The low-pass configuration, or ``None`` when unfiltered."""
        if self.cutoff_hz is None:
            return None
        return LowPassConfig(cutoff_hz=self.cutoff_hz, fs_hz=self.fs_hz)


_UNFILTERED = ButterworthLowPass1(n=1)  # the unfiltered differentiator's placeholder (not read)


class FilteredDifferentiator:
    """Velocity and acceleration of ``n`` channels from sampled positions.

    Per sample ``q_k`` (period ``T = 1/fs``):

    * raw velocity ``(q_k − q_{k−1})/T`` — the exact mean velocity over the last period, i.e.
      the velocity at ``t_k − T/2`` (half a sample of delay);
    * raw acceleration ``(q_k − 2 q_{k−1} + q_{k−2})/T²`` — the acceleration at ``t_k − T``.
      This one-sample delay is exactly what eq. (19) needs: ``q̈(t − T_s)``. On a plant
      integrated with semi-implicit Euler it *equals* the acceleration applied during the
      previous period;
    * both then pass a Butterworth low-pass (:class:`DifferentiatorConfig`).

    Lag of the acceleration estimate (default: 2nd order, 50 Hz, 1 kHz), from
    :meth:`frequency_response` — a delay of T plus the filter phase, which is
    ``−atan2(√2 f/f_c, 1 − (f/f_c)²)`` before prewarping:

    ====== ========= ========= ========
    f [Hz] gain [-]  lag [deg] lag [ms]
    ====== ========= ========= ========
    1      1.0000    1.97      5.47
    2      1.0000    3.94      5.47
    5      0.9999    9.86      5.48
    10     0.9989    19.9      5.52
    ====== ========= ========= ========

    (the group delay ``√2/(2π f_c) + T ≈ 5.5 ms`` is nearly constant below f_c; first order at
    50 Hz: 4.2 ms and gain 0.995 at 5 Hz; unfiltered: 1.0 ms). Relative to the *delayed*
    target ``q̈(t − T)`` of eq. (19) the lag is only the filter's, ≈ 4.5 ms. The velocity
    estimate lags by the filter plus T/2 (5.0 ms).
    """

    def __init__(self, config: DifferentiatorConfig | None = None, n: int = 1) -> None:
        self.config = config if config is not None else DifferentiatorConfig()
        if n < 1:
            raise ConfigError(f"n={n!r} channels must be >= 1")
        self.n = int(n)
        self.dt = 1.0 / self.config.fs_hz
        lp = self.config.lowpass()
        self._vel_filter = None if lp is None else make_lowpass(self.config.order, lp, n)
        self._acc_filter = None if lp is None else make_lowpass(self.config.order, lp, n)
        self._q1 = np.zeros(n)  # q_{k-1}
        self._q2 = np.zeros(n)  # q_{k-2}
        self._vel = np.zeros(n)
        self._acc = np.zeros(n)

    def reset(self, q: ArrayLike, qd: ArrayLike = 0.0, qdd: ArrayLike = 0.0) -> None:
        """Start at position ``q`` with constant velocity ``qd`` [unit/s] (history consistent).

        The filters are put in the steady state of ``qd`` and ``qdd`` [unit/s²].
        """
        qv = np.broadcast_to(np.asarray(q, dtype=float), (self.n,))
        vv = np.broadcast_to(np.asarray(qd, dtype=float), (self.n,))
        av = np.broadcast_to(np.asarray(qdd, dtype=float), (self.n,))
        self._q1[:] = qv
        self._q2[:] = qv - vv * self.dt
        self._vel[:] = vv
        self._acc[:] = av
        if self._vel_filter is not None and self._acc_filter is not None:
            self._vel_filter.reset(vv)
            self._acc_filter.reset(av)

    def update(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Add the sample ``q`` (n,); return (velocity [unit/s], acceleration [unit/s²]) copies.

        Raw differences, then the low-passes, in one compiled call (:func:`_diff_step`)."""
        qv = np.asarray(q, dtype=float)
        if qv.shape != self._q1.shape:
            qv = np.broadcast_to(qv, self._q1.shape)
        _diff_step(qv, *self.step_state())
        return self._vel.copy(), self._acc.copy()

    def step_state(self) -> tuple[Any, ...]:
        """:func:`_diff_step`'s arguments after the sample: the history, ``1/T`` and ``1/T²``,
        both low-passes' coefficients, states and outputs, whether they run, and the velocity
        and acceleration buffers (the arrays themselves, updated in place by every step and
        reset, for a compiled caller: :class:`~quadarm.control.tde.TimeDelayController`)."""
        inv_dt = 1.0 / self.dt
        fv, fa = self._vel_filter, self._acc_filter
        v = _UNFILTERED if fv is None else fv
        a = _UNFILTERED if fa is None else fa
        return (
            self._q1, self._q2, inv_dt, inv_dt * inv_dt, v._c, v._z, v._y, a._c, a._z, a._y,
            fv is not None and fa is not None, self._vel, self._acc,
        )  # fmt: skip

    @property
    def velocity(self) -> FloatArray:
        """Last velocity estimate [unit/s] (copy)."""
        return np.array(self._vel)

    @property
    def acceleration(self) -> FloatArray:
        """Last acceleration estimate [unit/s²] (copy); the estimate of ``q̈(t − T)``."""
        return np.array(self._acc)

    def filter_response(self, f_hz: float) -> complex:
        """Complex gain of the low-pass alone at ``f_hz`` [Hz] (1 when unfiltered)."""
        if self._acc_filter is None:
            return 1.0 + 0.0j
        return self._acc_filter.frequency_response(f_hz)

    def frequency_response(self, f_hz: float, derivative: int = 2) -> complex:
        """Estimate / true derivative at ``f_hz`` [Hz]: exact discrete gain, phase = −lag.

        ``derivative`` is 1 (velocity) or 2 (acceleration). For a sinusoid ``q = sin(ωt)``
        the steady-state estimate is ``|G| ω^d sin(ωt + d·π/2 + arg G)``, ``G`` the value
        returned here.
        """
        if derivative not in (1, 2):
            raise ConfigError(f"derivative={derivative!r} is out of range; valid: 1, 2")
        w = 2.0 * math.pi * f_hz
        zinv = complex(math.cos(w * self.dt), -math.sin(w * self.dt))
        diff = ((1.0 - zinv) / self.dt) ** derivative
        return diff * self.filter_response(f_hz) / (1j * w) ** derivative

    def lag_s(self, f_hz: float, derivative: int = 2) -> float:
        """Time lag of the estimate behind the true derivative at ``f_hz`` [s]."""
        g = self.frequency_response(f_hz, derivative)
        return -math.atan2(g.imag, g.real) / (2.0 * math.pi * f_hz)


__all__ = [
    "ButterworthLowPass1",
    "ButterworthLowPass2",
    "DifferentiatorConfig",
    "FilteredDifferentiator",
    "LowPassConfig",
    "butter1_coefficients",
    "butter2_coefficients",
    "make_lowpass",
]
