"""Impedance and force control of the hand on the time-delay estimate (beyond the paper: the arm
as a fifth limb, item 3; the paper's future work, Section VII: "compliant when interacting with
the environment but stiff otherwise").

Target dynamics of the hand position ``x`` about its reference ``x_r`` (per axis of the
impedance frame, the trunk's or the world's), with the external force ``F`` the environment
applies on the hand::

    M_d ë + D ė + K e = F,     e = x − x_r,  M_d, D, K diagonal                         (I1)

The arm runs the paper's time-delay controller, eqs. (17)–(19): ``τ = M̄ v + Ĥ`` with
``Ĥ = τ(t − T_s) − M̄ q̈(t − T_s)``. Because (16) holds for every torque, ``Ĥ_k = H_{k−1}``
exactly, and the closed loop is ``M̄ (q̈_k − v_k) = −(H_k − H_{k−1})``: the arm's acceleration
follows ``v`` whatever its dynamics, up to the change of ``H`` over one tick. So the impedance
only has to choose ``v`` — the joint acceleration that gives the hand the acceleration (I1)
asks for (``J`` the hand Jacobian in the trunk frame, ``J̇ q̇`` its drift)::

    ẍ_d = ẍ_r + M_d⁻¹ (F − D ė − K e)                                                  (I2)
    v   = J⁺ (ẍ_d − J̇ q̇) + (I − J⁺J) v_posture,   J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹               (I3)

with the hand's orientation held stiffly (``ω̇_d = −K_R e_R − D_R ω``, ``K_R = ω_R²``,
``D_R = 2ζ_R ω_R``) and, for an arm with more than six joints, the null space pulled towards the
joint reference with the TDE's gains (eq. 18). The TDE is then called with ``q_d = q``,
``q̇_d = q̇`` and ``q̈_d = v`` (its PD terms vanish), so nothing of the arm's model is used: only
its kinematics (``J``, ``J̇ q̇``, forward kinematics) and the constant ``M̄``.

Which ``F``. The external force is part of ``H`` (eq. 15's ``τ_ext = −Jᵀ F``), and the TDE
cancels all of ``H`` one tick late: with ``F`` left out of (I2) the hand rejects a slowly
varying force completely (``Λ̄ ë + D ė + K e = 0``, infinite static stiffness, ``Λ̄`` the
apparent inertia of ``M̄``). ``F`` cannot be taken out of ``Ĥ`` without a model of the rest of
``H`` (gravity, the legs' coupling ``M₂₁ q̈_legs``), which is what the time-delay controller is
there to avoid; a model-based estimate as in eq. (20) would bring that model back. So ``F`` is
**measured**: a wrist force/torque sensor's reading in the hand frame (the plant models one,
:class:`quadarm.sim.hand_wrench.HandWrenchSensor`), rotated into the impedance frame with the
forward kinematics. With ``F`` measured, the TDE is applied to the arm's internal dynamics only
(``τ + Jᵀ w = M̄ q̈ + H'``, ``H' = H + Jᵀ w``, ``w`` the measured wrench)::

    τ = M̄ v + Ĥ' − Jᵀ w(t),   Ĥ' = F_lp[τ + Jᵀ w − M̄ q̈](t − T_s)                       (I5)

so ``F`` acts on the hand only through (I2): with the TDE's 50 Hz filters on ``τ`` and ``q̈``
(eq. 19's filtered form, :mod:`quadarm.control.tde`), the plain ``Ĥ`` would see a force step
late and the hand would feel it twice for those milliseconds (measured on the perfect
fixed-base arm: 13–29 % overshoot of the step response at 200–1000 N/m; with (I5) ≤ 3 %).
Because the TDE integrates the torque until ``v = 0``, the static stiffness is ``K`` exactly
whatever ``M̄`` and the plant (``e = F / K`` when ``ë = ė = 0``); ``M_d`` and ``D`` are met as far
as the TDE realises ``q̈ = v`` (its filters and the torque loop).

Force control along a normal ``n`` (the direction the hand pushes, unit, impedance frame): the
impedance's set point is pushed through the surface by the commanded force over the normal
stiffness, plus an integral of the force error, so the target dynamics stay (I1)::

    x_r ← x_r + n (F_d + F_I) / K_n,   Ḟ_I = k_I (F_d − F_c),   F_c = −nᵀ F             (I4)

At rest (I1) gives ``K_n (x_r,n + (F_d + F_I)/K_n − x_n) = F_c``; the integral removes what the
surface's own compliance and a set point not exactly on the surface leave. In free motion
(no force task) the hand is the stiff impedance; the task switches a direction to force control
(:meth:`HandImpedance.set_force`) and back (:meth:`HandImpedance.clear_force`).

Cost per tick: one forward kinematics with velocities, one Jacobian, one 6×6 solve (no Python
loop over joints).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numba as nb
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from quadarm.control.so3 import cross3
from quadarm.control.tde import TdeConfig, TimeDelayController
from quadarm.errors import ConfigError, check_positive, check_range
from quadarm.estimation.filters import LowPassConfig, make_lowpass
from quadarm.model import native
from quadarm.model.robot_model import arm_model
from quadarm.robots.description import RobotDescription

FloatArray = NDArray[np.float64]
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: What the impedance's axes and targets are expressed in.
Frame = Literal["trunk", "world"]
FRAMES: tuple[str, ...] = ("trunk", "world")


def _triple(name: str, value: tuple[float, ...], low: float, high: float, unit: str) -> None:
    if len(value) != 3:
        raise ConfigError(f"{name}={value!r} needs 3 values (x, y, z); valid: 3 numbers")
    for i, v in enumerate(value):
        check_range(f"{name}[{i}]", float(v), low, high, unit)


@dataclass(frozen=True)
class ImpedanceConfig:
    """Cartesian impedance of the hand, target dynamics (I1) (see the module doc).

    Attributes:
        stiffness_N_per_m: ``K`` per axis of the impedance frame [N/m] (1 … 1e5).
        damping_Ns_per_m: ``D`` per axis [N·s/m] (0 … 1e4); ``None``: critical damping,
            ``2 √(K M_d)``.
        mass_kg: target inertia ``M_d`` per axis [kg] (0.1 … 100).
        frame: ``trunk`` (axes and targets in the trunk frame) or ``world`` (world axes; the
            base pose and velocity come from the task each tick).
        rot_omega_n: natural frequency of the orientation hold [rad/s].
        rot_zeta: damping ratio of the orientation hold [-].
        force_ki: integral gain ``k_I`` of the force error (I4) [1/s].
        dls_damping: ``λ`` of the damped least-squares inverse (I3) [-] (m and rad rows).
        wrench_cutoff_hz: cutoff of the 2nd-order Butterworth low-pass on the wrist sensor's
            reading [Hz] (10 … 400; ``None``: the raw reading); both its uses, (I2) and the
            cancellation (I5), take the filtered wrench (see :class:`ImpedanceArmController`).
    """

    stiffness_N_per_m: tuple[float, float, float] = (500.0, 500.0, 500.0)
    damping_Ns_per_m: tuple[float, float, float] | None = None
    mass_kg: tuple[float, float, float] = (2.5, 2.5, 2.5)
    frame: Frame = "trunk"
    rot_omega_n: float = 25.0
    rot_zeta: float = 1.0
    force_ki: float = 5.0
    dls_damping: float = 1e-3
    wrench_cutoff_hz: float | None = 50.0

    def __post_init__(self) -> None:
        _triple("stiffness_N_per_m", self.stiffness_N_per_m, 1.0, 1e5, "N/m")
        if self.damping_Ns_per_m is not None:
            _triple("damping_Ns_per_m", self.damping_Ns_per_m, 0.0, 1e4, "N·s/m")
        _triple("mass_kg", self.mass_kg, 0.1, 100.0, "kg")
        if self.frame not in FRAMES:
            raise ConfigError(f"impedance frame {self.frame!r} is unknown; valid: trunk, world")
        check_range("rot_omega_n", self.rot_omega_n, 0.1, 200.0, "rad/s")
        check_range("rot_zeta", self.rot_zeta, 0.05, 10.0)
        check_range("force_ki", self.force_ki, 0.0, 1e3, "1/s")
        check_range("dls_damping", self.dls_damping, 0.0, 1.0)
        if self.wrench_cutoff_hz is not None:
            check_range("wrench_cutoff_hz", self.wrench_cutoff_hz, 10.0, 400.0, "Hz")

    @property
    def K(self) -> FloatArray:
        """``K`` [N/m] (3,)."""
        return np.array(self.stiffness_N_per_m, dtype=float)

    @property
    def M(self) -> FloatArray:
        """``M_d`` [kg] (3,)."""
        return np.array(self.mass_kg, dtype=float)

    @property
    def D(self) -> FloatArray:
        """``D`` [N·s/m] (3,): the given one, else critical ``2 √(K M_d)``."""
        if self.damping_Ns_per_m is not None:
            return np.array(self.damping_Ns_per_m, dtype=float)
        return 2.0 * np.sqrt(self.K * self.M)


@nb.njit(cache=True)
def _solve(A: FloatArray, b: FloatArray) -> FloatArray:
    """``np.linalg.solve`` compiled: LAPACK's ``dgesv`` as NumPy calls it, the same values
    (tests/test_impedance.py), without NumPy's ≈ 9 µs of wrapping on a 6×6 system; a matrix
    ``b`` gives an F-ordered result."""
    return np.linalg.solve(A, b)  # type: ignore[return-value]


class ArmKinematics:
    """The hand's pose, Jacobian and Jacobian drift in the trunk frame from the arm's joints.

    Built on a fixed-root Pinocchio model whose root is the trunk (or the arm's base);
    ``arm_joints`` names the joints in actuated order, ``ee_frame`` the hand frame.
    """

    def __init__(self, model: pin.Model, ee_frame: str, arm_joints: tuple[str, ...]) -> None:
        self.model = model
        self.data = model.createData()
        if not model.existFrame(ee_frame):
            raise ConfigError(f"frame {ee_frame!r} is not in the arm model")
        self.ee_id = model.getFrameId(ee_frame)
        self.q_idx = np.array([model.idx_qs[model.getJointId(j)] for j in arm_joints])
        self.v_idx = np.array([model.idx_vs[model.getJointId(j)] for j in arm_joints])
        self.n = len(arm_joints)
        self._q = pin.neutral(model)
        self._v = np.zeros(model.nv)
        self._a = np.zeros(model.nv)
        #: :meth:`update`'s Pinocchio calls in one compiled call (None: the bindings;
        #: model/native.py)
        self.kernel = native.arm_kernel(model, self.data, self.ee_id, self.q_idx, self.v_idx)

    @classmethod
    def from_description(cls, desc: RobotDescription) -> ArmKinematics:
        """The arm of ``desc`` with its leg joints locked at home (the root is the trunk)."""
        return cls(arm_model(desc), desc.ee_frame, tuple(desc.arm_joints))

    def update(
        self, q: FloatArray, qd: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(p_B [m] (3,), R_B (3, 3), J (6, n) trunk-aligned [linear; angular], J̇q̇ (6,))``
        at joint angles ``q`` [rad] and rates ``qd`` [rad/s] (actuated order)."""
        if self.kernel is not None:  # the same Pinocchio calls on the same data, in C++
            # J written as its transpose, so that J is F-ordered as the bindings' fancy-indexed
            # result is (the products below then reach the same BLAS kernels, the same bits)
            p, R, Jt, drift = np.empty(3), np.empty((3, 3)), np.empty((self.n, 6)), np.empty(6)
            self.kernel.run(
                np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qd, dtype=float),
                self._q, self._v, p, R, Jt, drift,
            )  # fmt: skip
            return p, R, Jt.T, drift
        m, d = self.model, self.data
        self._q[self.q_idx] = q
        self._v[self.v_idx] = qd
        pin.forwardKinematics(m, d, self._q, self._v, self._a)
        # the joint Jacobians from those placements: no second kinematics pass, the same bits
        # as computeJointJacobians(m, d, q) (tests/test_impedance.py)
        pin.computeJointJacobians(m, d)
        pin.updateFramePlacements(m, d)
        T = d.oMf[self.ee_id]
        J = pin.getFrameJacobian(m, d, self.ee_id, LWA)[:, self.v_idx]
        drift = pin.getFrameClassicalAcceleration(m, d, self.ee_id, LWA)  # q̈ = 0: J̇ q̇
        return (
            T.translation.copy(),
            T.rotation.copy(),
            J,
            np.concatenate([drift.linear, drift.angular]),
        )


