"""The plant's joint-torque actuators: the hydraulic torque loop, the interface every actuator
model implements (:class:`TorqueActuator`) and the factory the plant calls (:func:`make_actuator`).

The hydraulic loop (HyQ, HyArm) is vectorised over joints.

Each joint's torque follows a second-order low-pass of the commanded torque, delayed by a
transport delay and saturated at the joint's torque limit (``hyarm-parameters.md``):

    τ̈ = ω² (u(t − d) − τ) − 2 ζ ω τ̇,   ω = 2π f_bw,   τ_out = clip(τ, −τ_max, τ_max)

The continuous system is discretised exactly for a zero-order-hold input (matrix exponential,
computed once), so the response does not depend on the period beyond sampling. One period of
every joint is one compiled (Numba) call, :func:`_loop_step`: the same IEEE operations in
NumPy's order (no fast-math, no fused multiply-add), so the same bits as the element-wise
NumPy expressions it replaced (tests/test_actuators.py).

Electric joints get the gear-motor model of ``sim/electric.py``; a robot mixing both (a hydraulic
quadruped carrying an electric arm) gets a :class:`CompositeActuator` of one model per kind.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numba as nb
import numpy as np
from scipy.linalg import expm

from quadarm.errors import ConfigError
from quadarm.packs import Pack, f1, f2, i1
from quadarm.robots.drives import GearMotorSpec, HydraulicDrive, JointDrive
from quadarm.sim.config import ActuatorConfig, ElectricActuatorConfig
from quadarm.sim.electric import GearMotorActuator, _gear_motor_apply_packed


@nb.njit(cache=True)
def _loop_step(
    E: np.ndarray,  # (6,): a11, a12, b1, a21, a22, b2
    u: np.ndarray,
    effort: np.ndarray,
    tau: np.ndarray,
    tau_dot: np.ndarray,
    output: np.ndarray,
) -> None:
    """:meth:`HydraulicTorqueLoop.update`'s state update for every joint, in place:
    ``τ⁺ = a11 τ + a12 τ̇ + b1 u``, ``τ̇⁺ = a21 τ + a22 τ̇ + b2 u`` (both from the old state),
    ``τ⁺`` clipped to ``±effort`` as ``np.clip`` does (a NaN passes through), the output ``τ⁺``."""
    for i in range(tau.shape[0]):
        t, td, ui = tau[i], tau_dot[i], u[i]
        x = E[0] * t + E[1] * td + E[2] * ui
        tau_dot[i] = E[3] * t + E[4] * td + E[5] * ui
        lo, hi = -effort[i], effort[i]
        x = x if (x != x or x > lo) else lo
        x = x if (x != x or x < hi) else hi
        tau[i] = x
        output[i] = x


@nb.njit(cache=True)
def _delayed_apply(
    command: np.ndarray,  # (n,) this tick's command
    buffer: np.ndarray,  # (delay_steps, n) the commands in flight
    head: np.ndarray,  # (1,) int: the oldest row
    E: np.ndarray,
    effort: np.ndarray,
    tau: np.ndarray,
    tau_dot: np.ndarray,
    output: np.ndarray,
    ctrl: np.ndarray,  # MuJoCo's ctrl
    u_idx: np.ndarray,  # the joints' actuators in ctrl
    torque_error: np.ndarray,
) -> bool:
    """:meth:`HydraulicTorqueLoop.update` with a transport delay and the plant's write of its
    output into MuJoCo's controls in one call (:meth:`quadarm.sim.plant.Plant.apply`): the
    oldest command out of the delay line and this one in, :func:`_loop_step`, then
    ``ctrl[u_idx] = output − torque_error``. Returns False, having changed nothing, where the
    command is not of the joints' length."""
    n = tau.shape[0]
    if command.ndim != 1 or command.shape[0] != n:
        return False
    h = head[0]
    u = buffer[h].copy()
    buffer[h] = command
    head[0] = (h + 1) % buffer.shape[0]
    _loop_step(E, u, effort, tau, tau_dot, output)
    for i in range(n):
        ctrl[u_idx[i]] = output[i] - torque_error[i]
    return True


