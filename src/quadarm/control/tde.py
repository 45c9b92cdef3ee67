"""Model-free time-delay (TDE) joint controller of the arm, eqs. (14)–(19) of the paper.

The arm dynamics (13) are rewritten with a constant diagonal ``M̄`` (14)–(16)::

    τ = M̄ q̈ + H,    H = (M₂₂ − M̄) q̈ + M₂₁ q̈_legs + h + τ_ext          (15), (16)

and controlled by::

    τ_d = M̄ v + Ĥ                                                      (17)
    v   = q̈_d + K_d ė + K_p e,   e = q_d − q,  K_p = ω_n² I,  K_d = 2ζω_n I (18)
    Ĥ   = τ(t − T_s) − M̄ q̈(t − T_s)                                     (19)

with the *measured* joint torque of the previous tick and ``q̈`` estimated from encoder
positions (:class:`~quadarm.estimation.filters.FilteredDifferentiator`). No model and no
gravity compensation are used.

Filtering (a documented refinement of (19)). The raw second difference of the encoder signal
needs a low-pass. Filtering ``q̈`` alone while using the raw ``τ(t − T_s)`` makes the
acceleration loop ``q̈_k = q̈_{k−1} + r (v_k − F q̈_{k−1})`` (``r = m̄/m``) marginally stable for
``r = 1`` (poles of ``z² − (1+p) z + p + r(1−p)``, ``p`` the filter pole, have ``|z| = 1``).
Filtering ``τ(t − T_s)`` with the *same* low-pass ``F`` gives ``Ĥ = F[τ − M̄ q̈](t − T_s) =
F[H](t − T_s)``, a low-passed delayed estimate, whose loop ``z² − p z − (1 − r)(1 − p)`` is
stable for every ``0 < r < 2`` and exact (``q̈ = v``) for ``r = 1`` whatever the filter.
This is the default (``TdeConfig.filter_torque``).

Stability. With ``Ĥ`` from (19) the acceleration obeys ``q̈_k ≈ (I − M₂₂⁻¹M̄) q̈_{k−1} +
M₂₂⁻¹M̄ v_k``; the classical condition (Youcef-Toumi [20], Hsia [21]) is ``‖I − M₂₂⁻¹M̄‖ < 1``.
:func:`stability_norm` evaluates it with the spectral norm, as written in the paper.
The spectral norm of this non-symmetric matrix depends on the joint units (scaling one joint
by ``s`` is a similarity transform that changes it), and for the HyArm — inertias spread over
250:1 and strongly coupled — *no practical diagonal* ``M̄`` *makes it < 1* over the workspace
(see :func:`choose_m_bar`). The unit-independent form is the norm weighted by ``M̄^{1/2}``,
:func:`weighted_stability_norm`: ``‖I − M̄^{1/2} M₂₂⁻¹ M̄^{1/2}‖₂``. It is a fixed norm (the
weight is constant), so ``< 1`` at every configuration makes the recursion a contraction even
with ``M₂₂`` varying in time; it equals the spectral radius of ``I − M₂₂⁻¹M̄`` and is ``< 1``
exactly when ``0 < M̄ < 2 M₂₂`` (Loewner order) — the matrix form of "``0 < m̄_i < 2 m_ii``".
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from quadarm.errors import ConfigError, check_positive, check_range
from quadarm.estimation.filters import (
    DifferentiatorConfig,
    FilteredDifferentiator,
    LowPassConfig,
    _diff_step,
    _iir_step,
    make_lowpass,
)
from quadarm.packs import Pack, f1, f2
from quadarm.robots import hyarm

FloatArray = NDArray[np.float64]

#: Default ``M̄`` diagonal for the HyArm [kg·m²] (SAA, SFE, HR, EFE, WR, WFE): 0.9 × the
#: ``"minimax"`` :func:`choose_m_bar` result on the fixed-base arm inertia (5000 uniform
#: configurations in the joint ranges plus the 64 range corners), rounded. On those samples:
#: weighted stability norm ≤ 0.88, λ(M̄^{1/2}M₂₂⁻¹M̄^{1/2}) ∈ [0.12, 1.68] (the 0.9 keeps a
#: margin to the instability at 2), m̄_i/m_ii ∈ [0.17, 1.2]; the paper's unweighted spectral
#: norm is 2.4 (see :func:`choose_m_bar`). It stays < 1 on the floating-base M₂₂^fl of the
#: elbow-up mount with legs at home (0.87), and with the plant's 0.01 kg·m² armature (0.88).
#: It is the default for the arm alone (the fixed-base tests); on a robot the TDE gets the M̄
#: derived with payloads up to the rating (:func:`quadarm.control.tuning.derived_m_bar`; why, in
#: docs/arm-controller.md).
DEFAULT_M_BAR: tuple[float, ...] = hyarm.M_BAR


@dataclass(frozen=True)
class TdeConfig:
    """Time-delay controller settings, eqs. (17)–(19).

    Attributes:
        m_bar: diagonal of the constant ``M̄`` [kg·m²], one value per arm joint (HyArm: SAA …
            WFE); its length sets the number of joints.
        omega_n: desired natural frequency of the error dynamics [rad/s]. Default 25 rad/s
            (4 Hz): moderate, because the real loop runs through a 30–50 Hz hydraulic torque
            loop with ~1 ms delay.
        zeta: desired damping ratio [-] (default 1, critically damped).
        dt: control period ``T_s`` [s] (default 1 ms, as in the paper).
        accel_cutoff_hz: cutoff of the Butterworth low-pass on ``q̈`` (and on ``τ`` when
            ``filter_torque``) [Hz], ``None`` for raw differences. Default 50 Hz.
        accel_filter_order: order of that low-pass, 1 or 2 (default 2).
        filter_torque: filter ``τ(t − T_s)`` with the same low-pass so that
            ``Ĥ = F[τ − M̄ q̈]`` (see module docstring). Default True.
        tau_limit: optional symmetric limits [N·m] (6 values) clipping the output; ``None``
            means no clipping. Because (19) uses the *measured* torque, saturation does not
            wind up the estimate.
        pd_only: if True, ``Ĥ = 0`` (the same ``K_p, K_d, M̄``): the comparison controller.
    """

    m_bar: tuple[float, ...] = DEFAULT_M_BAR
    omega_n: float = 25.0
    zeta: float = 1.0
    dt: float = 1e-3
    accel_cutoff_hz: float | None = 50.0
    accel_filter_order: int = 2
    filter_torque: bool = True
    tau_limit: tuple[float, ...] | None = None
    pd_only: bool = False

    def __post_init__(self) -> None:
        check_range("dt", self.dt, 1e-5, 1e-2, "s")
        if len(self.m_bar) < 1:
            raise ConfigError("m_bar is empty; valid: one value per arm joint")
        for i, m in enumerate(self.m_bar):
            check_positive(f"m_bar[{i}]", m, "kg·m²")
        # ω_n T ≤ 0.2 keeps the discrete loop close to the continuous design
        check_range("omega_n", self.omega_n, 1e-3, 0.2 / self.dt, "rad/s")
        check_range("zeta", self.zeta, 0.05, 10.0)
        if self.accel_filter_order not in (1, 2):
            raise ConfigError(
                f"accel_filter_order={self.accel_filter_order!r} is out of range; valid: 1, 2"
            )
        if self.accel_cutoff_hz is not None:
            LowPassConfig(cutoff_hz=self.accel_cutoff_hz, fs_hz=1.0 / self.dt)
        if self.tau_limit is not None:
            if len(self.tau_limit) != len(self.m_bar):
                raise ConfigError(
                    f"tau_limit has {len(self.tau_limit)} values; valid: {len(self.m_bar)} "
                    "(one per arm joint, as m_bar)"
                )
            for i, t in enumerate(self.tau_limit):
                check_positive(f"tau_limit[{i}]", t, "N·m")

    @property
    def kp(self) -> float:
        """Proportional gain ``ω_n²`` [1/s²] (eq. 18)."""
        return self.omega_n**2

    @property
    def kd(self) -> float:
        """Derivative gain ``2ζω_n`` [1/s] (eq. 18)."""
        return 2.0 * self.zeta * self.omega_n

    def differentiator(self) -> DifferentiatorConfig:
        """Configuration of the acceleration estimator."""
        return DifferentiatorConfig(
            cutoff_hz=self.accel_cutoff_hz, order=self.accel_filter_order, fs_hz=1.0 / self.dt
        )


class TimeDelayController:
    """TDE arm controller, eqs. (17)–(19); one :meth:`compute` call per control tick."""

    def __init__(self, config: TdeConfig | None = None) -> None:
        self.config = config if config is not None else TdeConfig()
        c = self.config
        self.m_bar: FloatArray = np.array(c.m_bar, dtype=float)
        self._kp = c.kp
        self._kd = c.kd
        self._limit = None if c.tau_limit is None else np.array(c.tau_limit, dtype=float)
        n = len(self.m_bar)
        self.n = n
        self._diff = FilteredDifferentiator(c.differentiator(), n)
        lp = c.differentiator().lowpass()
        self._tau_filter = (
            make_lowpass(c.accel_filter_order, lp, n)
            if (lp is not None and c.filter_torque)
            else None
        )
        self._h_hat = np.zeros(n)
        self._started = False
        #: one compiled call per tick (:func:`_tde_step`: the differentiator's step, the torque
        #: filter's and eqs. 17–19) for float64 inputs of the arm's length after the first
        #: tick; False: the calls one by one, its reference (tests/test_tde.py)
        self.fused = True
        tf = self._tau_filter
        self._step_filter = (tf._c, tf._z, tf._y) if tf is not None else _NO_FILTER
        self._step_diff = self._diff.step_state()  # its arrays, updated in place by each step
        # the compiled step's scalars, and its arrays that live as long as the controller
        _, _, self._inv_dt, self._inv_dt2, *_, self._filtered, _, _ = self._step_diff
        self._pack = self._step_pack()

    def _step_pack(self) -> Pack:
        """:func:`_tde_step`'s pack of the arrays above, with :attr:`m_bar` as it is now (a new
        ``m_bar`` array is packed at the next tick)."""
        q1, q2, _, _, vc, vz, vy, ac, az, ay, _, vel, acc = self._step_diff
        limit = _NO_LIMIT if self._limit is None else self._limit
        return Pack(
            [q1, q2, vc, vz, vy, ac, az, ay, vel, acc, *self._step_filter, self.m_bar, limit,
             self._h_hat],
            _STEP_PACK,
        )  # fmt: skip

    def reset(self, q: ArrayLike, tau0: ArrayLike) -> None:
        """Start at rest at ``q`` [rad] with ``tau0`` [N·m] as the previous measured torque.

        With the arm held still before, ``tau0`` is its holding torque and ``Ĥ = tau0`` on the
        first tick.
        """
        qv = np.asarray(q, dtype=float).reshape(self.n)
        tv = np.asarray(tau0, dtype=float).reshape(self.n)
        self._diff.reset(qv)
        if self._tau_filter is not None:
            self._tau_filter.reset(tv)
        self._h_hat[:] = 0.0 if self.config.pd_only else tv
        self._started = True

    def compute(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau_measured_prev: ArrayLike,
        q_des: ArrayLike,
        qd_des: ArrayLike,
        qdd_des: ArrayLike,
    ) -> FloatArray:
        """Torque command ``τ_d`` [N·m], shape (6,), for this tick.

        Args:
            q: measured joint positions (encoders) [rad], (6,).
            qd: measured (or estimated) joint velocities [rad/s], (6,), for ``ė``.
            tau_measured_prev: joint torque measured over the previous tick, ``τ(t − T_s)``
                [N·m], (6,).
            q_des, qd_des, qdd_des: desired position [rad], velocity [rad/s] and
                acceleration [rad/s²], (6,).
        """
        if (
            self.fused
            and self._started
            and _all_f64(q, qd, tau_measured_prev, q_des, qd_des, qdd_des)
        ):
            tau = np.empty(self.n)
            pd_only = self.config.pd_only
            if self._pack.arrays[13] is not self.m_bar:  # M̄ replaced: pack the new one
                self._pack = self._step_pack()
            if _tde_step(  # type: ignore[call-arg]
                self._pack.slots, q, self._inv_dt, self._inv_dt2, self._filtered,
                tau_measured_prev, not pd_only and self._tau_filter is not None, q_des, qd_des,
                qd, qdd_des, self._kp, self._kd, pd_only, self._limit is not None, tau,
            ):  # fmt: skip
                return tau
        qv = np.asarray(q, dtype=float)
        tau_prev = np.asarray(tau_measured_prev, dtype=float)
        if not self._started:
            self.reset(qv, tau_prev)
        _, qdd_prev = self._diff.update(qv)  # estimate of q̈(t − T_s)
        pd_only = self.config.pd_only
        if pd_only or self._tau_filter is None:
            tau_f = tau_prev
        else:
            tau_f = self._tau_filter.update(tau_prev)
        n = self.n
        tau = np.empty(n)
        limit = self._limit
        _tde_law(
            _f64(tau_f, n), qdd_prev, self.m_bar, _f64(q_des, n), _f64(qv, n), _f64(qd_des, n),
            _f64(qd, n), _f64(qdd_des, n), self._kp, self._kd, pd_only,
            _NO_LIMIT if limit is None else limit,
            limit is not None, self._h_hat, tau,
        )  # fmt: skip
        return tau

    @property
    def h_hat(self) -> FloatArray:
        """Last disturbance estimate ``Ĥ`` [N·m] (copy)."""
        return np.array(self._h_hat)

    @property
    def qdd_estimate(self) -> FloatArray:
        """Last acceleration estimate ``q̈(t − T_s)`` [rad/s²] (copy)."""
        return self._diff.acceleration


_NO_LIMIT = np.zeros(0)  # no torque limit (not read)
#: :func:`_tde_step`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`)
_STEP_PACK = "f1 f1 f1 f2 f1 f1 f2 f1 f1 f1 f1 f2 f1 f1 f1 f1"
_F64 = np.dtype(np.float64)
_NO_FILTER = (np.zeros(3), np.zeros((1, 1)), np.zeros(1))  # no torque filter (not read)


def _all_f64(*xs: object) -> bool:
    """Whether every argument is a float64 ndarray (the compiled step checks the lengths)."""
    for x in xs:
        if type(x) is not np.ndarray or x.dtype != _F64:
            return False
    return True


def _f64(x: ArrayLike, n: int) -> FloatArray:
    """``x`` as a float64 array of shape (n,) (itself when it is one; broadcast otherwise)."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (n,):
        return x
    return np.broadcast_to(np.asarray(x, dtype=float), (n,))


