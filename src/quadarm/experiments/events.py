"""Scheduled plant events: what an experiment does to the robot at a given time (a payload, a
wrench on a body: the trunk, the hand or any other; a scene object's collisions switched).

An event is applied once, by the closed loop, before the first tick whose time ``t`` satisfies
``t ≥ t_s`` (so before that tick's measurement). Events change the plant only, never the
controller: the controller has to notice (the payload estimator of eq. 20 does).

``PlantConfig.pushes`` stay the plant's own schedule (applied inside ``Plant.step``);
:func:`push_events` gives the same push as two loop events, for experiments that schedule
pushes themselves. Do not schedule the same push both ways.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from quadarm.errors import ConfigError, UnknownNameError, check_range
from quadarm.sim.config import Push
from quadarm.sim.plant import Plant


class PlantEvent(Protocol):
    """Something that happens to the plant at time ``t_s`` [s]."""

    @property
    def t_s(self) -> float: ...

    def apply(self, plant: Plant) -> None:
        """Change the plant (called once, before the first tick with t ≥ ``t_s``)."""


@dataclass(frozen=True)
class PayloadAttach:
    """A point mass rigidly attached at the end effector from ``t_s`` on.

    Attributes:
        t_s: attachment time [s].
        mass_kg: the mass [kg] (0 … the arm's rating; the plant refuses more).
    """

    t_s: float
    mass_kg: float

    def __post_init__(self) -> None:
        check_range("payload attach time", self.t_s, 0.0, 1e6, "s")

    def apply(self, plant: Plant) -> None:
        plant.set_payload(self.mass_kg)


#: Body names of :class:`BodyWrench` that name a role rather than a MuJoCo body.
TRUNK, HAND = "trunk", "hand"


@dataclass(frozen=True)
class BodyWrench:
    """Add a constant wrench on one body (at its centre of mass, world frame) from ``t_s`` on.

    Attributes:
        t_s: start time [s].
        force_W: force [N].
        torque_W: torque [Nm].
        body: ``trunk`` (default), ``hand`` (the payload body welded to the end effector: its
            centre of mass is the end-effector point unless ``PlantConfig.payload_offset_m``
            moves it) or any body of the plant's MuJoCo model (at that body's centre of mass).
    """

    t_s: float
    force_W: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque_W: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body: str = TRUNK

    def __post_init__(self) -> None:
        check_range("wrench time", self.t_s, 0.0, 1e6, "s")
        wrench = np.concatenate([np.asarray(self.force_W, float), np.asarray(self.torque_W, float)])
        if wrench.shape != (6,) or not np.all(np.isfinite(wrench)):
            raise ConfigError(f"wrench {self.force_W!r}, {self.torque_W!r}: 3 + 3 finite numbers")

    def body_id(self, plant: Plant) -> int:
        """The MuJoCo body id the wrench acts on; :class:`UnknownNameError` listing the valid
        names for a body the plant does not have."""
        if self.body == TRUNK:
            return int(plant.trunk_id)
        if self.body == HAND:
            return int(plant.payload_id)
        try:
            return int(plant.model.body(self.body).id)
        except KeyError:
            m = plant.model
            valid = [TRUNK, HAND] + [m.body(i).name for i in range(1, m.nbody)]
            raise UnknownNameError(
                f"unknown body {self.body!r} for a wrench; valid: {', '.join(valid)}"
            ) from None

    def apply(self, plant: Plant) -> None:
        b = self.body_id(plant)
        plant.data.xfrc_applied[b, :3] += self.force_W
        plant.data.xfrc_applied[b, 3:] += self.torque_W


@dataclass(frozen=True)
class TrunkWrench(BodyWrench):
    """A :class:`BodyWrench` on the trunk (the name of earlier releases; ``body`` must stay
    ``trunk``)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.body != TRUNK:
            raise ConfigError(f"TrunkWrench acts on the trunk, not {self.body!r}; use BodyWrench")


@dataclass(frozen=True)
class GeomCollision:
    """A geom's collision filter set from ``t_s`` on (MuJoCo's ``contype`` / ``conaffinity``:
    0 and 0 switch its collisions off; the geom stays where it is and visible).

    Attributes:
        t_s: the time [s].
        geom: the MuJoCo geom's name.
        contype, conaffinity: the filter bits it takes.
    """

    t_s: float
    geom: str
    contype: int
    conaffinity: int

    def __post_init__(self) -> None:
        check_range("geom collision time", self.t_s, 0.0, 1e6, "s")

    def apply(self, plant: Plant) -> None:
        try:
            g = plant.model.geom(self.geom).id
        except KeyError:
            raise UnknownNameError(f"unknown geom {self.geom!r} for a collision switch") from None
        plant.model.geom_contype[g] = self.contype
        plant.model.geom_conaffinity[g] = self.conaffinity


def wrench_pulse(
    t_s: float, duration_s: float, force_W: tuple[float, float, float], body: str = TRUNK
) -> tuple[BodyWrench, BodyWrench]:
    """A force on ``body`` [N] during ``[t_s, t_s + duration_s)`` as an on/off pair of events."""
    check_range("wrench duration", duration_s, 1e-9, 1e6, "s")
    off = tuple(-np.asarray(force_W, float))
    return (
        BodyWrench(t_s, force_W, body=body),
        BodyWrench(t_s + duration_s, off, body=body),  # type: ignore[arg-type]
    )


def push_events(push: Push) -> tuple[TrunkWrench, TrunkWrench]:
    """``push`` as two events: its wrench on at ``t_start``, off at ``t_start + duration``
    (active on the same ticks as the plant's own ``t_start ≤ t < t_start + duration``)."""
    off_force = tuple(-np.asarray(push.force_W, float))
    off_torque = tuple(-np.asarray(push.torque_W, float))
    return (
        TrunkWrench(push.t_start, push.force_W, push.torque_W),
        TrunkWrench(push.t_start + push.duration, off_force, off_torque),  # type: ignore[arg-type]
    )


class EventQueue:
    """The events of a run in time order (ties: in the order given), applied as time passes."""

    def __init__(self, events: Iterable[PlantEvent] = ()) -> None:
        self._events = sorted(events, key=lambda e: e.t_s)
        self._next = 0

    def apply_due(self, t: float, plant: Plant) -> int:
        """Apply every event not yet applied with ``t_s ≤ t``; how many were applied."""
        events = self._events
        first = self._next
        while self._next < len(events) and t >= events[self._next].t_s:
            event = events[self._next]
            self._next += 1
            event.apply(plant)
        return self._next - first

    @property
    def pending(self) -> int:
        return len(self._events) - self._next
