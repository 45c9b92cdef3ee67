"""PD law on the CoM position and the base orientation (paper Section IV-B, eqs. 3–4).

The law outputs *desired accelerations*; :mod:`quadarm.control.grf` turns them into ground
reaction forces through the centroidal dynamics (eqs. 1–2, 5–6). All quantities are in the
world frame W.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from quadarm import scratch
from quadarm.control.so3 import log_map_into, orientation_error
from quadarm.errors import ConfigError, check_positive

__all__ = ["CentroidalGains", "desired_accelerations"]

FloatArray = NDArray[np.float64]
Vec3Like = float | tuple[float, float, float]


def _as_diag3(name: str, value: ArrayLike, unit: str) -> tuple[float, float, float]:
    """Scalar or 3-vector → validated tuple of 3 positive floats (the diagonal of a gain)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ConfigError(f"{name}={value!r} must be a scalar or a 3-vector (x, y, z) [{unit}]")
    for i, axis in enumerate("xyz"):
        check_positive(f"{name}[{axis}]", float(arr[i]), unit)
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class CentroidalGains:
    """Diagonal PD gains of eqs. (3)–(4), as *acceleration* gains (mass/inertia-free).

    ``ẍ_com^d = Kp_com e_x + Kd_com ė_x`` and ``ω̇_b^d = Kp_base e_R + Kd_base e_ω``. Each gain is
    a scalar (same on x, y, z) or a 3-vector of the diagonal, in world axes.

    Defaults: ``Kp = 100 [1/s²]``, ``Kd = 20 [1/s]`` on both the CoM and the base, i.e. a
    critically damped second-order error dynamics (ζ = 1) with natural frequency ω_n = 10 rad/s
    (≈ 1.6 Hz, settling ≈ 0.6 s). For a ~100 kg robot a 1 cm CoM error asks ≈ 100 N, and a
    0.1 rad tilt asks 10 rad/s² (tens of N·m for HyQ's trunk inertia): stiff enough to hold
    the posture while an arm moves, and far below the 1 kHz loop rate.

    Attributes:
        kp_com: Proportional CoM gain [1/s²].
        kd_com: Derivative CoM gain [1/s].
        kp_base: Proportional base-orientation gain [1/s²].
        kd_base: Derivative base-angular-velocity gain [1/s].
    """

    kp_com: Vec3Like = 100.0
    kd_com: Vec3Like = 20.0
    kp_base: Vec3Like = 100.0
    kd_base: Vec3Like = 20.0
    _kp_com: FloatArray = field(init=False, repr=False, compare=False)
    _kd_com: FloatArray = field(init=False, repr=False, compare=False)
    _kp_base: FloatArray = field(init=False, repr=False, compare=False)
    _kd_base: FloatArray = field(init=False, repr=False, compare=False)
    #: the four diagonals as rows (kp_com, kd_com, kp_base, kd_base): one compiled argument
    _rows: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, unit in (
            ("kp_com", "1/s²"),
            ("kd_com", "1/s"),
            ("kp_base", "1/s²"),
            ("kd_base", "1/s"),
        ):
            diag = _as_diag3(name, getattr(self, name), unit)
            object.__setattr__(self, name, diag)  # normalised, hashable
            arr = np.array(diag)
            arr.flags.writeable = False
            object.__setattr__(self, "_" + name, arr)
        rows = np.array([self._kp_com, self._kd_com, self._kp_base, self._kd_base])
        rows.flags.writeable = False
        object.__setattr__(self, "_rows", rows)

    @classmethod
    def from_frequency(
        cls, omega_com: float, omega_base: float, zeta: float = 1.0
    ) -> CentroidalGains:
        """Gains from natural frequencies ω_n [rad/s] and damping ratio ζ [-]: Kp = ω², Kd = 2ζω."""
        check_positive("omega_com", omega_com, "rad/s")
        check_positive("omega_base", omega_base, "rad/s")
        check_positive("zeta", zeta)
        return cls(
            kp_com=omega_com**2,
            kd_com=2.0 * zeta * omega_com,
            kp_base=omega_base**2,
            kd_base=2.0 * zeta * omega_base,
        )


def _f64(x: ArrayLike) -> FloatArray:
    """``x`` as a float64 array (itself when it is one: ``np.subtract(…, dtype=)``'s keyword
    parsing cost ≈ 1 µs a call in the 1 kHz loop)."""
    if type(x) is np.ndarray and x.dtype == np.float64:
        return x
    return np.asarray(x, dtype=np.float64)