@nb.njit(cache=True)
def _tde_law(
    tau_f: np.ndarray,
    qdd_prev: np.ndarray,
    m_bar: np.ndarray,
    q_des: np.ndarray,
    q: np.ndarray,
    qd_des: np.ndarray,
    qd: np.ndarray,
    qdd_des: np.ndarray,
    kp: float,
    kd: float,
    pd_only: bool,
    limit: np.ndarray,
    has_limit: bool,
    h_hat: np.ndarray,
    out: np.ndarray,
) -> None:
    """Eqs. (17)–(19) per joint, NumPy's element-wise expressions in their order:
    ``Ĥ = τ_f − M̄ q̈(t − T)`` (0 with ``pd_only``), ``v = q̈_d + K_d ė + K_p e``,
    ``τ = M̄ v + Ĥ``, clipped to ``±limit`` as ``np.clip`` does."""
    for i in range(out.shape[0]):
        h = 0.0 if pd_only else tau_f[i] - m_bar[i] * qdd_prev[i]  # eq. (19)
        h_hat[i] = h
        v = qdd_des[i] + kd * (qd_des[i] - qd[i]) + kp * (q_des[i] - q[i])  # eq. (18)
        t = m_bar[i] * v + h  # eq. (17)
        if has_limit:
            lo, hi = -limit[i], limit[i]
            t = t if (t != t or t > lo) else lo
            t = t if (t != t or t < hi) else hi
        out[i] = t


