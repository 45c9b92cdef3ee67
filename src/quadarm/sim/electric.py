"""The electric gear-motor drive of the plant, vectorised over joints.

Each joint's torque follows the commanded torque through the current loop, a first-order lag of
bandwidth f_c, after a transport delay d, and is limited by the motor's torque–speed envelope
(all at the joint, after the gear of ratio N):

    τ[k] = τ[k−1] + α (sat(u[k − d]) − τ[k−1]),   α = 1 − exp(−2π f_c T_s)
    τ_out = clip(τ, τ_lo(ω), τ_hi(ω))

α is the exact zero-order-hold discretisation of τ̇ = 2π f_c (u − τ). sat clips the command at
±τ_peak (the current limit). The envelope is the linear DC-motor curve: when motoring (τ and the
joint velocity ω of the same sign) |τ| ≤ τ_peak · max(0, 1 − |ω|/ω0), zero at and above the
no-load speed ω0; when braking (opposite signs) the full τ_peak is allowed (regenerative braking
at the current limit; ``ElectricActuatorConfig.braking_at_peak=False`` applies the motoring
envelope there too). The lag's state is clipped as well: the back-EMF limits the current
itself, so nothing winds up.

The rotor's inertia reflected through the gear (armature N²·J_rotor) and the gear friction are
joint properties: :meth:`GearMotorActuator.armature` and :meth:`GearMotorActuator.friction` give
them for the scene to set on MuJoCo's joints; the actuator itself does not apply them.

The plant's tick takes :meth:`GearMotorActuator.apply_into`: the update and the write into
MuJoCo's controls in one compiled call, joint by joint (:func:`_gear_motor_apply`), the NumPy
update's operations in its order and so its bits; :meth:`GearMotorActuator.update` is the
reference (tests/test_electric_actuator.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numba as nb
import numpy as np

from quadarm.errors import ConfigError
from quadarm.packs import Pack, f1, f2, i1
from quadarm.robots.drives import GearMotorSpec
from quadarm.sim.config import ElectricActuatorConfig


def current_loop_alpha(bandwidth_hz: np.ndarray | Sequence[float], dt: float) -> np.ndarray:
    """Exact discretisation of a first-order lag of ``bandwidth_hz`` [Hz] at period ``dt`` [s]."""
    return 1.0 - np.exp(-2.0 * np.pi * np.asarray(bandwidth_hz, dtype=float) * dt)


class GearMotorActuator:
    """Current loop, delay and torque–speed envelope of ``n`` electric joints.

    Args:
        specs: one :class:`GearMotorSpec` per joint (n).
        effort: torque limits per joint [Nm] (n,): the saturation τ_peak of the envelope (the
            description's limits, equal to the specs' ``peak_torque`` for the known robots).
        dt: update period [s].
        config: switches; default :class:`ElectricActuatorConfig`.
    """

    def __init__(
        self,
        specs: Sequence[GearMotorSpec],
        effort: np.ndarray,
        dt: float,
        config: ElectricActuatorConfig | None = None,
    ) -> None:
        self.config = config if config is not None else ElectricActuatorConfig()
        self.effort = np.asarray(effort, dtype=float).copy()
        self.n = self.effort.size
        if len(specs) != self.n:
            raise ConfigError(f"{len(specs)} gear-motor specs for {self.n} joints; give one each")
        self.dt = dt
        self.specs = tuple(specs)
        self.no_load_speed = np.array([s.no_load_speed for s in specs], dtype=float)
        self.gear_ratio = np.array([s.gear_ratio for s in specs], dtype=float)
        self.rotor_inertia = np.array([s.rotor_inertia for s in specs], dtype=float)
        self.coulomb = np.array([s.coulomb for s in specs], dtype=float)
        self.viscous = np.array([s.viscous for s in specs], dtype=float)
        self.alpha = current_loop_alpha([s.current_bandwidth_hz for s in specs], dt)
        cfg = self.config
        delays = np.array(
            [s.delay_s if cfg.delay_s is None else cfg.delay_s for s in specs], dtype=float
        )
        self.delay_steps = (
            np.rint(delays / dt).astype(int) if cfg.enabled else np.zeros(self.n, int)
        )
        self._length = int(self.delay_steps.max(initial=0)) + 1
        self._buffer = np.zeros((self._length, self.n))
        self._cols = np.arange(self.n)
        # the delay line's next row, an array: the compiled apply steps it in place
        self._head = np.zeros(1, dtype=np.int64)
        self.tau = np.zeros(self.n)
        self.output = np.zeros(self.n)
        self._slope = self.effort / self.no_load_speed
        self._u = np.zeros(self.n)
        #: the compiled apply's pack with the plant's arrays it was made of (apply_into)
        self._bound: tuple[Any, ...] | None = None

    # ------------------------------------------------------------------ joint properties
    def armature(self) -> np.ndarray:
        """Rotor inertia reflected to each joint, N²·J_rotor [kg·m²] (n,)."""
        return self.gear_ratio**2 * self.rotor_inertia

    def friction(self) -> tuple[np.ndarray, np.ndarray]:
        """Gear friction at each joint: Coulomb [Nm] (n,) and viscous [Nm·s/rad] (n,)."""
        return self.coulomb.copy(), self.viscous.copy()

    def friction_torque(self, qd: np.ndarray) -> np.ndarray:
        """The friction torque on the joints at velocities ``qd`` [rad/s]: −(c·sign(q̇) + b·q̇) [Nm].

        What MuJoCo's ``frictionloss`` (away from stiction) and ``damping`` apply with the values of
        :meth:`friction`.
        """
        qd = np.asarray(qd, dtype=float)
        return -(self.coulomb * np.sign(qd) + self.viscous * qd)

    def torque_limits(self, qd: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The envelope at joint velocities ``qd`` [rad/s]: lowest and highest torque [Nm] (n,).

        ``qd=None`` or ``torque_speed_limit=False``: ±effort.
        """
        E, k = self.effort, self._slope  # k = τ_peak/ω0: the envelope's slope [Nm·s/rad]
        if qd is None or not self.config.torque_speed_limit:
            return -E, E
        qd = np.asarray(qd, dtype=float)
        if not self.config.braking_at_peak:
            hi = np.maximum(E - k * np.abs(qd), 0.0)
            return -hi, hi
        # motoring side limited, braking side at the peak: ω > 0 lowers only the upper bound
        hi = np.maximum(E - k * np.maximum(qd, 0.0), 0.0)
        lo = np.minimum(-E - k * np.minimum(qd, 0.0), 0.0)
        return lo, hi

    # ------------------------------------------------------------------ the loop
    def reset(self, tau0: np.ndarray | None = None) -> None:
        """Steady state at ``tau0`` [Nm] (commanded = output), at rest."""
        t0 = np.zeros(self.n) if tau0 is None else np.asarray(tau0, dtype=float)
        self._buffer[:] = t0
        self._head[0] = 0
        np.clip(t0, -self.effort, self.effort, out=self.tau)
        self.output[:] = self.tau

    def update(self, command: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        """Advance one period with the new command [Nm] at joint velocities ``qd`` [rad/s].

        Returns the output torque [Nm]. Without ``qd`` the torque–speed limit is not applied.
        """
        if not self.config.enabled:
            np.clip(command, -self.effort, self.effort, out=self.output)
            return self.output
        if self._length > 1:
            h = int(self._head[0])
            self._buffer[h] = command
            u = self._buffer[(h - self.delay_steps) % self._length, self._cols]
            self._head[0] = (h + 1) % self._length
        else:
            u = np.asarray(command, dtype=float)
        np.clip(u, -self.effort, self.effort, out=self._u)  # the current limit
        self._u -= self.tau
        self._u *= self.alpha
        self.tau += self._u  # τ += α (u − τ)
        lo, hi = self.torque_limits(qd)
        np.clip(self.tau, lo, hi, out=self.tau)
        self.output[:] = self.tau
        return self.output

    #: :meth:`apply_into` reads the joints' velocities (the plant passes MuJoCo's ``qvel``)
    apply_reads_velocities = True

    def apply_into(
        self,
        command: np.ndarray,
        ctrl: np.ndarray,
        u_idx: np.ndarray,
        torque_error: np.ndarray,
        qvel: np.ndarray,
        v_idx: np.ndarray,
    ) -> bool:
        """:meth:`update` at the velocities ``qvel[v_idx]`` and ``ctrl[u_idx] = output −
        torque_error`` in one compiled call (:func:`_gear_motor_apply`), for an enabled model
        and a float64 command of the joints' length; False (nothing done) otherwise: the
        caller then takes :meth:`update`."""
        if not self.compiled_ready or type(command) is not np.ndarray:
            return False
        if command.dtype != np.float64:
            return False
        bound = self._bound
        if (
            bound is None
            or bound[0] is not ctrl
            or bound[1] is not u_idx
            or bound[2] is not torque_error
            or bound[3] is not qvel
            or bound[4] is not v_idx
        ):  # the plant's arrays with the model's, in one pack (made once per plant)
            pack = self.apply_pack(ctrl, u_idx, torque_error, qvel, v_idx)
            bound = self._bound = (ctrl, u_idx, torque_error, qvel, v_idx, pack)
        return bool(_gear_motor_apply_packed(bound[5].slots, command))

    @property
    def compiled_ready(self) -> bool:
        """Whether the compiled update applies: an enabled model."""
        return self.config.enabled

    def apply_pack(
        self,
        ctrl: np.ndarray,
        u_idx: np.ndarray,
        torque_error: np.ndarray,
        qvel: np.ndarray,
        v_idx: np.ndarray,
    ) -> Pack:
        """:func:`_gear_motor_apply_packed`'s pack: the model's arrays with the plant's
        controls, these joints' actuators in them, their torque errors, the plant's velocities
        and these joints' indices in them."""
        cfg = self.config
        flags = np.array(
            [self._length, int(cfg.torque_speed_limit), int(cfg.braking_at_peak)],
            dtype=np.int64,
        )
        return Pack(
            [self._buffer, self._head, self.delay_steps.astype(np.int64), flags, self.effort,
             self.alpha, self._slope, self.tau, self.output, ctrl,
             np.asarray(u_idx, dtype=np.int64), torque_error, qvel,
             np.asarray(v_idx, dtype=np.int64)],
            _APPLY_PACK,
        )  # fmt: skip


@nb.njit(cache=True)
def _clip(x: float, lo: float, hi: float) -> float:
    """``np.clip``'s value for one float: NumPy's ``min(max(x, lo), hi)`` with ``x > lo`` and
    ``x < hi`` (ties take the bound), a NaN ``x`` passed through."""
    x = x if (x != x or x > lo) else lo
    return x if (x != x or x < hi) else hi


@nb.njit(cache=True)
def _gear_motor_apply(  # type: ignore[no-untyped-def]
    command, buffer, head, delay, flags, effort, alpha, slope, tau, output, ctrl, u_idx,
    torque_error, qvel, v_idx,
):  # fmt: skip
    """:meth:`GearMotorActuator.update` (enabled, at the velocities ``qvel[v_idx]``) and the
    plant's ``ctrl[u_idx] = output − torque_error``, joint by joint, the NumPy path's
    operations in its order: the command into the delay line's row ``head`` and each joint's
    ``u`` from ``delay`` rows back (``flags[0]`` rows; one: no line), ``clip(u, ±τ_peak)``,
    ``τ += α (u − τ)`` as ``(u − τ) α`` added, then τ clipped to the torque–speed envelope
    (``flags[1]``: the envelope on; ``flags[2]``: braking at the peak) as
    :meth:`GearMotorActuator.torque_limits` gives it. Returns False, having changed nothing,
    where the command is not of the joints' length."""
    n = tau.shape[0]
    if command.ndim != 1 or command.shape[0] != n:
        return False
    length = flags[0]
    h = head[0]
    if length > 1:
        for j in range(n):
            buffer[h, j] = command[j]
    for j in range(n):
        u = buffer[(h - delay[j]) % length, j] if length > 1 else command[j]
        E = effort[j]
        du = _clip(u, -E, E)
        du -= tau[j]
        du *= alpha[j]
        t = tau[j] + du
        qd = qvel[v_idx[j]]
        if flags[1] == 0:
            lo, hi = -E, E
        elif flags[2] == 0:
            hi = E - slope[j] * abs(qd)
            hi = hi if (hi != hi or hi >= 0.0) else 0.0
            lo = -hi
        else:  # the motoring side limited, the braking side at the peak
            up = qd if (qd != qd or qd >= 0.0) else 0.0  # max(q̇, 0)
            hi = E - slope[j] * up
            hi = hi if (hi != hi or hi >= 0.0) else 0.0
            down = qd if (qd != qd or qd <= 0.0) else 0.0  # min(q̇, 0)
            lo = -E - slope[j] * down
            lo = lo if (lo != lo or lo <= 0.0) else 0.0
        t = _clip(t, lo, hi)
        tau[j] = t
        output[j] = t
    if length > 1:
        head[0] = (h + 1) % length
    for j in range(n):
        ctrl[u_idx[j]] = output[j] - torque_error[j]
    return True


#: :func:`_gear_motor_apply_packed`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`)
_APPLY_PACK = "f2 i1 i1 i1 f1 f1 f1 f1 f1 f1 i1 f1 f1 i1"


@nb.njit(cache=True)
def _gear_motor_apply_packed(P, command):  # type: ignore[no-untyped-def]
    """:func:`_gear_motor_apply` with the model's and the plant's arrays from the pack ``P``
    (the delay line, its head, the delays, the flags, the peak torques, α, the envelope's
    slopes, τ, the output, MuJoCo's ``ctrl``, the joints' actuators, the torque error,
    MuJoCo's ``qvel`` and the joints' velocity indices, in that order)."""
    return _gear_motor_apply(
        command, f2(P, 0), i1(P, 1), i1(P, 2), i1(P, 3), f1(P, 4), f1(P, 5), f1(P, 6), f1(P, 7),
        f1(P, 8), f1(P, 9), i1(P, 10), f1(P, 11), f1(P, 12), i1(P, 13),
    )  # fmt: skip