#: :func:`_delayed_apply_packed`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`)
_APPLY_PACK = "f2 i1 f1 f1 f1 f1 f1 f1 i1 f1"


@nb.njit(cache=True)
def _delayed_apply_packed(P, command):  # type: ignore[no-untyped-def]
    """:func:`_delayed_apply` with the loop's and the plant's arrays from the pack ``P``
    (:class:`~quadarm.packs.Pack` of the delay line, its head, ``E``, the effort, ``τ``,
    ``τ̇``, the output, MuJoCo's ``ctrl``, the joints' actuators and the torque error, in
    that order)."""
    return _delayed_apply(
        command, f2(P, 0), i1(P, 1), f1(P, 2), f1(P, 3), f1(P, 4), f1(P, 5), f1(P, 6), f1(P, 7),
        i1(P, 8), f1(P, 9),
    )  # fmt: skip


@runtime_checkable
class TorqueActuator(Protocol):
    """What the plant needs of an actuator model of ``n`` joints (actuated order).

    ``output`` is the torque applied to the joints [Nm] (n,), also what the torque sensors read.
    """

    output: np.ndarray

    def update(self, command: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        """Advance one period with the commanded torques [Nm] (n,) at the joint velocities
        ``qd`` [rad/s] (n,); returns ``output``."""
        ...

    def reset(self, tau0: np.ndarray | None = None) -> None:
        """Steady state at the torques ``tau0`` [Nm] (zero by default)."""
        ...


class HydraulicTorqueLoop:
    """Second-order torque loop with delay and saturation for ``n`` joints.

    Args:
        effort: torque limits per joint [Nm] (n,).
        dt: update period [s].
        config: bandwidth, damping and delay; ``enabled=False``: ideal (saturating) actuator.
    """

    def __init__(self, effort: np.ndarray, dt: float, config: ActuatorConfig) -> None:
        self.effort = np.asarray(effort, dtype=float)
        self.n = self.effort.size
        self.dt = dt
        self.config = config
        w = 2 * np.pi * config.bandwidth_hz
        A = np.array([[0.0, 1.0], [-(w**2), -2 * config.zeta * w]])
        B = np.array([0.0, w**2])
        big = np.zeros((3, 3))
        big[:2, :2] = A * dt
        big[:2, 2] = B * dt
        E = expm(big)
        self._a11, self._a12, self._b1 = E[0, 0], E[0, 1], E[0, 2]
        self._a21, self._a22, self._b2 = E[1, 0], E[1, 1], E[1, 2]
        self._E = np.array([self._a11, self._a12, self._b1, self._a21, self._a22, self._b2])
        self.delay_steps = round(config.delay_s / dt) if config.enabled else 0
        self._buffer = np.zeros((max(self.delay_steps, 1), self.n))
        self._head = np.zeros(1, dtype=np.intp)  # the delay line's oldest row
        self.tau = np.zeros(self.n)
        self.tau_dot = np.zeros(self.n)
        self.output = np.zeros(self.n)
        #: apply_into's arrays: the plant's (ctrl, u_idx, torque_error) and the pack of all
        self._bound: tuple[np.ndarray, np.ndarray, np.ndarray, Pack] | None = None

    def reset(self, tau0: np.ndarray | None = None) -> None:
        """Steady state at ``tau0`` (commanded = output)."""
        t0 = np.zeros(self.n) if tau0 is None else np.asarray(tau0, dtype=float)
        self._buffer[:] = t0
        self.tau[:] = t0
        self.tau_dot[:] = 0.0
        self.output[:] = np.clip(t0, -self.effort, self.effort)

    def update(self, command: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        """Advance one period with the new command [Nm]; returns the saturated output torque.

        ``qd`` (joint velocities) is accepted for the :class:`TorqueActuator` interface and
        unused: the hydraulic loop has no torque–speed limit in this model.
        """
        if not self.config.enabled:
            np.clip(command, -self.effort, self.effort, out=self.output)
            return self.output
        if self.delay_steps > 0:
            h = int(self._head[0])
            u = self._buffer[h].copy()
            self._buffer[h] = command
            self._head[0] = (h + 1) % self.delay_steps
        else:
            u = np.asarray(command, dtype=float)
            if u.shape != self.tau.shape:
                u = np.broadcast_to(u, self.tau.shape)
        # the pressure limit saturates the torque itself: the state is clipped too (no wind-up)
        _loop_step(self._E, u, self.effort, self.tau, self.tau_dot, self.output)
        return self.output

    def apply_into(
        self, command: np.ndarray, ctrl: np.ndarray, u_idx: np.ndarray, torque_error: np.ndarray
    ) -> bool:
        """:meth:`update` and ``ctrl[u_idx] = output − torque_error`` in one compiled call
        (:func:`_delayed_apply`), for an enabled loop with a delay and a float64 command;
        False (nothing done) otherwise: the caller then takes :meth:`update`."""
        if not self.compiled_ready:
            return False
        if type(command) is not np.ndarray or command.dtype != np.float64:
            return False
        bound = self._bound
        # the plant's arrays with the loop's, in one pack (made once per plant)
        if (
            bound is None
            or bound[0] is not ctrl
            or bound[1] is not u_idx
            or bound[2] is not torque_error
        ):
            bound = self._bound = (
                ctrl,
                u_idx,
                torque_error,
                self.apply_pack(ctrl, u_idx, torque_error),
            )
        return bool(_delayed_apply_packed(bound[3].slots, command))

    @property
    def compiled_ready(self) -> bool:
        """Whether the compiled update applies: an enabled loop with a delay line."""
        return self.config.enabled and self.delay_steps > 0

    def apply_pack(self, ctrl: np.ndarray, u_idx: np.ndarray, torque_error: np.ndarray) -> Pack:
        """:func:`_delayed_apply_packed`'s pack: the loop's arrays with the plant's controls,
        this loop's joints' actuators in them and their torque errors."""
        return Pack(
            [self._buffer, self._head, self._E, self.effort, self.tau, self.tau_dot,
             self.output, ctrl, np.asarray(u_idx, dtype=np.int64), torque_error],
            _APPLY_PACK,
        )  # fmt: skip


class CompositeActuator:
    """Several actuator models side by side, each driving its own joints.

    Args:
        parts: (joint indices into the n joints, the actuator of those joints), covering every
            joint exactly once.
        n: number of joints.
    """

    def __init__(self, parts: Sequence[tuple[np.ndarray, TorqueActuator]], n: int) -> None:
        covered = sorted(int(j) for i, _ in parts for j in np.asarray(i, dtype=int))
        if covered != list(range(n)):
            raise ConfigError(f"the composite actuator's parts must cover the {n} joints once each")
        self.parts = [(np.asarray(i, dtype=int), a) for i, a in parts]
        self.n = n
        self.output = np.zeros(n)
        #: apply_into's packs with the plant's arrays they were made of
        self._bound: tuple[Any, ...] | None = None
        #: the parts the compiled apply takes, decided once (the parts and their configurations
        #: are fixed): make_actuator's hydraulic loop and gear motors, each with its own
        #: compiled update; None: :meth:`update` alone
        self._pair: tuple[Any, ...] | None = None
        if len(self.parts) == 2:
            (h_idx, hyd), (e_idx, ele) = self.parts
            if (
                isinstance(hyd, HydraulicTorqueLoop) and isinstance(ele, GearMotorActuator)
                and hyd.compiled_ready and ele.compiled_ready
            ):  # fmt: skip
                self._pair = (h_idx, hyd, e_idx, ele)

    def reset(self, tau0: np.ndarray | None = None) -> None:
        for idx, act in self.parts:
            act.reset(None if tau0 is None else np.asarray(tau0, dtype=float)[idx])
            self.output[idx] = act.output

    def update(self, command: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        # one value for every joint broadcasts, as each part's own update does
        command = np.broadcast_to(np.asarray(command, dtype=float), (self.n,))
        for idx, act in self.parts:  # one call per actuator kind, not per joint
            self.output[idx] = act.update(command[idx], None if qd is None else qd[idx])
        return self.output

    #: :meth:`apply_into` reads the joints' velocities (its gear motors' envelope)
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
        """:meth:`update` and ``ctrl[u_idx] = output − torque_error`` in one compiled call
        (:func:`_composite_apply_packed`) for the composite :func:`make_actuator` builds, a
        hydraulic loop and gear motors, where each part's own compiled update applies: each
        part's update on its joints' commands, its write into ``ctrl``, the output gathered.
        False (nothing done) otherwise, or for a command other than float64 of the joints'
        length: the caller then takes :meth:`update`."""
        pair = self._pair
        if pair is None or type(command) is not np.ndarray or command.dtype != np.float64:
            return False
        bound = self._bound
        if (
            bound is None
            or bound[0] is not ctrl
            or bound[1] is not u_idx
            or bound[2] is not torque_error
            or bound[3] is not qvel
            or bound[4] is not v_idx
        ):  # the parts' packs on their joints' rows of the plant's arrays (once per plant)
            h_idx, hyd, e_idx, ele = pair
            u, v = np.asarray(u_idx), np.asarray(v_idx)
            cmd_h, err_h = np.empty(h_idx.size), np.empty(h_idx.size)
            cmd_e, err_e = np.empty(e_idx.size), np.empty(e_idx.size)
            packs = (
                Pack([h_idx.astype(np.int64), e_idx.astype(np.int64), cmd_h, err_h, cmd_e,
                      err_e, torque_error, self.output, hyd.output, ele.output],
                     _COMPOSITE_PACK),
                hyd.apply_pack(ctrl, u[h_idx], err_h),
                ele.apply_pack(ctrl, u[e_idx], err_e, qvel, v[e_idx]),
            )  # fmt: skip
            bound = self._bound = (ctrl, u_idx, torque_error, qvel, v_idx, packs)
        m, ph, pe = bound[5]
        return bool(_composite_apply_packed(m.slots, ph.slots, pe.slots, command))


#: :func:`_composite_apply_packed`'s pack of the composite's own arrays
_COMPOSITE_PACK = "i1 i1 f1 f1 f1 f1 f1 f1 f1 f1"


@nb.njit(cache=True)
def _composite_apply_packed(M, PH, PE, command):  # type: ignore[no-untyped-def]
    """:meth:`CompositeActuator.update` of a hydraulic loop and gear motors with the plant's
    write into MuJoCo's controls: each part's joints' commands and torque errors gathered
    (``M``: the parts' joint indices, those four buffers, the plant's torque error, the
    output, the parts' outputs), each part's compiled update and write
    (:func:`_delayed_apply_packed` on ``PH``, :func:`~quadarm.sim.electric.
    _gear_motor_apply_packed` on ``PE``), the parts' outputs into the composite's. Returns
    False, having changed nothing, where the command is not of the joints' length."""
    h_idx, e_idx = i1(M, 0), i1(M, 1)
    cmd_h, err_h, cmd_e, err_e = f1(M, 2), f1(M, 3), f1(M, 4), f1(M, 5)
    torque_error, output, out_h, out_e = f1(M, 6), f1(M, 7), f1(M, 8), f1(M, 9)
    if command.ndim != 1 or command.shape[0] != output.shape[0]:
        return False
    for i in range(h_idx.shape[0]):
        cmd_h[i] = command[h_idx[i]]
        err_h[i] = torque_error[h_idx[i]]
    for i in range(e_idx.shape[0]):
        cmd_e[i] = command[e_idx[i]]
        err_e[i] = torque_error[e_idx[i]]
    _delayed_apply_packed(PH, cmd_h)
    _gear_motor_apply_packed(PE, cmd_e)
    for i in range(h_idx.shape[0]):
        output[h_idx[i]] = out_h[i]
    for i in range(e_idx.shape[0]):
        output[e_idx[i]] = out_e[i]
    return True


def make_actuator(
    drives: Sequence[JointDrive],
    effort: np.ndarray,
    dt: float,
    hydraulic: ActuatorConfig | None = None,
    electric: ElectricActuatorConfig | None = None,
) -> TorqueActuator:
    """The actuator model of ``n`` joints from what drives each (actuated order).

    Args:
        drives: per joint, :data:`~quadarm.robots.actuator_data.HYDRAULIC` or a
            :class:`~quadarm.robots.actuator_data.GearMotorSpec` (n); see
            :func:`~quadarm.robots.actuator_data.get_actuators`.
        effort: torque limits per joint [Nm] (n,), the saturation of either model.
        dt: update period [s].
        hydraulic: the hydraulic loop's configuration (default :class:`ActuatorConfig`).
        electric: the gear-motor model's switches (default :class:`ElectricActuatorConfig`).

    Returns:
        a :class:`HydraulicTorqueLoop` if every joint is hydraulic (exactly today's plant), a
        :class:`~quadarm.sim.electric.GearMotorActuator` if every joint is electric, otherwise a
        :class:`CompositeActuator` of the two.
    """
    effort = np.asarray(effort, dtype=float)
    if len(drives) != effort.size:
        raise ConfigError(
            f"{len(drives)} joint drives for {effort.size} effort limits; give one each"
        )
    hyd = np.array([i for i, d in enumerate(drives) if isinstance(d, HydraulicDrive)], dtype=int)
    ele = np.array([i for i, d in enumerate(drives) if isinstance(d, GearMotorSpec)], dtype=int)
    if hyd.size + ele.size != effort.size:
        bad = next(d for d in drives if not isinstance(d, HydraulicDrive | GearMotorSpec))
        raise ConfigError(f"joint drive {bad!r} is unknown; valid: HydraulicDrive, GearMotorSpec")
    hcfg = hydraulic if hydraulic is not None else ActuatorConfig()
    if ele.size == 0:
        return HydraulicTorqueLoop(effort, dt, hcfg)
    specs = [drives[i] for i in ele]
    electric_part = GearMotorActuator(specs, effort[ele], dt, electric)  # type: ignore[arg-type]
    if hyd.size == 0:
        return electric_part
    parts: list[tuple[np.ndarray, TorqueActuator]] = [
        (hyd, HydraulicTorqueLoop(effort[hyd], dt, hcfg)),
        (ele, electric_part),
    ]
    return CompositeActuator(parts, effort.size)


def joint_armature(drives: Sequence[JointDrive], hydraulic: float) -> np.ndarray:
    """Armature per joint [kg·m²] (n,): N²·J_rotor for electric joints, ``hydraulic`` (the
    plant's ``armature``) for hydraulic ones."""
    return np.array([d.armature if isinstance(d, GearMotorSpec) else hydraulic for d in drives])


def joint_friction(
    drives: Sequence[JointDrive], coulomb: float | np.ndarray, viscous: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Joint friction per joint: Coulomb [Nm] (n,) and viscous [Nm·s/rad] (n,).

    Electric joints get their gear friction; hydraulic ones keep the given ``coulomb`` and
    ``viscous`` (the plant's seal friction, ``FrictionConfig``), which may be scalars.
    """
    n = len(drives)
    c = np.broadcast_to(np.asarray(coulomb, dtype=float), (n,)).copy()
    b = np.broadcast_to(np.asarray(viscous, dtype=float), (n,)).copy()
    for i, d in enumerate(drives):  # once, when the scene is built
        if isinstance(d, GearMotorSpec):
            c[i], b[i] = d.coulomb, d.viscous
    return c, b