@nb.njit(cache=True)
def _tde_step(  # type: ignore[no-untyped-def]
    P, q, inv_dt, inv_dt2, filtered, tau_prev, filter_tau, q_des, qd_des, qd, qdd_des, kp, kd,
    pd_only, has_limit, out,
):  # fmt: skip
    """:meth:`TimeDelayController.compute` after its first tick in one call, the calls its
    Python path makes in their order: the differentiator's step (:func:`~quadarm.estimation.
    filters._diff_step`: ``q̈(t − T_s)`` into ``acc``), the torque low-pass's
    (``_iir_step``, with ``filter_tau``; its output ``ty`` is ``τ_f``, else ``τ(t − T_s)``)
    and :func:`_tde_law`. ``P``: the controller's pack (:class:`~quadarm.packs.Pack`) of the
    differentiator's history, both low-passes' coefficients, states and outputs, the velocity
    and acceleration buffers, the torque filter's arrays, ``M̄``, the limit and ``Ĥ``, in that
    order. Returns False, having changed nothing, where an input is not of the arm's length
    (the Python path then broadcasts it)."""
    q1, q2, vc, vz, vy = f1(P, 0), f1(P, 1), f1(P, 2), f2(P, 3), f1(P, 4)
    ac, az, ay, vel, acc = f1(P, 5), f2(P, 6), f1(P, 7), f1(P, 8), f1(P, 9)
    tc, tz, ty = f1(P, 10), f2(P, 11), f1(P, 12)
    m_bar, limit, h_hat = f1(P, 13), f1(P, 14), f1(P, 15)
    n = out.shape[0]
    for x in (q, tau_prev, q_des, qd_des, qd, qdd_des):
        if x.ndim != 1 or x.shape[0] != n:
            return False
    _diff_step(q, q1, q2, inv_dt, inv_dt2, vc, vz, vy, ac, az, ay, filtered, vel, acc)
    if filter_tau:
        _iir_step(tau_prev, tc, tz, ty)
        _tde_law(ty, acc, m_bar, q_des, q, qd_des, qd, qdd_des, kp, kd, pd_only, limit,
                 has_limit, h_hat, out)  # fmt: skip
    else:
        _tde_law(tau_prev, acc, m_bar, q_des, q, qd_des, qd, qdd_des, kp, kd, pd_only, limit,
                 has_limit, h_hat, out)  # fmt: skip
    return True


