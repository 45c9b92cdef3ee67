"""What the plant does with its :class:`~quadarm.sim.faults.FaultConfig`, per tick and in
array operations on buffers allocated once (no loop over joints):

* :class:`PushSchedule`: the plant's pushes (``PlantConfig.pushes`` and the faults'), their
  wrench summed per body from the active ones, ``t_start ≤ t < t_start + duration``;
* :class:`SensorFaultStage`: a reading packed in one vector is delayed by whole ticks (a ring
  buffer; before the delay has passed the first reading is repeated) and, for each sensor group
  that drops out at this tick (a draw below ``sensor_dropout_prob``, drawn in blocks, or a
  dropout window), the previous delivered value is held;
* :class:`CommandFaults`: torque commands delayed by whole ticks (a ring buffer, the first
  command repeated until filled) and a failed joint's command zeroed from its failure time;
* per-foot friction (:func:`set_foot_friction`): the foot's geoms get their own coefficient and a
  contact priority above the floor's, so MuJoCo uses the foot's value for that contact.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from quadarm.errors import ConfigError
from quadarm.sim.faults import FaultConfig


class PushSchedule:
    """Pushes as arrays: bodies (k,), start and end [s] (k,), wrench [N, Nm] (k, 6).

    Args:
        body_ids: body of each push.
        start_s, end_s: active while ``start ≤ t < end``.
        wrench: force then torque of each push, world frame.
    """

    def __init__(
        self, body_ids: Sequence[int], start_s: np.ndarray, end_s: np.ndarray, wrench: np.ndarray
    ) -> None:
        self.start = np.asarray(start_s, dtype=float)
        self.end = np.asarray(end_s, dtype=float)
        self.wrench = np.asarray(wrench, dtype=float).reshape(-1, 6)
        ids = np.asarray(body_ids, dtype=int)
        self.bodies = np.unique(ids)
        #: (bodies, pushes): which push acts on which body
        self._on = (ids[None, :] == self.bodies[:, None]).astype(float)
        #: the times at which the set of active pushes changes
        self._edges = np.unique(np.concatenate([self.start, self.end]))
        self._valid = (np.inf, -np.inf)  # the interval the cached wrench holds for
        self._current = np.zeros((len(self.bodies), 6))

    def __len__(self) -> int:
        return len(self.start)

    def apply(self, t: float, xfrc_applied: np.ndarray) -> None:
        """Set the pushed bodies' applied wrench at time ``t`` (zero where none is active);
        recomputed only when ``t`` crosses a push's start or end."""
        lo, hi = self._valid
        if not lo <= t < hi:
            active = (self.start <= t) & (t < self.end)
            self._current = self._on @ (self.wrench * active[:, None])
            i = int(np.searchsorted(self._edges, t, side="right"))
            lo = float(self._edges[i - 1]) if i > 0 else -np.inf
            hi = float(self._edges[i]) if i < len(self._edges) else np.inf
            self._valid = (lo, hi)
        xfrc_applied[self.bodies] = self._current


def push_schedule(
    plant_pushes: Sequence[object], trunk_id: int, fault_body: int, faults: FaultConfig
) -> PushSchedule | None:
    """The schedule of ``PlantConfig.pushes`` (on the trunk) and the faults' pushes (on
    ``fault_body``); ``None`` when there is none."""
    rows = faults.pushes()
    starts = [p.t_start for p in plant_pushes]  # type: ignore[attr-defined]
    ends = [p.t_start + p.duration for p in plant_pushes]  # type: ignore[attr-defined]
    wrenches = [(*p.force_W, *p.torque_W) for p in plant_pushes]  # type: ignore[attr-defined]
    bodies = [trunk_id] * len(starts)
    for t, fx, fy, fz, dur in rows:
        starts.append(t)
        ends.append(t + dur)
        wrenches.append((fx, fy, fz, 0.0, 0.0, 0.0))
        bodies.append(fault_body)
    if not starts:
        return None
    return PushSchedule(bodies, np.array(starts), np.array(ends), np.array(wrenches))


def body_id(model: mujoco.MjModel, name: str, trunk_id: int) -> int:
    """The body ``name`` of ``model`` (empty: the trunk); one line listing valid names else."""
    if not name:
        return trunk_id
    names = [model.body(i).name for i in range(1, model.nbody)]
    if name not in names:
        raise ConfigError(
            f"push_body={name!r} is not a body of the robot; valid: {', '.join(names)}"
        )
    return int(model.body(name).id)


def set_foot_friction(
    model: mujoco.MjModel, foot_bodies: dict[str, str], friction: dict[str, float]
) -> None:
    """Give each foot in ``friction`` (leg → coefficient) its own sliding friction with the
    floor (its geoms' coefficient, with a contact priority above the floor's)."""
    floor_priority = int(model.geom_priority[model.geom("floor").id])
    for leg, mu in friction.items():
        if leg not in foot_bodies:
            raise ConfigError(
                f"foot_friction_{leg.lower()}: the robot has no {leg} foot; "
                f"valid: {', '.join(foot_bodies)}"
            )
        geoms = np.flatnonzero(model.geom_bodyid == model.body(foot_bodies[leg]).id)
        model.geom_friction[geoms, 0] = mu
        model.geom_priority[geoms] = floor_priority + 1


