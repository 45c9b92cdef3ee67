"""Payload estimation at the arm tip, eq. (20) of the paper (Sections V-C and VI-C).

The arm is treated as fixed to the trunk and the payload as a point mass rigidly held at the
end effector. The torque the model predicts for the current state without payload,
``τ_ID``, is compared with the measured torque ``τ``; the difference is mapped to an
end-effector wrench through the Jacobian and rotated into the world frame::

    _W F = _W X_B* · J⁻ᵀ (τ_ID − τ),        m_p = −_W F_z / g                 (20)

Sign convention (checked in tests/test_payload_math.py). With ``τ = M q̈ + h`` (joint torque
positive along the joint axis) a held payload adds ``Jᵀ (m g_up)`` to the torque, i.e.
``τ − τ_ID = Jᵀ F_arm→payload``. Hence ``J⁻ᵀ(τ_ID − τ)`` is the wrench the payload exerts *on
the arm* — its weight, ``(0, 0, −m g, 0, 0, 0)`` in the world frame — and its ``z`` component is
``−m g``. The paper writes ``m_p = F_z/g``, which gives a positive mass only if ``g`` is read
as the signed z component of gravity (−9.81); here ``g > 0`` and ``m_p = −F_z/g``, so a real
payload gives a positive mass.

``J`` is the 6×6 end-effector Jacobian of the arm joints, rows linear then angular, both
expressed in the arm-base (trunk) frame with the linear part at the end-effector point
(Pinocchio's ``LOCAL_WORLD_ALIGNED`` for a fixed-base arm model whose root is the arm base).
``_W X_B*`` is a pure rotation: both the force and the moment are rotated by ``R_base_to_world``.

Near singularities ``J⁻ᵀ`` is replaced by damped least squares,
``F = (J Jᵀ + λ² I)⁻¹ J Δτ`` with ``λ² = λ_max² (1 − (σ_min/σ_0)²)`` when ``σ_min < σ_0`` and
``λ = 0`` otherwise (exact inverse), and the estimate is flagged ``near_singular``. ``σ_min`` is
the smallest singular value of ``J`` with lengths in metres (the linear rows are in m/rad, the
angular rows in rad/rad). In a singular pose the wrench component along the lost direction is
not observable from joint torques; DLS damps it towards zero instead of amplifying noise, so the
mass is under-estimated by the share of the weight along that direction.

The raw mass is filtered by a first-order Butterworth low-pass at 1 Hz (Section VI-C),
recomputed every tick. Nothing is clamped: masses outside 0 … ``rated_payload_kg`` are
reported as they are, with :attr:`PayloadEstimate.exceeds_rated`.

The 6×6 ``"wrench"`` case (every built-in arm) runs its linear algebra (``σ_min``, the damping,
the solve) in one compiled call (:func:`_wrench6`, Numba's LAPACK bindings): NumPy's
``eigvalsh`` and ``solve`` on a 6×6 matrix cost ≈ 40 µs each here in their wrappers; the
general path below is the reference it is tested against (tests/test_payload_math.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from quadarm import scratch
from quadarm.errors import ConfigError, check_positive, check_range
from quadarm.estimation.filters import ButterworthLowPass1, LowPassConfig

FloatArray = NDArray[np.float64]

#: The arm's rated payload on a fixed base [kg] (paper, Section III-B).
RATED_PAYLOAD_KG = 10.0
#: Standard gravity [m/s²].
GRAVITY = 9.81

_MODES = ("wrench", "force")


@dataclass(frozen=True)
class PayloadConfig:
    """Settings of :class:`PayloadEstimator`.

    Attributes:
        cutoff_hz: cutoff of the first-order Butterworth on the mass [Hz] (paper: 1 Hz).
        fs_hz: update rate [Hz] (1 kHz control loop).
        gravity: magnitude of gravity [m/s²].
        sigma_threshold: ``σ_0``: below this smallest singular value of the Jacobian
            [mixed: m/rad and rad/rad] damping starts and the estimate is flagged. Default
            0.02 (condition number ≈ 80 for the HyArm, whose σ_max ≈ 1.5–1.9).
        damping_max: ``λ_max``, the damping reached at ``σ_min = 0`` [same units].
        mode: ``"wrench"`` (default, the paper's eq. 20: full 6-D wrench from the 6×6
            Jacobian) or ``"force"`` (point-mass structure used: only the force, least squares
            on the 3×6 linear block; not affected by wrist singularities).
        hold_when_singular: if True the filtered mass is frozen while ``near_singular``
            (the raw estimate is still reported). Default False.
        rated_payload_kg: the arm's rated payload [kg]; only used for the flag.
    """

    cutoff_hz: float = 1.0
    fs_hz: float = 1000.0
    gravity: float = GRAVITY
    sigma_threshold: float = 0.02
    damping_max: float = 0.02
    mode: str = "wrench"
    hold_when_singular: bool = False
    rated_payload_kg: float = RATED_PAYLOAD_KG

    def __post_init__(self) -> None:
        LowPassConfig(cutoff_hz=self.cutoff_hz, fs_hz=self.fs_hz)
        check_range("gravity", self.gravity, 0.1, 100.0, "m/s²")
        check_range("sigma_threshold", self.sigma_threshold, 0.0, 10.0)
        check_range("damping_max", self.damping_max, 0.0, 10.0)
        if self.sigma_threshold > 0 and self.damping_max <= 0:
            raise ConfigError(
                f"damping_max={self.damping_max!r} must be > 0 when "
                f"sigma_threshold={self.sigma_threshold!r} > 0 (else the inverse is undamped)"
            )
        if self.mode not in _MODES:
            raise ConfigError(f"mode={self.mode!r} is unknown; valid: {', '.join(_MODES)}")
        check_positive("rated_payload_kg", self.rated_payload_kg, "kg")


@nb.njit(cache=True)
def _damping_sq(sigma_min: float, sigma_threshold: float, damping_max: float) -> float:
    """``λ²`` of the damped least squares at ``sigma_min`` (module docstring)."""
    if sigma_min >= sigma_threshold:
        return 0.0
    return damping_max**2 * (1.0 - (sigma_min / sigma_threshold) ** 2)


#: The screen's margin on ``σ_0²``, relative to ``σ_0² + trace(J Jᵀ)``: far above the rounding
#: of a 6×6 Cholesky factorisation and of LAPACK's eigenvalues (≈ 1e-15 of the trace), so a
#: passed screen means ``eigvalsh`` too would give ``σ_min ≥ σ_0``.
SCREEN_MARGIN = 1e-9
#: :func:`_arm_wrench6` keeps its Δτ on the stack (quadarm.scratch) for arms of up to this
#: many joints (more: allocated)
MAX_STACK_ARM = 8


@nb.njit(cache=True)
def _clear_of_threshold(JJt, s2):  # type: ignore[no-untyped-def]
    """Whether ``JJt − s2·I`` is positive definite: its Cholesky factorisation (into a scratch
    array; ``JJt`` is not changed) meets no pivot ``≤ 0``. NaN fails."""
    n = JJt.shape[0]
    L = np.empty((n, n))
    for j in range(n):
        d = JJt[j, j] - s2
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        L[j, j] = math.sqrt(d)
        for i in range(j + 1, n):
            x = JJt[i, j]
            for k in range(j):
                x -= L[i, k] * L[j, k]
            L[i, j] = x / L[j, j]
    return True


@nb.njit(cache=True)
def _sigma_min6(J):  # type: ignore[no-untyped-def]
    """``σ_min`` of ``J``: ``√λ_min(J Jᵀ)`` by Numba's LAPACK ``eigvalsh`` (the symmetric
    eigensolver is ≈ 4× cheaper than an SVD here)."""
    return _sigma_min_of(J @ J.T)


@nb.njit(cache=True)
def _sigma_min_of(JJt):  # type: ignore[no-untyped-def]
    """``√λ_min`` of the symmetric ``J Jᵀ`` (:func:`_sigma_min6`)."""
    return math.sqrt(max(np.linalg.eigvalsh(JJt)[0], 0.0))


@nb.njit(cache=True)
def _wrench6(J, dtau, sigma_threshold, damping_max, out):  # type: ignore[no-untyped-def]
    """Eq. (20)'s ``J⁻ᵀ Δτ`` (or its damped least squares) for a 6×6 ``J`` into ``out``;
    returns ``σ_min`` — :meth:`PayloadEstimator.update`'s ``"wrench"`` branch, compiled.

    ``σ_min`` decides only whether (and how much) to damp, and the eigensolver costs ≈ 3 µs of
    this call, so a Cholesky screen of ``J Jᵀ − (σ_0² + margin) I`` comes first: where it
    passes, ``σ_min ≥ σ_0`` and ``λ = 0`` (as ``eigvalsh`` would give: :data:`SCREEN_MARGIN`),
    and NaN is returned for "``σ_min ≥ σ_0``, not computed" (:func:`_sigma_min6` gives it, the
    same bits as computing it here). Otherwise (near a singularity, or a non-finite ``J``)
    ``σ_min`` is computed as before; the branch taken and the wrench are the same either
    way."""
    JJt = J @ J.T
    sigma_min = np.nan
    lam2 = 0.0
    if sigma_threshold > 0.0:  # σ_0 = 0: never damped
        s2 = sigma_threshold * sigma_threshold
        margin = SCREEN_MARGIN * (s2 + np.trace(JJt))
        if not _clear_of_threshold(JJt, s2 + margin):
            sigma_min = _sigma_min_of(JJt)
            lam2 = _damping_sq(sigma_min, sigma_threshold, damping_max)
    if lam2 == 0.0:
        out[:] = np.linalg.solve(np.ascontiguousarray(J.T), dtau)
    else:
        for i in range(6):
            JJt[i, i] += lam2
        out[:] = np.linalg.solve(JJt, J @ dtau)
    return sigma_min


@nb.njit(cache=True)
def _arm_wrench6(
    J_lin_W, J_ang_W, R, tau_id, tau_meas, sigma_threshold, damping_max, J_B, w_B, w_W
):
    """:meth:`PayloadEstimator.update_world`'s arithmetic in one call: the 6×6 end-effector
    Jacobian's rows turned into the arm-base frame (``J_B = [Rᵀ J_lin; Rᵀ J_ang]``), ``Δτ``,
    :func:`_wrench6` into ``w_B`` and ``_W X_B*`` into ``w_W``; returns ``σ_min`` (NaN: at
    least ``σ_0``, not computed; :func:`_sigma_min6` of ``J_B`` gives it). The
    products are ``np.dot`` on the BLAS routines NumPy's ``matmul`` calls
    (:mod:`quadarm.control.grf_kernel`)."""
    scratch.dot_into(R.T, J_lin_W, J_B[:3])
    scratch.dot_into(R.T, J_ang_W, J_B[3:])
    n = J_B.shape[1]  # Δτ in an aligned work array on the stack, as NumPy's temporary was
    small = n <= MAX_STACK_ARM
    dtau = nb.carray(scratch.f8(MAX_STACK_ARM), (MAX_STACK_ARM,))[:n] if small else np.empty(n)
    for i in range(n):
        dtau[i] = tau_id[i] - tau_meas[i]
    sigma_min = _wrench6(J_B, dtau, sigma_threshold, damping_max, w_B)
    scratch.dot_into(R, w_B[:3], w_W[:3])
    scratch.dot_into(R, w_B[3:], w_W[3:])
    return sigma_min


@dataclass(frozen=True)
class PayloadEstimate:
    """One tick's payload estimate.

    Attributes:
        mass_kg: filtered mass [kg] (1 Hz Butterworth).
        raw_mass_kg: this tick's unfiltered ``−_W F_z / g`` [kg].
        wrench_W: the payload's wrench on the arm at the end effector, world axes
            (force [N], moment [N·m]); a point mass gives ``(0, 0, −m g, 0, 0, 0)``.
        near_singular: ``σ_min < σ_0``: damped inverse used, the estimate is degraded.
        sigma_min: smallest singular value of the Jacobian used (6×6 in ``"wrench"`` mode,
            the 3×6 linear block in ``"force"`` mode).
        rated_payload_kg: the arm's rated payload [kg].
    """

    mass_kg: float
    raw_mass_kg: float
    wrench_W: FloatArray
    near_singular: bool
    sigma_min: float
    rated_payload_kg: float = RATED_PAYLOAD_KG

    @property
    def exceeds_rated(self) -> bool:
        """The filtered mass is above the rated payload."""
        return self.mass_kg > self.rated_payload_kg


class PayloadEstimator:
    """Point-mass payload estimator of eq. (20), filtered at 1 Hz; one :meth:`update` per tick."""

    rated_payload_kg: float = RATED_PAYLOAD_KG

    def __init__(self, config: PayloadConfig | None = None, compiled: bool = True) -> None:
        self.config = config if config is not None else PayloadConfig()
        c = self.config
        self.rated_payload_kg = c.rated_payload_kg
        self._filter = ButterworthLowPass1(LowPassConfig(c.cutoff_hz, c.fs_hz), n=1)
        self._wrench_B = np.zeros(6)
        self._wrench_W = np.zeros(6)
        self._eye6 = np.eye(6)
        self._eye3 = np.eye(3)
        #: Whether a 6×6 ``"wrench"`` problem runs compiled (False: always the NumPy path).
        self.compiled = compiled
        self.reset()

    def reset(self, mass_kg: float = 0.0) -> None:
        """Put the filter in steady state at ``mass_kg`` [kg] (default: no payload)."""
        self._filter.reset(mass_kg)

    def compiled_for(self, n_arm: int) -> bool:
        """Whether the compiled ``"wrench"`` path (:meth:`update_world`, eq. 20 as a square
        6×6 system: one joint per wrench component) applies to an arm of ``n_arm`` joints."""
        return self.config.mode == "wrench" and self.compiled and n_arm == 6

    def _damping_sq(self, sigma_min: float) -> float:
        """``λ²`` of the damped least squares at ``sigma_min`` (the compiled path's function)."""
        c = self.config
        return float(_damping_sq(sigma_min, c.sigma_threshold, c.damping_max))

    def update(
        self,
        J_ee_B: ArrayLike,
        tau_id: ArrayLike,
        tau_measured: ArrayLike,
        R_base_to_world: ArrayLike,
        gravity: float | None = None,
    ) -> PayloadEstimate:
        """Estimate the payload from this tick's torques.

        Args:
            J_ee_B: (6, n) end-effector Jacobian of the n arm joints, rows linear then angular,
                in the arm-base frame (linear part at the end-effector point) [m/rad; rad/rad].
            tau_id: (n,) model torques of the arm *without* payload at the current state [N·m].
            tau_measured: (n,) measured arm joint torques [N·m].
            R_base_to_world: (3, 3) rotation of the arm-base frame in the world frame.
            gravity: magnitude of gravity [m/s²]; default ``config.gravity``.
        """
        c = self.config
        J = np.asarray(J_ee_B, dtype=float)
        R = np.asarray(R_base_to_world, dtype=float)
        if J.ndim != 2 or J.shape[0] != 6 or J.shape[1] < 1:
            raise ConfigError(f"J_ee_B has shape {J.shape}; valid: (6, n_arm)")
        if R.shape != (3, 3):
            raise ConfigError(f"R_base_to_world has shape {R.shape}; valid: (3, 3)")
        g = c.gravity if gravity is None else float(gravity)
        dtau = np.asarray(tau_id, dtype=float) - np.asarray(tau_measured, dtype=float)

        if self.compiled_for(J.shape[1]):
            Jc = np.ascontiguousarray(J)
            sigma_min = float(
                _wrench6(Jc, np.ascontiguousarray(dtau), c.sigma_threshold, c.damping_max,
                         self._wrench_B)
            )  # fmt: skip
            if sigma_min != sigma_min:  # screened (≥ σ_0): the estimate reports it all the same
                sigma_min = float(_sigma_min6(Jc))
        elif c.mode == "wrench":
            # σ_min² = λ_min(J Jᵀ): the symmetric eigensolver is ≈ 4× cheaper than an SVD here
            sigma_min = math.sqrt(max(float(np.linalg.eigvalsh(J @ J.T)[0]), 0.0))
            lam2 = self._damping_sq(sigma_min)
            if lam2 == 0.0 and J.shape[1] == 6:
                self._wrench_B[:] = np.linalg.solve(J.T, dtau)  # J⁻ᵀ Δτ, eq. (20)
            elif lam2 == 0.0:  # n ≠ 6: the pseudo-inverse (J Jᵀ)⁻¹ J Δτ of Jᵀ
                self._wrench_B[:] = np.linalg.solve(J @ J.T, J @ dtau)
            else:
                self._wrench_B[:] = np.linalg.solve(J @ J.T + lam2 * self._eye6, J @ dtau)
        else:
            Jv = J[:3]
            sigma_min = float(np.linalg.svd(Jv, compute_uv=False)[-1])
            lam2 = self._damping_sq(sigma_min)
            # least squares f = argmin ‖Jvᵀ f − Δτ‖² + λ²‖f‖² (moment of a point mass is 0)
            self._wrench_B[:3] = np.linalg.solve(Jv @ Jv.T + lam2 * self._eye3, Jv @ dtau)
            self._wrench_B[3:] = 0.0
        # _W X_B*: a pure rotation of force and moment
        self._wrench_W[:3] = R @ self._wrench_B[:3]
        self._wrench_W[3:] = R @ self._wrench_B[3:]
        return self._estimate(sigma_min, g)

    def update_world(
        self,
        J_lin_W: np.ndarray,
        J_ang_W: np.ndarray,
        R_base_to_world: np.ndarray,
        tau_id: np.ndarray,
        tau_measured: np.ndarray,
        J_B_out: np.ndarray,
    ) -> PayloadEstimate:
        """:meth:`update` for a 6-joint arm in ``"wrench"`` mode, compiled, from the
        end-effector Jacobian's world-aligned linear and angular rows (each (3, 6), C order)
        [m/rad; rad/rad]; ``J_B_out`` (6, 6) receives the arm-base-frame Jacobian. The same
        values as ``update(J_B, …)`` (tests/test_payload_math.py); other arms and modes, or
        ``compiled=False``, take :meth:`update`."""
        c = self.config
        if J_lin_W.ndim != 2 or J_lin_W.shape[0] != 3 or not self.compiled_for(J_lin_W.shape[1]):
            R = np.asarray(R_base_to_world, dtype=float)
            J_B_out[:3] = R.T @ J_lin_W
            J_B_out[3:] = R.T @ J_ang_W
            return self.update(J_B_out, tau_id, tau_measured, R)
        sigma_min = float(
            _arm_wrench6(
                J_lin_W, J_ang_W, R_base_to_world, tau_id, tau_measured, c.sigma_threshold,
                c.damping_max, J_B_out, self._wrench_B, self._wrench_W,
            )
        )  # fmt: skip
        if sigma_min != sigma_min:  # screened (≥ σ_0): the estimate reports it all the same
            sigma_min = float(_sigma_min6(J_B_out))
        return self._estimate(sigma_min, c.gravity)

    def _estimate(self, sigma_min: float, g: float) -> PayloadEstimate:
        """Eq. (20)'s mass from the world wrench, through the 1 Hz filter (held near a
        singularity when configured so)."""
        c = self.config
        near_singular = sigma_min < c.sigma_threshold
        raw = -float(self._wrench_W[2]) / g  # eq. (20), sign: see module docstring
        if near_singular and c.hold_when_singular:
            mass = float(self._filter.output[0])
        else:
            mass = self._filter.update_scalar(raw)
        return self._result(mass, raw, sigma_min)

    def _result(self, mass: float, raw: float, sigma_min: float) -> PayloadEstimate:
        """The estimate of this tick (its wrench: ``_wrench_W``, copied)."""
        near_singular = sigma_min < self.config.sigma_threshold
        est = object.__new__(PayloadEstimate)  # the frozen dataclass's fields, set at once
        est.__dict__.update(
            mass_kg=mass,
            raw_mass_kg=raw,
            wrench_W=self._wrench_W.copy(),
            near_singular=bool(near_singular),
            sigma_min=sigma_min,
            rated_payload_kg=self.rated_payload_kg,
        )
        return est

    @property
    def mass_kg(self) -> float:
        """Current filtered mass [kg]."""
        return float(self._filter.output[0])


__all__ = [
    "GRAVITY",
    "RATED_PAYLOAD_KG",
    "PayloadConfig",
    "PayloadEstimate",
    "PayloadEstimator",
]