def _as_batch(m22: ArrayLike) -> FloatArray:
    m = np.asarray(m22, dtype=float)
    if m.ndim == 2:
        m = m[None]
    if m.ndim != 3 or m.shape[1] != m.shape[2]:
        raise ConfigError(f"M22 has shape {m.shape}; valid: (n, n) or (N, n, n)")
    return m


def stability_norm(m22: ArrayLike, m_bar: ArrayLike) -> float:
    """``‖I − M₂₂⁻¹ M̄‖₂`` (spectral norm), the paper's TDE stability condition (< 1).

    ``m22`` is one joint-space inertia (n, n) [kg·m²] or a batch (N, n, n); for a batch the
    maximum over it is returned. ``m_bar`` is the diagonal of ``M̄`` (n,) [kg·m²].
    """
    m = _as_batch(m22)
    mb = np.asarray(m_bar, dtype=float)
    a = np.eye(m.shape[1]) - np.linalg.solve(m, np.broadcast_to(np.diag(mb), m.shape))
    return float(np.linalg.norm(a, ord=2, axis=(1, 2)).max())


def weighted_stability_norm(m22: ArrayLike, m_bar: ArrayLike) -> float:
    """``‖I − M̄^{1/2} M₂₂⁻¹ M̄^{1/2}‖₂``: the condition in the unit-independent ``M̄^{1/2}`` norm.

    Equals the spectral radius of ``I − M₂₂⁻¹M̄``; ``< 1`` ⟺ ``0 < M̄ < 2 M₂₂``. Batch as
    :func:`stability_norm` (maximum returned).
    """
    m = _as_batch(m22)
    s = np.sqrt(np.asarray(m_bar, dtype=float))
    b = s[:, None] * np.linalg.inv(m) * s[None, :]
    lam = np.linalg.eigvalsh(0.5 * (b + np.swapaxes(b, 1, 2)))
    return float(np.abs(1.0 - lam).max())