class SensorFaultStage:
    """Delay and dropouts of a reading packed in one vector (see the module docstring).

    Args:
        groups: the sensor group of each channel of the packed vector, in order.
        delay_ticks: ticks between a reading and its delivery.
        prob: probability per tick that each dropping group holds.
        windows: (k, 2) start and end [s] of the windows in which the dropping groups hold.
        dropping: the groups that drop out.
        seed: seed of the per-tick draws.
        block: ticks of draws per vectorised call.
    """

    def __init__(
        self,
        groups: Sequence[str],
        delay_ticks: int,
        prob: float,
        windows: np.ndarray,
        dropping: Sequence[str],
        seed: int,
        block: int = 1000,
    ) -> None:
        names = sorted(set(groups))
        self._group_of = np.array([names.index(g) for g in groups])
        drops = np.array([g in dropping for g in names])
        #: the channels that can hold (those of the dropping groups)
        self._dropping = drops[self._group_of]
        self.m = len(groups)
        self._ring = np.zeros((delay_ticks + 1, self.m))
        self._out = np.zeros(self.m)
        self._prob = float(prob) if drops.any() else 0.0
        self._windows = (
            [(float(a), float(b)) for a, b in np.asarray(windows).reshape(-1, 2)]
            if drops.any()
            else []
        )
        self._rng = np.random.default_rng(np.random.SeedSequence((seed, 0xD509)))
        self._block = block
        self._draws = np.empty((0, len(names)), dtype=bool)
        self._k = 0
        self.reset()

    def reset(self) -> None:
        """Forget the readings (the next one fills the delay line and is delivered)."""
        self._head = -1
        self._filled = 0

    def _held(self, t: float) -> np.ndarray | None:
        """The channels held at ``t`` (``None``: none)."""
        held = None
        if self._prob > 0.0:
            if self._k >= len(self._draws):
                n_groups = self._draws.shape[1]
                self._draws = self._rng.random((self._block, n_groups)) < self._prob
                self._k = 0
            row = self._draws[self._k]
            self._k += 1
            if row.any():
                held = row[self._group_of] & self._dropping
        for start, end in self._windows:  # a few windows: cheaper than array operations
            if start <= t < end:
                return self._dropping
        return held

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        """The reading delivered at time ``t`` [s] for the reading ``x`` taken now (a buffer
        the next call overwrites)."""
        depth = len(self._ring)
        first = self._filled == 0
        if first:
            self._ring[:] = x  # before the delay has passed, the first reading is repeated
        self._head = (self._head + 1) % depth
        self._ring[self._head] = x
        self._filled = min(self._filled + 1, depth)
        delayed = self._ring[(self._head + 1) % depth]  # the oldest reading kept
        if first:
            self._out[:] = delayed
            return self._out
        held = self._held(t)
        if held is None:
            self._out[:] = delayed
        else:
            np.copyto(self._out, delayed, where=~held)
        return self._out


def sensor_stage(
    faults: FaultConfig, groups: Sequence[str], dt: float, seed: int
) -> SensorFaultStage | None:
    """The stage of ``faults`` for a reading whose channels belong to ``groups`` (``None``: no
    sensor is delayed or dropped)."""
    if not faults.sensors_faulty:
        return None
    return SensorFaultStage(
        groups,
        round(faults.sensor_delay_s / dt),
        faults.sensor_dropout_prob,
        faults.dropout_windows(),
        faults.dropout_groups(),
        seed,
    )


class CommandFaults:
    """Torque-command delay and a joint's torque loss (see the module docstring).

    Args:
        n: actuated joints.
        delay_ticks: extra ticks of transport delay.
        failed: index of the failed joint (actuated order), or -1.
        failure_time_s: time of the torque loss [s].
    """

    def __init__(self, n: int, delay_ticks: int, failed: int, failure_time_s: float) -> None:
        self._ring = np.zeros((delay_ticks + 1, n))
        self._failed = failed
        self._t_fail = failure_time_s
        self._out = np.zeros(n)
        self.reset()

    def reset(self) -> None:
        self._head = -1
        self._filled = 0

    def __call__(self, command: np.ndarray, t: float) -> np.ndarray:
        """The command the actuators get at time ``t`` [s] for ``command`` sent now."""
        depth = len(self._ring)
        if self._filled == 0:
            self._ring[:] = command
        self._head = (self._head + 1) % depth
        self._ring[self._head] = command
        self._filled = min(self._filled + 1, depth)
        self._out[:] = self._ring[(self._head + 1) % depth]
        if self._failed >= 0 and t >= self._t_fail:
            self._out[self._failed] = 0.0
        return self._out


def command_faults(faults: FaultConfig, joints: Sequence[str], dt: float) -> CommandFaults | None:
    """The command stage of ``faults`` for the actuated ``joints`` (``None``: none needed)."""
    failed = -1
    if faults.joint_failure:
        if faults.joint_failure not in joints:
            raise ConfigError(
                f"joint_failure={faults.joint_failure!r} is not an actuated joint of the robot; "
                f"valid: {', '.join(joints)}"
            )
        failed = list(joints).index(faults.joint_failure)
    ticks = round(faults.actuator_delay_s / dt)
    if failed < 0 and ticks == 0:
        return None
    return CommandFaults(len(joints), ticks, failed, faults.joint_failure_time_s)


__all__ = [
    "CommandFaults",
    "PushSchedule",
    "SensorFaultStage",
    "body_id",
    "command_faults",
    "push_schedule",
    "sensor_stage",
    "set_foot_friction",
]
