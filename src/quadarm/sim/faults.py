"""Faults the plant can be given: pushes, per-foot friction, sensor noise, delays and dropouts, a
joint's torque loss, the payload dropped, and terrain (:mod:`quadarm.sim.terrain`). Every field
is a scalar, so each is a CLI flag, a key of ``config.toml`` (``[setup.plant.faults]``) and a
sweep parameter under its own name (docs/faults.md). The defaults are no fault: the plant is
then exactly the one without faults.

What the plant does with them is :mod:`quadarm.sim.fault_runtime`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from quadarm.errors import ConfigError, check_range
from quadarm.sim.terrain import TerrainConfig

#: The sensor groups a dropout can hold (``sensor_dropout_sensors``).
SENSOR_GROUPS: tuple[str, ...] = ("encoders", "torque", "imu")
#: Largest push force component or random push magnitude [N].
MAX_PUSH_N = 1e5
#: Largest extra sensor or actuator delay [s].
MAX_DELAY_S = 0.1

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_PUSH = re.compile(rf"^({_NUMBER}):({_NUMBER}),({_NUMBER}),({_NUMBER}):({_NUMBER})$")
_WINDOW = re.compile(rf"^({_NUMBER}):({_NUMBER})$")


def _items(text: str) -> list[str]:
    """``"a; b c"`` → ``["a", "b", "c"]`` (items separated by ``;`` or white space)."""
    return [item for item in re.split(r"[;\s]+", text.strip()) if item]


def parse_pushes(text: str) -> np.ndarray:
    """``"t:fx,fy,fz:duration; …"`` → array (k, 5) of start [s], force [N] (world frame) and
    duration [s]; one line naming the item and the valid form otherwise."""
    rows = []
    for item in _items(text):
        m = _PUSH.match(item)
        if m is None:
            raise ConfigError(
                f"push={item!r} does not parse; valid: t:fx,fy,fz:duration (s, N, s), "
                "e.g. 2.0:0,300,0:0.1, several separated by ';'"
            )
        t, fx, fy, fz, dur = (float(g) for g in m.groups())
        check_range("push start", t, 0.0, 1e6, "s")
        for name, f in (("fx", fx), ("fy", fy), ("fz", fz)):
            check_range(f"push {name}", f, -MAX_PUSH_N, MAX_PUSH_N, "N")
        if not 0.0 < dur <= 1e3:
            raise ConfigError(f"push duration={dur!r} s is out of range; valid: > 0 … 1000 s")
        rows.append((t, fx, fy, fz, dur))
    return np.array(rows, dtype=float).reshape(-1, 5)


def parse_windows(text: str) -> np.ndarray:
    """``"t:duration; …"`` → array (k, 2) of start and end [s] of the dropout windows."""
    rows = []
    for item in _items(text):
        m = _WINDOW.match(item)
        if m is None:
            raise ConfigError(
                f"sensor_dropout_windows item {item!r} does not parse; valid: t:duration (s), "
                "e.g. 3.0:0.2, several separated by ';'"
            )
        t, dur = float(m.group(1)), float(m.group(2))
        check_range("sensor dropout start", t, 0.0, 1e6, "s")
        if not 0.0 < dur <= 1e6:
            raise ConfigError(f"sensor dropout duration={dur!r} s must be > 0")
        rows.append((t, t + dur))
    return np.array(rows, dtype=float).reshape(-1, 2)


def parse_groups(text: str) -> tuple[str, ...]:
    """``"all"`` or ``"encoders+imu"`` → the groups named (:data:`SENSOR_GROUPS`)."""
    if text.strip() == "all":
        return SENSOR_GROUPS
    names = tuple(n.strip() for n in text.split("+"))
    for n in names:
        if n not in SENSOR_GROUPS:
            raise ConfigError(
                f"sensor_dropout_sensors={text!r}: {n!r} is unknown; valid: all, "
                f"{', '.join(SENSOR_GROUPS)} or several joined by '+'"
            )
    return names


@dataclass(frozen=True)
class FaultConfig(TerrainConfig):
    """The plant's faults (all off by default; docs/faults.md), and the terrain's fields
    (``terrain_slope_deg`` …, inherited from :class:`~quadarm.sim.terrain.TerrainConfig`).

    Attributes:
        push: pushes on ``push_body`` at its centre of mass: ``t:fx,fy,fz:duration`` items
            (start [s], force in the world frame [N], duration [s]) separated by ``;``, e.g.
            ``2.0:0,300,0:0.1`` (empty: none).
        push_body: the body pushed, a body of the plant's model (empty: the trunk).
        push_random_count: number of random pushes on ``push_body`` (0: none).
        push_random_force_n: magnitude of each random push [N]; horizontal, its direction
            drawn uniformly.
        push_random_duration_s: duration of each random push [s].
        push_random_start_s: start of the window the random push times are drawn in [s].
        push_random_end_s: end of that window [s] (times uniform in it).
        push_random_seed: seed of the random pushes' times and directions.
        foot_friction_lf: friction coefficient between the LF foot and the floor [-] (unset:
            the floor's, ``floor_friction``).
        foot_friction_rf: the same for the RF foot [-].
        foot_friction_lh: the same for the LH foot [-].
        foot_friction_rh: the same for the RH foot [-].
        sensor_noise_scale: multiple of every sensor error [-]: white noise, torque offsets, IMU
            noise and biases (1: as configured; encoder quantisation is unchanged).
        sensor_delay_s: extra delay of every sensor reading [s], rounded to whole ticks.
        actuator_delay_s: extra transport delay of every torque command [s], rounded to ticks.
        sensor_dropout_prob: probability per tick that each of the ``sensor_dropout_sensors``
            holds its last value [-].
        sensor_dropout_windows: ``t:duration`` windows [s] (``;``-separated) in which the
            ``sensor_dropout_sensors`` hold their last value.
        sensor_dropout_sensors: which sensors drop out: ``all``, ``encoders`` (angles and
            rates), ``torque``, ``imu`` (with the oracle's base state), or several joined by
            ``+``.
        joint_failure: an actuated joint whose drive loses its torque at
            ``joint_failure_time_s`` (its command is zero from then on; the torque decays
            through the actuator's dynamics) (empty: none).
        joint_failure_time_s: time of the torque loss [s].
        payload_drop_time_s: the payload is detached at this time [s] (unset: never).
    """

    push: str = ""
    push_body: str = ""
    push_random_count: int = 0
    push_random_force_n: float = 0.0
    push_random_duration_s: float = 0.1
    push_random_start_s: float = 1.0
    push_random_end_s: float = 10.0
    push_random_seed: int = 0
    foot_friction_lf: float | None = None
    foot_friction_rf: float | None = None
    foot_friction_lh: float | None = None
    foot_friction_rh: float | None = None
    sensor_noise_scale: float = 1.0
    sensor_delay_s: float = 0.0
    actuator_delay_s: float = 0.0
    sensor_dropout_prob: float = 0.0
    sensor_dropout_windows: str = ""
    sensor_dropout_sensors: str = "all"
    joint_failure: str = ""
    joint_failure_time_s: float = 0.0
    payload_drop_time_s: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()  # the terrain's fields
        parse_pushes(self.push)
        parse_windows(self.sensor_dropout_windows)
        parse_groups(self.sensor_dropout_sensors)
        if not 0 <= self.push_random_count <= 1000:
            raise ConfigError(
                f"push_random_count={self.push_random_count!r} is out of range; valid: 0 … 1000"
            )
        check_range("push_random_force_n", self.push_random_force_n, 0.0, MAX_PUSH_N, "N")
        if not 0.0 < self.push_random_duration_s <= 10.0:
            raise ConfigError(
                f"push_random_duration_s={self.push_random_duration_s!r} s is out of range; "
                "valid: > 0 … 10 s"
            )
        check_range("push_random_start_s", self.push_random_start_s, 0.0, 1e6, "s")
        check_range("push_random_end_s", self.push_random_end_s, self.push_random_start_s, 1e6, "s")
        if self.push_random_seed < 0:
            raise ConfigError(f"push_random_seed={self.push_random_seed!r} must be ≥ 0")
        for leg, mu in self.foot_friction.items():
            check_range(f"foot_friction_{leg.lower()}", mu, 0.05, 3.0)
        check_range("sensor_noise_scale", self.sensor_noise_scale, 0.0, 100.0)
        check_range("sensor_delay_s", self.sensor_delay_s, 0.0, MAX_DELAY_S, "s")
        check_range("actuator_delay_s", self.actuator_delay_s, 0.0, MAX_DELAY_S, "s")
        check_range("sensor_dropout_prob", self.sensor_dropout_prob, 0.0, 1.0)
        check_range("joint_failure_time_s", self.joint_failure_time_s, 0.0, 1e6, "s")
        if self.payload_drop_time_s is not None:
            check_range("payload_drop_time_s", self.payload_drop_time_s, 0.0, 1e6, "s")

    # ------------------------------------------------------------------ derived
    @property
    def foot_friction(self) -> dict[str, float]:
        """Leg (LF, RF, LH, RH) → its friction coefficient, for the feet that have their own."""
        values = {
            "LF": self.foot_friction_lf,
            "RF": self.foot_friction_rf,
            "LH": self.foot_friction_lh,
            "RH": self.foot_friction_rh,
        }
        return {leg: float(mu) for leg, mu in values.items() if mu is not None}

    def pushes(self) -> np.ndarray:
        """Every push, scheduled and random: array (k, 5) of start [s], force [N] (world
        frame), duration [s]."""
        fixed = parse_pushes(self.push)
        n = self.push_random_count
        if n == 0 or self.push_random_force_n == 0.0:
            return fixed
        rng = np.random.default_rng(self.push_random_seed)
        t = rng.uniform(self.push_random_start_s, self.push_random_end_s, n)
        angle = rng.uniform(0.0, 2.0 * math.pi, n)
        f = self.push_random_force_n
        rand = np.column_stack(
            [
                t,
                f * np.cos(angle),
                f * np.sin(angle),
                np.zeros(n),
                np.full(n, self.push_random_duration_s),
            ]
        )
        return np.vstack([fixed, rand[np.argsort(t, kind="stable")]])

    def dropout_windows(self) -> np.ndarray:
        """The dropout windows: array (k, 2) of start and end [s]."""
        return parse_windows(self.sensor_dropout_windows)

    def dropout_groups(self) -> tuple[str, ...]:
        """The sensor groups that drop out (:data:`SENSOR_GROUPS`)."""
        return parse_groups(self.sensor_dropout_sensors)

    @property
    def sensors_faulty(self) -> bool:
        """Whether a reading is delayed or can be held (the plant then runs the sensor stage)."""
        return (
            self.sensor_delay_s > 0.0
            or self.sensor_dropout_prob > 0.0
            or bool(self.sensor_dropout_windows.strip())
        )


__all__ = [
    "MAX_DELAY_S",
    "MAX_PUSH_N",
    "SENSOR_GROUPS",
    "FaultConfig",
    "parse_groups",
    "parse_pushes",
    "parse_windows",
]