@dataclass
class BaseState:
    """The trunk's pose and velocity the task gives a world-frame impedance.

    Attributes:
        p_W: trunk origin [m]. R_W: R_base_to_world. v_W: trunk velocity [m/s] (world).
        w_B: trunk angular velocity [rad/s] (trunk frame, the gyro's).
    """

    p_W: FloatArray
    R_W: FloatArray
    v_W: FloatArray
    w_B: FloatArray


class HandImpedance:
    """The law (I1)–(I4): the joint acceleration ``v`` for the TDE from the hand's state, the
    measured external force and the task (see the module doc)."""

    def __init__(self, kin: ArmKinematics, config: ImpedanceConfig | None = None) -> None:
        self.kin = kin
        self.config = config if config is not None else ImpedanceConfig()
        c = self.config
        self.K, self.D, self.M_inv = c.K, c.D, 1.0 / c.M
        self.kr, self.dr = c.rot_omega_n**2, 2.0 * c.rot_zeta * c.rot_omega_n
        self.rows = 6 if kin.n >= 6 else 3  # position only for an arm with fewer joints
        self.base = BaseState(np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3))
        self.x_ref = np.zeros(3)
        self.xd_ref = np.zeros(3)
        self.xdd_ref = np.zeros(3)
        self.R_ref: FloatArray | None = None
        self.normal: FloatArray | None = None
        self.force_N = 0.0
        self.force_integral_N = 0.0
        #: the last tick's hand position [m], force [N] (impedance frame) and contact force [N]
        self.x = np.zeros(3)
        self.f_ext = np.zeros(3)
        self.contact_force_N = 0.0
        self.tau_ext = np.zeros(kin.n)
        self._dls: tuple[tuple[int, float], FloatArray] | None = None  # (rows, λ), λ² I
        self._eye_n = np.eye(kin.n)
        self._eye_n.flags.writeable = False

    def _damping_matrix(self, rows: int) -> FloatArray:
        """``λ² I`` (rows × rows) of (I3)'s damped least squares, made when ``λ`` changes."""
        lam = self.config.dls_damping
        if self._dls is None or self._dls[0] != (rows, lam):
            m = lam**2 * np.eye(rows)
            m.flags.writeable = False
            self._dls = ((rows, lam), m)
        return self._dls[1]

    # ------------------------------------------------------------------ the task
    def set_target(
        self,
        x_ref: ArrayLike,
        xd_ref: ArrayLike | None = None,
        xdd_ref: ArrayLike | None = None,
        R_ref: ArrayLike | None = None,
    ) -> None:
        """The hand's reference in the impedance frame: position [m], velocity [m/s],
        acceleration [m/s²] and orientation (``None``: keep the last one; at the start, the
        hand's own)."""
        self.x_ref = np.asarray(x_ref, dtype=float).reshape(3)
        self.xd_ref = np.zeros(3) if xd_ref is None else np.asarray(xd_ref, float).reshape(3)
        self.xdd_ref = np.zeros(3) if xdd_ref is None else np.asarray(xdd_ref, float).reshape(3)
        if R_ref is not None:
            self.R_ref = np.asarray(R_ref, dtype=float).reshape(3, 3)

    def set_gains(
        self,
        stiffness: ArrayLike | None = None,
        damping: ArrayLike | None = None,
        mass: ArrayLike | None = None,
    ) -> None:
        """Change ``K`` [N/m], ``D`` [N·s/m] and ``M_d`` [kg] per axis (3,) during a run (the
        task's switch between free motion and contact); ``None`` keeps a value."""
        for name, value, low in (("stiffness", stiffness, 1.0), ("damping", damping, 0.0),
                                 ("mass", mass, 0.1)):  # fmt: skip
            if value is None:
                continue
            v = np.asarray(value, dtype=float).reshape(3)
            if not np.all(np.isfinite(v)) or np.any(v < low):
                raise ConfigError(f"impedance {name}={value!r}; valid: 3 finite values ≥ {low:g}")
            if name == "stiffness":
                self.K = v
            elif name == "damping":
                self.D = v
            else:
                self.M_inv = 1.0 / v

    def set_base(self, base: BaseState) -> None:
        """The trunk's state (world frame only; the trunk frame needs none)."""
        self.base = base

    def set_force(self, normal: ArrayLike, force_N: float) -> None:
        """Regulate the contact force along ``normal`` (unit after normalising; the direction
        the hand pushes, impedance frame) to ``force_N`` [N] ≥ 0 (I4); the integral restarts."""
        n = np.asarray(normal, dtype=float).reshape(3)
        norm = float(np.linalg.norm(n))
        if not norm > 1e-9:
            raise ConfigError(f"force normal {normal!r} has no direction; valid: a nonzero vector")
        check_range("contact force", float(force_N), 0.0, 1e4, "N")
        self.normal = n / norm
        self.force_N = float(force_N)
        self.force_integral_N = 0.0

    def clear_force(self) -> None:
        """Back to the impedance alone in every direction."""
        self.normal = None
        self.force_N = 0.0
        self.force_integral_N = 0.0

    # ------------------------------------------------------------------ the law
    def acceleration(
        self,
        q: FloatArray,
        qd: FloatArray,
        wrench_hand: FloatArray,
        dt: float,
        posture: FloatArray,
    ) -> FloatArray:
        """``v`` [rad/s²] (n,) from joint angles [rad] and rates [rad/s], the external wrench on
        the hand in the hand frame (force [N], torque about the hand point [N·m]) (6,), the
        period [s] and the posture's acceleration [rad/s²] (null space). Also sets
        :attr:`tau_ext`, the joint torque of that wrench, ``Jᵀ w`` [N·m]."""  # fmt: skip
        p_B, R_B, J, drift = self.kin.update(q, qd)
        xd_B = J[:3] @ qd
        w_B = J[3:] @ qd
        F_B = R_B @ wrench_hand[:3]
        self.tau_ext = J[:3].T @ F_B + J[3:].T @ (R_B @ wrench_hand[3:])
        if self.config.frame == "world":
            b = self.base
            R = b.R_W
            w_base_W = R @ b.w_B
            x = b.p_W + R @ p_B
            xd = b.v_W + cross3(w_base_W, R @ p_B) + R @ xd_B
            F = R @ F_B
            R_hand = R @ R_B
            w_hand = w_base_W + R @ w_B
        else:
            R = None
            x, xd, F, R_hand, w_hand = p_B, xd_B, F_B, R_B, w_B
        if self.R_ref is None:
            self.R_ref = R_hand.copy()
        x_ref = self.x_ref
        if self.normal is not None:  # (I4): the set point pushed through by the force
            n = self.normal
            k_n = float(n @ (self.K * n))
            self.contact_force_N = -float(n @ F)
            self.force_integral_N += (
                dt * self.config.force_ki * (self.force_N - self.contact_force_N)
            )
            # np.clip's value on a float (NaN passes through either way), without its dispatch
            self.force_integral_N = min(
                max(float(self.force_integral_N), -self.force_N - 50.0), self.force_N + 50.0
            )
            x_ref = x_ref + n * (self.force_N + self.force_integral_N) / k_n
        e = x - x_ref
        ed = xd - self.xd_ref
        a_lin = self.xdd_ref + self.M_inv * (F - self.D * ed - self.K * e)  # (I2)
        e_rot = pin.log3(R_hand @ self.R_ref.T)  # R_hand = exp(e_rot) R_ref
        a_rot = -self.kr * e_rot - self.dr * w_hand
        if R is not None:  # world → trunk; the trunk's own acceleration is not compensated
            a_lin = R.T @ a_lin
            a_rot = R.T @ a_rot
        self.x, self.f_ext = x, F
        rows = self.rows
        a_task = np.concatenate([a_lin, a_rot])[:rows] - drift[:rows]
        Jt = J[:rows]
        JJt = Jt @ Jt.T + self._damping_matrix(rows)
        v = Jt.T @ _solve(JJt, a_task)  # (I3)
        if self.kin.n > rows:
            # C-ordered as NumPy's result (Numba's is F-ordered), for the product's BLAS path
            null = self._eye_n - Jt.T @ np.ascontiguousarray(_solve(JJt, Jt))
            v = v + null @ posture
        return np.asarray(v, dtype=float)