@dataclass(frozen=True)
class StabilityMargin:
    """How well a diagonal ``M̄`` satisfies the TDE condition over a set of configurations.

    Attributes:
        spectral_norm_max: max ``‖I − M₂₂⁻¹M̄‖₂`` (the paper's form) [-].
        weighted_norm_max: max ``‖I − M̄^{1/2}M₂₂⁻¹M̄^{1/2}‖₂`` [-]; margin = 1 − this.
        ratio_min, ratio_max: per joint, min/max of ``m̄_i / m_ii`` over the samples [-].
    """

    spectral_norm_max: float
    weighted_norm_max: float
    ratio_min: FloatArray
    ratio_max: FloatArray

    @property
    def margin(self) -> float:
        """``1 − weighted_norm_max``: > 0 means the condition holds on every sample."""
        return 1.0 - self.weighted_norm_max


def stability_margin(m22_samples: ArrayLike, m_bar: ArrayLike) -> StabilityMargin:
    """Evaluate ``m_bar`` (n,) [kg·m²] on inertia samples (N, n, n) [kg·m²]."""
    m = _as_batch(m22_samples)
    mb = np.asarray(m_bar, dtype=float)
    diag = np.diagonal(m, axis1=1, axis2=2)
    ratio = mb[None, :] / diag
    return StabilityMargin(
        spectral_norm_max=stability_norm(m, mb),
        weighted_norm_max=weighted_stability_norm(m, mb),
        ratio_min=ratio.min(axis=0),
        ratio_max=ratio.max(axis=0),
    )