@nb.njit(cache=True)
def _pd_law(
    x_des: np.ndarray,
    x: np.ndarray,
    xd_des: np.ndarray,
    xd: np.ndarray,
    R_err: np.ndarray,
    w_des: np.ndarray,
    w: np.ndarray,
    kp_com: np.ndarray,
    kd_com: np.ndarray,
    kp_base: np.ndarray,
    kd_base: np.ndarray,
    xdd_out: np.ndarray,
    wd_out: np.ndarray,
) -> None:
    """Eqs. (3)–(4) for one tick, the orientation error ``log(R_err)`` included: the
    element-wise expressions of :func:`desired_accelerations`, in their order."""
    e_R = nb.carray(scratch.f8(3), (3,))
    log_map_into(R_err, e_R)
    for i in range(3):
        xdd_out[i] = kp_com[i] * (x_des[i] - x[i]) + kd_com[i] * (xd_des[i] - xd[i])
        wd_out[i] = kp_base[i] * e_R[i] + kd_base[i] * (w_des[i] - w[i])


def desired_accelerations(
    gains: CentroidalGains,
    x_com_des: ArrayLike,
    x_com: ArrayLike,
    xd_com_des: ArrayLike,
    xd_com: ArrayLike,
    R_des: ArrayLike,
    R: ArrayLike,
    w_des: ArrayLike,
    w: ArrayLike,
    xdd_com_ff: ArrayLike | None = None,
    wd_ff: ArrayLike | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Desired CoM linear and base angular accelerations, eqs. (3)–(4), world frame.

    ``ẍ_com^d = Kp_com (x_com^d − x_com) + Kd_com (ẋ_com^d − ẋ_com) [+ ẍ_ff]``   (eq. 3)
    ``ω̇_b^d  = Kp_base e(R_b^d R_bᵀ) + Kd_base (ω_b^d − ω_b) [+ ω̇_ff]``         (eq. 4)

    The optional feed-forward terms (the reference trajectory's own accelerations) are not in
    the paper; leave them ``None`` for the pure PD law.

    Args:
        gains: PD gains.
        x_com_des, x_com: Desired / actual CoM position, shape (3,) [m], W.
        xd_com_des, xd_com: Desired / actual CoM velocity, shape (3,) [m/s], W.
        R_des, R: Desired / actual ``R_base_to_world``, shape (3, 3).
        w_des, w: Desired / actual base angular velocity, shape (3,) [rad/s], W.
        xdd_com_ff: Optional feed-forward CoM acceleration, shape (3,) [m/s²], W.
        wd_ff: Optional feed-forward base angular acceleration, shape (3,) [rad/s²], W.

    Returns:
        ``(xdd_com_des [m/s²], wd_base_des [rad/s²])``, each shape (3,), W.
    """
    if xdd_com_ff is None and wd_ff is None:
        v = [_f64(a) for a in (x_com_des, x_com, xd_com_des, xd_com, w_des, w)]
        R_des_a, R_a = _f64(R_des), _f64(R)
        if all(a.shape == (3,) for a in v) and R_des_a.shape == R_a.shape == (3, 3):
            # one compiled call; the rotation product stays NumPy's, as orientation_error's
            xdd, wd = np.empty(3), np.empty(3)
            _pd_law(
                v[0], v[1], v[2], v[3], R_des_a @ R_a.T, v[4], v[5], gains._kp_com,
                gains._kd_com, gains._kp_base, gains._kd_base, xdd, wd,
            )  # fmt: skip
            return xdd, wd
    e_x = _f64(x_com_des) - _f64(x_com)
    e_xd = _f64(xd_com_des) - _f64(xd_com)
    xdd_com_des = gains._kp_com * e_x + gains._kd_com * e_xd  # eq. (3)
    e_R = orientation_error(R_des, R)  # e(R_b^d R_b^T), world frame
    e_w = _f64(w_des) - _f64(w)
    wd_base_des = gains._kp_base * e_R + gains._kd_base * e_w  # eq. (4)
    if xdd_com_ff is not None:
        xdd_com_des += np.asarray(xdd_com_ff, dtype=np.float64)
    if wd_ff is not None:
        wd_base_des += np.asarray(wd_ff, dtype=np.float64)
    return xdd_com_des, wd_base_des