class ImpedanceArmController:
    """An arm controller (the :class:`~quadarm.interfaces.ArmController` role) that is the
    paper's TDE on joint references until a hand task is set, and the hand impedance
    (I1)–(I4) on the same TDE after.

    Args:
        tde: the time-delay controller's settings (its ``M̄``, filters, gains for the joint mode
            and the null space).
        kinematics: the arm's kinematics (:meth:`ArmKinematics.from_description`).
        config: the impedance.
        force_sensor: ``() → wrench on the hand (force [N], torque about the hand point
            [N·m]) (6,), hand frame``: the wrist force/torque sensor's reading (a real
            robot's driver, or the plant's :class:`~quadarm.sim.hand_wrench.HandWrenchSensor`);
            ``None``: no force feedback (the TDE then rejects external forces, see the module doc).

    The reading is low-passed (``ImpedanceConfig.wrench_cutoff_hz``, 50 Hz by default, the
    TDE's own cutoff) before either use. The cancellation ``−Jᵀ w`` of (I5) acts one tick after
    the sensor and through the actuators; an impact on a stiff surface rises and falls within a
    few ticks (≈ 100 N over 14 ms for the Jaco² at 0.03 m/s), so the raw reading's cancellation
    pushed the hand down after it had already rebounded. On ANYmal + Kinova (oracle world, its
    encoders' white noise seeding it) that kept the hand bouncing on the table at ≈ 20 Hz
    (35 N RMS force error at 500 N/m); with the reading filtered the impact is absorbed by the
    arm's own inertia and the TDE (its part above the cutoff stays in ``H``, estimated by the
    TDE's 50 Hz filter): 4.2–4.4 N in the oracle world, 0.9–1.2 N in the realistic one (measured,
    docs/impedance.md).
    """

    def __init__(
        self,
        tde: TdeConfig,
        kinematics: ArmKinematics,
        config: ImpedanceConfig | None = None,
        force_sensor: Callable[[], FloatArray] | None = None,
    ) -> None:
        self.tde = TimeDelayController(tde)
        self.n = self.tde.n
        if kinematics.n != self.n:
            raise ConfigError(
                f"the arm kinematics has {kinematics.n} joints; valid: {self.n} (as m_bar)"
            )
        self.impedance = HandImpedance(kinematics, config)
        self.force_sensor = force_sensor
        self.active = False
        self.dt = tde.dt
        self._kp, self._kd = tde.kp, tde.kd
        self._zero = np.zeros(6)
        self._tau_ext_prev = np.zeros(self.n)
        cut = self.impedance.config.wrench_cutoff_hz
        self._wrench_filter = (
            None
            if cut is None
            else make_lowpass(2, LowPassConfig(cutoff_hz=cut, fs_hz=1.0 / self.dt), 6)
        )

    def reset(self, q: np.ndarray, tau0: np.ndarray) -> None:
        self.tde.reset(q, tau0)
        self._tau_ext_prev[:] = 0.0
        if self._wrench_filter is not None:
            self._wrench_filter.reset(0.0)

    def activate(self, active: bool = True) -> None:
        """Switch between the hand impedance (True) and the TDE on joint references (the
        external torque's bookkeeping (I5) starts from zero: switch while the hand is free)."""
        self.active = active
        self._tau_ext_prev[:] = 0.0
        if self._wrench_filter is not None:
            self._wrench_filter.reset(0.0)

    def read_wrench(self) -> FloatArray:
        """The wrist sensor's reading, low-passed (force [N], torque [N·m], hand frame) (6,);
        zeros without a sensor."""
        if self.force_sensor is None:
            return self._zero
        w = self.force_sensor()
        return w if self._wrench_filter is None else self._wrench_filter.update(w)

    def compute(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        tau_prev: np.ndarray,
        q_des: np.ndarray,
        qd_des: np.ndarray,
        qdd_des: np.ndarray,
    ) -> np.ndarray:
        if not self.active:
            return self.tde.compute(q, qd, tau_prev, q_des, qd_des, qdd_des)
        posture = qdd_des + self._kd * (qd_des - qd) + self._kp * (q_des - q)  # eq. (18)
        imp = self.impedance
        v = imp.acceleration(q, qd, self.read_wrench(), self.dt, posture)
        # (I5): the TDE estimates the internal dynamics only (the measured external torque of
        # the previous tick added back), and this tick's external torque is cancelled
        tau = self.tde.compute(q, qd, tau_prev + self._tau_ext_prev, q, qd, v)  # e = ė = 0
        self._tau_ext_prev[:] = imp.tau_ext
        return tau - imp.tau_ext


def impedance_check(config: ImpedanceConfig, dt: float) -> None:
    """Refuse target dynamics the 1 kHz loop cannot realise: ``√(K/M_d) T_s ≤ 0.2``."""
    check_positive("dt", dt, "s")
    wn = np.sqrt(config.K / config.M)
    if float(wn.max()) * dt > 0.2:
        raise ConfigError(
            f"impedance natural frequency √(K/M_d) = {float(wn.max()):.1f} rad/s; valid: ≤ "
            f"{0.2 / dt:.0f} rad/s at T_s = {dt} s (raise mass_kg or lower the stiffness)"
        )


__all__ = [
    "FRAMES",
    "ArmKinematics",
    "BaseState",
    "HandImpedance",
    "ImpedanceArmController",
    "ImpedanceConfig",
    "impedance_check",
]