def _weighted_norm_log(x: FloatArray, m_inv: FloatArray) -> float:
    """Max weighted norm for ``M̄ = diag(exp(x))`` given the inverse inertias (N, n, n)."""
    s = np.exp(0.5 * x)
    lam = np.linalg.eigvalsh(s[:, None] * m_inv * s[None, :])
    return float(np.abs(1.0 - lam).max())


def choose_m_bar(
    m22_samples: ArrayLike,
    rule: str = "minimax",
    alpha: float | None = None,
    max_evals: int = 3000,
) -> FloatArray:
    """A constant diagonal ``M̄`` (n,) [kg·m²] satisfying the stability condition on the samples.

    The condition used is the unit-independent one, :func:`weighted_stability_norm` < 1, i.e.
    ``0 < M̄ < 2 M₂₂`` at every sample (the paper's unweighted spectral norm cannot be met by a
    useful diagonal for the HyArm, see below). Its value ``ρ`` is also the worst per-tick
    contraction of the TDE acceleration error (``q̈ − v``), so smaller is better on both sides:
    ``1 − λ_min`` (small ``m̄``: slow, lagging TDE) and ``λ_max − 1`` (large ``m̄``: overshoot,
    instability at 2), λ the eigenvalues of ``M̄^{1/2} M₂₂⁻¹ M̄^{1/2}``.

    Rules:

    * ``"diagonal"``: ``m̄_i = α · min_k (M₂₂,k)_ii`` (each joint's smallest inertia, scaled).
      With ``β`` the eigenvalues of ``D^{1/2} M₂₂⁻¹ D^{1/2}`` over all samples (``D`` those
      minima), ``ρ = max(|1 − α β_min|, |1 − α β_max|)``; the default ``α = 2/(β_min + β_max)``
      minimises it, ``ρ = (β_max − β_min)/(β_max + β_min) < 1``. Pass ``alpha`` to override
      (valid ``0 < α < 2/β_max``). For the HyArm ``β_max ≈ 3.7`` (the coupled inertia has an
      eigenvalue below the smallest diagonal), so ``α ≈ 0.5`` and ρ ≈ 0.93; the shoulder gets
      ``m̄/m`` down to 0.08.
    * ``"minimax"`` (default): starting from the ``"diagonal"`` result, minimise ``ρ`` over
      the six diagonal entries (Nelder–Mead on ``log m̄``, at most ``max_evals`` evaluations;
      the result is never worse than the start). For the HyArm ρ ≈ 0.87, with shoulder
      ``m̄/m`` ≥ 0.2; this is the rule behind :data:`DEFAULT_M_BAR`.

    The paper's unweighted ``‖I − M₂₂⁻¹M̄‖₂`` is > 1 for both rules on the HyArm; a diagonal
    that meets it exists only with shoulder entries ~25× below the shoulder inertia (max 0.98),
    which makes the TDE lag and its tracking far worse. Use :func:`stability_margin` to report
    both norms.
    """
    m = _as_batch(m22_samples)
    d = np.diagonal(m, axis1=1, axis2=2).min(axis=0)
    if np.any(d <= 0):
        raise ConfigError("M22 samples have a non-positive diagonal; not an inertia matrix")
    if rule not in ("diagonal", "minimax"):
        raise ConfigError(f"rule={rule!r} is unknown; valid: 'diagonal', 'minimax'")
    inv = np.linalg.inv(m)
    m_inv: FloatArray = np.asarray(0.5 * (inv + np.swapaxes(inv, 1, 2)), dtype=float)
    s = np.sqrt(d)
    beta = np.linalg.eigvalsh(s[:, None] * m_inv * s[None, :])
    if alpha is None:
        alpha = 2.0 / (float(beta.min()) + float(beta.max()))
    else:
        check_range("alpha", alpha, 1e-9, 2.0 / float(beta.max()))
    m_bar = alpha * d
    if rule == "diagonal":
        return m_bar

    from scipy.optimize import minimize  # setup-time only, not per tick

    x0 = np.log(m_bar)
    res = minimize(
        _weighted_norm_log,
        x0,
        args=(m_inv,),
        method="Nelder-Mead",
        options={"maxfev": int(max_evals), "xatol": 1e-4, "fatol": 1e-6},
    )
    if float(res.fun) < _weighted_norm_log(x0, m_inv):
        return np.asarray(np.exp(res.x), dtype=float)
    return m_bar


__all__ = [
    "DEFAULT_M_BAR",
    "StabilityMargin",
    "TdeConfig",
    "TimeDelayController",
    "choose_m_bar",
    "stability_margin",
    "stability_norm",
    "weighted_stability_norm",
]
