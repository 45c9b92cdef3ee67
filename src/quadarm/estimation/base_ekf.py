"""Base-state estimation: a contact-aided invariant EKF (IMU propagation, leg kinematics update).

The filter is the right-invariant EKF of Hartley, Ghaffari, Eustice and Grizzle, "Contact-aided
invariant extended Kalman filtering for robot state estimation", IJRR 39(4), 2020 ("H20"
below), with the IMU biases appended as in its Section 6 ("imperfect" InEKF). Chosen over the
quaternion EKF of Bloesch et al. (RSS 2012) for two reasons that matter here:

* consistency: in invariant coordinates the linearised error dynamics of position, velocity,
  orientation and feet do not depend on the estimate (H20 Theorem 1 / eq. 37), so the filter
  does not gain spurious information on the unobservable yaw and absolute position — the
  inconsistency Bloesch et al. correct with an observability-constrained variant;
* cost: the measurement Jacobian of a foot is constant (``[0 0 I … −I …]``, H20 eq. 45), so per
  stance pattern it is built once; per tick there is no Jacobian to evaluate.

State: ``X ∈ SE_{2+4}(3)`` = trunk orientation R (trunk → world), velocity v and position p of
the trunk origin (world frame), the four feet ``d_i`` (world frame), plus the IMU biases
``b = (b_g, b_a)`` (trunk frame). The IMU is at the trunk origin, aligned with it.

Error: ``η = X̂ X⁻¹ ≈ exp(ξ)``, ``ξ = (ξ_R, ξ_v, ξ_p, ξ_d1 … ξ_d4)`` (21), bias error
``ζ = b̂ − b`` (6); covariance P (27×27) of ``(ξ, ζ)``.

Process (H20 eqs. 19–22, 40–41): ``Ṙ = R[ω̃ − b_g − n_g]×``, ``v̇ = R(ã − b_a − n_a) + g``,
``ṗ = v``, ``ḋ_i = u_i + R n_d,i`` (stance foot slip), ``ḃ = n_b`` (random walk). ``u_i`` is a
known input, zero in H20: the velocity of the measured point of a stance foot that rolls (the
centre of a foot sphere rolling with its lower leg,
:meth:`~quadarm.estimation.legs.ContactEstimator.foot_motion`, ≲ 2 cm/s). The mean is
propagated with the semi-implicit step of the plant's integrator,

    v⁺ = v + dt (R (ã − b_a) + g),   p⁺ = p + dt v⁺,   d_i⁺ = d_i + dt u_i,
    R⁺ = R Exp((ω̃ − b_g) dt),

(with the IMU sample of :class:`~quadarm.interfaces.ImuSample`: ``ã`` the step's mean specific
force, ``ω̃`` the rate it turned with). The error dynamics ``d/dt (ξ, ζ) = A (ξ, ζ) + G w`` have
(derived for ``ζ = b̂ − b``)

    A = [[A₀, −L R̂, −E_v R̂], [0, 0, 0]],   A₀: ξ̇_v = [g]× ξ_R, ξ̇_p = ξ_v,
    L = [I; [v̂]×; [p̂]×; [d̂_1]×; …; [d̂_4]×]   (21×3),  E_v selects the ξ_v rows,

i.e. the bias columns are ``−Ad_X̂`` applied to the bias (H20 eq. 41); ``u_i`` computed with R̂
adds ``ξ̇_d,i = [u_i]× ξ_R`` to the error dynamics, ≲ 2e-5 m/s per mrad of orientation error,
left out so that A₀ stays constant. The noise enters
through ``Ad_X̂``: ``G Q Gᵀ`` is ``σ_g² L Lᵀ`` plus ``σ_a² I`` on ξ_v and ``σ_d² I`` on the stance
feet (isotropic noises are unchanged by R̂). Discretised: ``Φ = exp(A₀ dt)`` exactly for the
constant block (``[g]× dt`` and ``½[g]× dt²``), first order for the bias columns, and
``Q_d = G Q Gᵀ dt``; ``P⁺ = Φ P Φᵀ + Q_d``.

Measurement (H20 eqs. 43–45): the leg kinematics of a stance foot,
``s̃_i = FK_i(q̃) = Rᵀ(d_i − p) + n_s``; the right-invariant innovation
``z_i = R̂ s̃_i − (d̂_i − p̂) ≈ ξ_p − ξ_d,i + R̂ n_s``, so ``H_i = [0, 0, I, … −I …, 0]``
(H20's sign is the opposite, with the opposite sign in the correction). With
``K = P Hᵀ (H P Hᵀ + σ_s² I)⁻¹`` and ``δ = K z``: ``X̂ ← exp(−δ_ξ) X̂`` (the exponential of
``SE_{2+4}(3)``: ``R ← Exp(−δ_R) R``, each column ``x ← Exp(−δ_R) x − J_l(−δ_R) δ_x``),
``b̂ ← b̂ − δ_ζ``, ``P ← (I − K H) P``.

Contact changes: a foot that touches down is (re)initialised from the kinematics,
``d̂_i = p̂ + R̂ s̃_i``, whose invariant error is ``ξ_d,i = ξ_p + R̂ n_s``: its rows and columns
of P become copies of ξ_p's, plus ``σ_s² I`` on its diagonal block (H20 Section 5.3). A foot in
swing is neither measured nor driven by slip noise; its block is overwritten at touchdown.

Kinematic noise: ``σ_s² = σ_fk² + σ_q² ‖J_i‖_F²/3`` per foot (encoder error ``σ_q`` through the
leg Jacobian at the reset pose, plus a kinematic-model term ``σ_fk``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.linalg import lapack

from quadarm.errors import ConfigError, SolverError, check_range
from quadarm.estimation.legs import GRAVITY_W, LegKinematics
from quadarm.interfaces import ImuMeasurement, ImuSample, Measurement
from quadarm.robots.description import RobotDescription

N_FEET = 4
DIM = 3 + 3 + 3 + 3 * N_FEET + 6  # ξ_R ξ_v ξ_p ξ_d(4) ζ_g ζ_a
_R, _V, _P, _D = slice(0, 3), slice(3, 6), slice(6, 9), 9
_BG, _BA = slice(21, 24), slice(24, 27)
_BITS = 1 << np.arange(N_FEET)  # stance pattern → integer
_ALL = np.ones(N_FEET, dtype=bool)
_XYZW = np.array([1, 2, 3, 0])  # MuJoCo's w x y z → x y z w
_dposv = lapack.dposv  # Cholesky solve of the SPD innovation covariance
#: Maps a vector x (3,) to its skew matrix [x]× flattened (9,): ``x @ _SKEW``.
_SKEW = np.zeros((3, 9))
for _i, _j, _k, _s in (
    (0, 2, 1, 1),
    (0, 1, 2, -1),
    (1, 0, 2, 1),
    (1, 2, 0, -1),
    (2, 1, 0, 1),
    (2, 0, 1, -1),
):
    _SKEW[_i, 3 * _j + _k] = _s


@dataclass(frozen=True)
class EkfConfig:
    """Noise model and initial uncertainty of :class:`InvariantEkf` (continuous-time densities).

    Attributes:
        gyro_noise: gyro white noise density [rad/s/√Hz].
        acc_noise: accelerometer white noise density [m/s²/√Hz].
        gyro_bias_walk: gyro bias random walk [rad/s²/√Hz].
        acc_bias_walk: accelerometer bias random walk [m/s³/√Hz].
        foot_slip: stance-foot velocity noise density [m/s/√Hz] (slip, rolling, compliance).
        kinematics_std_m: kinematic-model error of a foot position [m].
        encoder_std_rad: encoder error std [rad] (propagated through the leg Jacobian).
        init_tilt_std_rad, init_yaw_std_rad: initial roll/pitch and yaw std [rad].
        init_velocity_std: initial velocity std [m/s].
        init_position_std_m: initial position std [m].
        init_gyro_bias_std, init_acc_bias_std: initial bias std [rad/s], [m/s²].
    """

    gyro_noise: float = 3.5e-6
    acc_noise: float = 1.2e-3
    gyro_bias_walk: float = 1.5e-8
    acc_bias_walk: float = 1.8e-4
    foot_slip: float = 2e-3
    kinematics_std_m: float = 1e-3
    encoder_std_rad: float = 2.3e-5
    init_tilt_std_rad: float = 1e-3
    init_yaw_std_rad: float = 1e-3
    init_velocity_std: float = 1e-2
    init_position_std_m: float = 1e-3
    init_gyro_bias_std: float = 1e-5
    init_acc_bias_std: float = 1e-2

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            check_range(f"ekf.{name}", float(value), 0.0, 100.0)

    @classmethod
    def for_imu(cls, gyro: object, acc: object, **kw: float) -> EkfConfig:
        """Noise densities, bias walks and bias priors of a :class:`~quadarm.sim.imu.ImuSpec`'s
        gyro and accelerometer (duck-typed: ``noise_density``, ``rate_random_walk``,
        ``turn_on_bias_std``); small floors keep P positive definite for a perfect IMU."""

        def f(obj: object, name: str, floor: float) -> float:
            return max(float(getattr(obj, name)), floor)

        base = {
            "gyro_noise": f(gyro, "noise_density", 1e-7),
            "acc_noise": f(acc, "noise_density", 1e-5),
            "gyro_bias_walk": f(gyro, "rate_random_walk", 1e-9),
            "acc_bias_walk": f(acc, "rate_random_walk", 1e-7),
            "init_gyro_bias_std": f(gyro, "turn_on_bias_std", 1e-6),
            "init_acc_bias_std": f(acc, "turn_on_bias_std", 1e-5),
        }
        base.update(kw)
        return cls(**base)


def _exp_so3(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(Exp(w), J_l(w))`` of a rotation vector ``w`` [rad] (Rodrigues, series near 0)."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    t2 = x * x + y * y + z * z
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    K2 = K @ K
    if t2 < 1e-12:
        a, b, c = 1.0 - t2 / 6.0, 0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0
    else:
        t = math.sqrt(t2)
        a, b, c = math.sin(t) / t, (1.0 - math.cos(t)) / t2, (t - math.sin(t)) / (t2 * t)
    eye = np.eye(3)
    return eye + a * K + b * K2, eye + b * K + c * K2


class InvariantEkf:
    """The contact-aided invariant EKF of the module docstring, in the
    :class:`~quadarm.interfaces.BaseStateEstimator` role.

    Per tick: ``est = ekf.update(meas, contact)`` with ``meas`` an
    :class:`~quadarm.interfaces.ImuMeasurement` and ``contact`` the feet in contact (n_legs,)
    bool; it returns ``meas`` as a :class:`Measurement` with ``p_base_W``, ``v_base_W``,
    ``quat_base_xyzw``, ``R_base_to_world`` estimated and ``w_base_B`` the bias-corrected gyro.

    Args:
        desc: robot description (legs, foot frames; 4 legs).
        config: noise model (default: HyQ's KVH IMU, :meth:`EkfConfig.for_imu`).
        legs: a :class:`LegKinematics` to share (default: its own).
    """

    def __init__(
        self,
        desc: RobotDescription,
        config: EkfConfig | None = None,
        legs: LegKinematics | None = None,
    ) -> None:
        if len(desc.legs) != N_FEET:
            raise ConfigError(f"legs={desc.legs!r}: the estimator needs {N_FEET} legs")
        self.config = cfg = config if config is not None else EkfConfig()
        self.legs = legs if legs is not None else LegKinematics(desc)
        self.n_leg_joints = desc.n_leg_joints
        self.T = np.zeros((2 + N_FEET, 3))  # rows: v, p, d_1 … d_4 (world frame)
        self.b = np.zeros(6)  # b_g, b_a
        self.P = np.eye(DIM)
        self.contact = np.zeros(N_FEET, dtype=bool)
        self._mask = 0
        self._sigma_s2 = np.full(N_FEET, cfg.kinematics_std_m**2)
        self._Phi = np.eye(DIM)
        self._L = np.zeros((3 * (2 + N_FEET) + 3, 3))
        self._L[:3] = np.eye(3)
        self._H: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._B = np.zeros((3 * N_FEET, DIM + 1))
        self._quat = np.array([1.0, 0.0, 0.0, 0.0])
        self._R_flat = np.eye(3).ravel()  # R is a view of it, updated in place
        self._dt = -1.0
        self._g_dt = np.zeros(3)
        self._t = 0.0
        self.feet_B = np.zeros((N_FEET, 3))

    @property
    def R(self) -> np.ndarray:
        """Estimated R_base_to_world (a view: updated in place each tick)."""
        return self._R_flat.reshape(3, 3)

    # ------------------------------------------------------------------ set-up
    def _set_dt(self, dt: float) -> None:
        """Constant parts of Φ and Q_d for the period ``dt`` [s]."""
        cfg = self.config
        g = GRAVITY_W
        gx = np.array([[0.0, -g[2], g[1]], [g[2], 0.0, -g[0]], [-g[1], g[0], 0.0]])
        Phi = np.eye(DIM)
        Phi[_V, _R] = gx * dt
        Phi[_P, _R] = 0.5 * gx * dt * dt
        Phi[_P, _V] = np.eye(3) * dt
        self._Phi = Phi
        q = np.zeros(DIM)
        q[_V] = cfg.acc_noise**2
        q[_BG] = cfg.gyro_bias_walk**2
        q[_BA] = cfg.acc_bias_walk**2
        # the diagonal of Q_d for each stance pattern (bit i: foot i slips with σ_d)
        self._q_diag = np.tile(q * dt, (1 << N_FEET, 1))
        for mask in range(1 << N_FEET):
            for i in range(N_FEET):
                if mask >> i & 1:
                    self._q_diag[mask, _D + 3 * i : _D + 3 * i + 3] += cfg.foot_slip**2 * dt
        self._q_gyro = cfg.gyro_noise**2 * dt
        self._g_dt = GRAVITY_W * dt
        self._dt = dt

    def _observation(self, mask: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Hᵀ (27 × 3m), the feet and the noise matrix ``σ_s² I`` of the stance pattern
        ``mask`` (bit i: foot i), built once per pattern and per reset."""
        if mask not in self._H:
            feet = np.array([i for i in range(N_FEET) if mask >> i & 1])
            H = np.zeros((3 * len(feet), DIM))
            for r, i in enumerate(feet):
                H[3 * r : 3 * r + 3, _P] = np.eye(3)
                H[3 * r : 3 * r + 3, _D + 3 * i : _D + 3 * i + 3] = -np.eye(3)
            noise = np.diag(np.repeat(self._sigma_s2[feet], 3))
            self._H[mask] = (np.ascontiguousarray(H.T), feet, noise)
        return self._H[mask]

    def reset(self, meas: Measurement, contact: np.ndarray | None = None) -> None:
        """Start from ``meas``: its base pose where finite (else at the origin, level from the
        accelerometer, yaw 0), at rest, biases 0, every foot (``contact``) at its kinematics."""
        cfg = self.config
        q_legs = meas.q[: self.n_leg_joints]
        p = np.asarray(meas.p_base_W, dtype=float)
        R = np.asarray(meas.R_base_to_world, dtype=float)
        if not np.all(np.isfinite(R)):
            if not isinstance(meas, ImuMeasurement):
                raise ConfigError("reset: the measurement has no orientation and no IMU sample")
            R = _level_from_acc(meas.imu.acc_B)
        mujoco.mju_mat2Quat(self._quat, np.ascontiguousarray(R).ravel())
        mujoco.mju_normalize4(self._quat)
        mujoco.mju_quat2Mat(self._R_flat, self._quat)
        self._H.clear()  # the noise matrices depend on the reset pose
        self.T[:] = 0.0
        self.T[0] = meas.v_base_W if np.all(np.isfinite(meas.v_base_W)) else 0.0
        self.T[1] = p if np.all(np.isfinite(p)) else 0.0
        self.b[:] = 0.0
        s = self.legs.update(q_legs, self.R.T @ GRAVITY_W)
        jn2 = np.einsum("kij,kij->k", self.legs.J, self.legs.J)
        self._sigma_s2 = cfg.kinematics_std_m**2 + cfg.encoder_std_rad**2 * jn2 / 3.0
        P = np.zeros((DIM, DIM))
        # orientation: tilt and yaw in the world frame (the right-invariant ξ_R is world-frame)
        P[_R, _R] = np.diag([cfg.init_tilt_std_rad**2] * 2 + [cfg.init_yaw_std_rad**2])
        P[_V, _V] = cfg.init_velocity_std**2 * np.eye(3)
        P[_P, _P] = cfg.init_position_std_m**2 * np.eye(3)
        P[_BG, _BG] = cfg.init_gyro_bias_std**2 * np.eye(3)
        P[_BA, _BA] = cfg.init_acc_bias_std**2 * np.eye(3)
        self.P = P
        self.contact[:] = False
        self._touchdown(np.ones(N_FEET, dtype=bool) if contact is None else contact, s)
        self._t = float(meas.t)

    def _touchdown(self, new: np.ndarray, s_B: np.ndarray) -> None:
        """(Re)initialise the feet in ``new`` from the kinematics ``s_B`` (H20 Section 5.3)."""
        P = self.P
        for i in np.flatnonzero(new):  # at most 4 feet, only at touchdowns
            c = slice(_D + 3 * i, _D + 3 * i + 3)
            self.T[2 + i] = self.T[1] + self.R @ s_B[i]
            P[c, :] = P[_P, :]
            P[:, c] = P[:, _P]
            P[c, c] = P[_P, _P] + self._sigma_s2[i] * np.eye(3)
        self.contact |= new
        self._mask = int(self.contact @ _BITS)

    # ------------------------------------------------------------------ one tick
    def propagate(self, imu: ImuSample, foot_drift_W: np.ndarray | None = None) -> None:
        """IMU step: mean (semi-implicit) and covariance (``Φ P Φᵀ + Q_d``); ``foot_drift_W``
        (4, 3) [m/s]: the stance feet's predicted velocity (world frame; e.g. the foot
        sphere's rolling, :meth:`~quadarm.estimation.legs.ContactEstimator.foot_motion`), the
        mean of ``ḋ_i`` (None: 0)."""
        dt = imu.dt
        if dt != self._dt:
            self._set_dt(dt)
        R, T, b = self.R, self.T, self.b
        # Φ's bias columns with the prior estimate: −L R̂ dt (gyro), −R̂ dt on ξ_v (acc)
        L = self._L
        L[3:] = (T @ _SKEW).reshape(-1, 3)  # [v]×, [p]×, [d_i]× stacked
        Phi = self._Phi
        Rm = Phi[_V, _BA]
        np.multiply(R, -dt, out=Rm)
        np.matmul(L, Rm, out=Phi[:21, _BG])
        P = Phi @ self.P @ Phi.T
        P[:21, :21] += self._q_gyro * (L @ L.T)  # G Q Gᵀ of the gyro noise: σ_g² L Lᵀ
        P.flat[:: DIM + 1] += self._q_diag[self._mask]  # acc, bias walks, stance-foot slip
        self.P = P
        # mean: v⁺ = v + dt (R f + g), p⁺ = p + dt v⁺, R⁺ = R Exp(ω dt)
        T[0] += R @ ((imu.acc_B - b[3:]) * dt) + self._g_dt
        T[1] += dt * T[0]
        if foot_drift_W is not None:
            T[2:] += np.where(self.contact[:, None], foot_drift_W * dt, 0.0)
        mujoco.mju_quatIntegrate(self._quat, imu.gyro_B - b[:3], dt)
        mujoco.mju_quat2Mat(self._R_flat, self._quat)

    def correct(self, s_B: np.ndarray, contact: np.ndarray) -> None:
        """Leg-kinematics update with the feet ``s_B`` (4, 3) in the trunk frame."""
        c = np.asarray(contact, dtype=bool)
        measured = self._mask
        if c.tobytes() != self.contact.tobytes():  # a contact change (cheap test per tick)
            new = c & ~self.contact
            if new.any():  # initialised from this very measurement: measured from the next tick
                self._touchdown(new, s_B)
            self.contact = c.copy()
            self._mask = int(c @ _BITS)
            measured = int((c & ~new) @ _BITS)
        if measured == 0:
            return
        Ht, feet, noise = self._observation(measured)
        T, P = self.T, self.P
        # z_i = R̂ s̃_i − (d̂_i − p̂) for the measured feet
        z_all = s_B @ self.R.T
        z_all -= T[2:]
        z_all += T[1]
        n = 3 * len(feet)
        B = self._B[:n]
        B[:, 27] = z_all.ravel() if n == 3 * N_FEET else z_all[feet].ravel()
        PHt = P @ Ht
        B[:, :27] = PHt.T
        S = Ht.T @ PHt + noise
        _, X, info = _dposv(S, B, overwrite_a=1)  # S⁻¹ [H P, z]
        if info != 0:
            raise SolverError(f"InvariantEkf: innovation covariance not positive (info={info})")
        Y = PHt @ X  # [K H P, K z]
        P -= Y[:, :27]
        delta = Y[:, 27]
        # X̂ ← exp(−δ_ξ) X̂: R ← Exp(−δ_R) R = R Exp(−R̂ᵀ δ_R); columns x ← Exp(−δ_R) x − J_l δ_x
        R0 = self.R.copy()
        mujoco.mju_quatIntegrate(self._quat, R0.T @ -delta[:3], 1.0)
        mujoco.mju_quat2Mat(self._R_flat, self._quat)
        K = (delta[:3] @ _SKEW).reshape(3, 3)  # [δ_R]×; J_l(−δ_R)ᵀ ≈ I + ½[δ_R]× (first order)
        dx = delta[3:21].reshape(-1, 3)
        T[:] = T @ (R0 @ self.R.T) - dx - 0.5 * (dx @ K)
        self.b -= delta[21:]

    def update(self, meas: Measurement, contact: np.ndarray | None = None) -> Measurement:
        """One tick: propagate with ``meas.imu``, correct with the stance feet, return ``meas``
        with the base estimates (see the class docstring). ``contact=None``: all feet."""
        if not isinstance(meas, ImuMeasurement):
            raise ConfigError("InvariantEkf.update needs an ImuMeasurement (real sensors)")
        self.propagate(meas.imu)
        s = self.legs.feet(meas.q[: self.n_leg_joints])
        self.feet_B = s
        c = _ALL if contact is None else np.asarray(contact, dtype=bool)
        self.correct(s, c)
        return self.estimate(meas)

    def estimate(self, meas: Measurement) -> Measurement:
        """``meas`` with the current estimates of the base fields."""
        return Measurement(
            t=meas.t,
            q=meas.q,
            qd=meas.qd,
            tau=meas.tau,
            p_base_W=self.T[1].copy(),
            quat_base_xyzw=self._quat[_XYZW],
            R_base_to_world=self.R.copy(),
            v_base_W=self.T[0].copy(),
            w_base_B=meas.w_base_B - self.b[:3],
        )

    # ------------------------------------------------------------------ diagnostics
    def base_error(self, R: np.ndarray, v: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The invariant error (ξ_R, ξ_v, ξ_p) (9,) of the estimate against a true state:
        ``η = X̂ X⁻¹`` restricted to (R, v, p), ``ξ = log(η)``."""
        eta_R = self.R @ R.T
        phi = _log_so3(eta_R)
        _, Jl = _exp_so3(phi)
        t = np.stack([self.T[0] - eta_R @ v, self.T[1] - eta_R @ p])
        return np.concatenate([phi, np.linalg.solve(Jl, t.T).T.ravel()])

    def base_nees(self, R: np.ndarray, v: np.ndarray, p: np.ndarray) -> float:
        """Normalised estimation error squared of (R, v, p): ``ξᵀ P₉⁻¹ ξ`` (χ² with 9 dof)."""
        e = self.base_error(R, v, p)
        return float(e @ np.linalg.solve(self.P[:9, :9], e))


def _log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector of ``R`` (small and moderate angles; the estimator's errors)."""
    c = max(-1.0, min(1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    t = math.acos(c)
    return v if t < 1e-8 else v * (t / math.sin(t))


def _level_from_acc(acc_B: np.ndarray) -> np.ndarray:
    """Trunk orientation with yaw 0 whose gravity agrees with the specific force ``acc_B``."""
    z = np.asarray(acc_B, dtype=float)
    z = z / np.linalg.norm(z)  # world z in the trunk frame (at rest f = −Rᵀ g)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z])  # rows: world axes in the trunk frame → R_base_to_world


__all__ = ["EkfConfig", "InvariantEkf"]
