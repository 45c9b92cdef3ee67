"""Slip detection for a floor whose friction the controller is not told: a stance foot that
moves is slipping, and the GRF QP's friction coefficient μ (eq. 6, :class:`~quadarm.control.
grf.GrfConfig`) is lowered online.

Each tick the stance feet's velocities ``ṗ_i = J_i v`` [m/s] (world frame) come from the
model state the controller already has: the contact Jacobians and the generalised velocity,
whose base part is the base-state estimator's (realistic world) or the plant's (oracle). A
stance foot is *slipping* when its horizontal speed exceeds ``speed_on_mps`` for
``confirm_s``. Only loaded feet are judged: a foot that touched down less than ``grace_s`` ago
is still settling, and a foot whose commanded normal force is below ``min_load_fraction`` of
all the feet's is being unloaded for its lift-off (such a foot slides a few centimetres on a
μ = 0.9 floor before it lifts, in the oracle world too: measured; lowering μ would not help
it). The slip *ends* when every judged stance foot is below ``speed_off_mps`` (a hysteresis
band, so noise near one threshold does not chatter). On a slip's start, and again
every ``cooldown_s`` while it lasts, μ ← max(``mu_min``, ``factor`` · μ). After ``recover_s``
without a slip μ rises again at ``recover_rate`` per second, up to the configured μ: a patch of
ice passed is not remembered for ever, and a new slip lowers μ at once.

Off by default (:attr:`SlipConfig.enabled`); it is switched on with the platform controller's
settings, ``PlatformConfig(slip=SlipConfig(enabled=True))`` in Python or
``[setup.platform.slip] enabled = true`` in a config file. Per tick: one (3c × nv)·nv product
and a few array operations on the c stance feet; the QP's :class:`GrfConfig` is replaced only
when μ changes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from quadarm.control.grf import GrfConfig
from quadarm.errors import ConfigError, check_range

#: While recovering, μ is raised in steps of this size [-].
RISE_STEP = 0.01


@dataclass(frozen=True)
class SlipConfig:
    """Settings of :class:`SlipDetector` (see the module docstring).

    Attributes:
        enabled: detect slip and lower the QP's μ (default off).
        speed_on_mps: horizontal speed of a stance foot counted as slipping [m/s].
        speed_off_mps: every judged stance foot below this speed ends a slip [m/s].
        confirm_s: how long a foot must exceed ``speed_on_mps`` before a slip is declared [s].
        grace_s: a foot is not judged for this long after it becomes a stance foot [s].
        min_load_fraction: a foot is judged only while its commanded normal force is at least
            this fraction of the sum over the feet [-].
        factor: μ is multiplied by this on each lowering [-] (0.3 … 0.99).
        mu_min: the lowest μ the QP is given [-].
        cooldown_s: shortest time between two lowerings during one slip [s].
        recover_s: time without a slip after which μ rises again [s].
        recover_rate: rise of μ per second once recovering [1/s].
        period_s: the control period the detector is called at [s] (the plant's 1 ms).
    """

    enabled: bool = False
    speed_on_mps: float = 0.15
    speed_off_mps: float = 0.05
    confirm_s: float = 0.02
    grace_s: float = 0.08
    min_load_fraction: float = 0.15
    factor: float = 0.8
    mu_min: float = 0.2
    cooldown_s: float = 0.25
    recover_s: float = 5.0
    recover_rate: float = 0.02
    period_s: float = 1e-3

    def __post_init__(self) -> None:
        check_range("slip.speed_on_mps", self.speed_on_mps, 1e-3, 2.0, "m/s")
        check_range("slip.speed_off_mps", self.speed_off_mps, 0.0, self.speed_on_mps, "m/s")
        check_range("slip.confirm_s", self.confirm_s, 0.0, 1.0, "s")
        check_range("slip.grace_s", self.grace_s, 0.0, 2.0, "s")
        check_range("slip.min_load_fraction", self.min_load_fraction, 0.0, 1.0)
        check_range("slip.factor", self.factor, 0.3, 0.99)
        check_range("slip.mu_min", self.mu_min, 0.01, 2.0)
        check_range("slip.cooldown_s", self.cooldown_s, 0.0, 10.0, "s")
        check_range("slip.recover_s", self.recover_s, 0.0, 3600.0, "s")
        check_range("slip.recover_rate", self.recover_rate, 0.0, 10.0, "1/s")
        if not 1e-4 <= self.period_s <= 1e-2:
            raise ConfigError(
                f"slip.period_s={self.period_s!r} s is out of range; valid: 1e-4 … 0.01 s"
            )


class SlipDetector:
    """Slip from the stance feet's velocities, and the QP's μ lowered with hysteresis.

    Args:
        config: thresholds and rates.
        grf: the QP's configuration; its μ is the one restored after a slip.
        n_feet: number of feet.
    """

    def __init__(self, config: SlipConfig, grf: GrfConfig, n_feet: int) -> None:
        self.config = config
        self.nominal = grf
        self.n_feet = n_feet
        dt = config.period_s
        self._confirm = max(1, round(config.confirm_s / dt))
        self._grace = round(config.grace_s / dt)
        self._cooldown = round(config.cooldown_s / dt)
        self._recover = round(config.recover_s / dt)
        self._rise = config.recover_rate * dt
        self.reset()

    def reset(self) -> None:
        """Forget every slip: μ back to the configured one."""
        self.grf = self.nominal
        self.mu = self.nominal.mu
        self._rising = self.mu  # μ of the recovery ramp (applied in steps of RISE_STEP)
        self.slipping = False
        self.tick = 0
        self._above = np.zeros(self.n_feet, dtype=np.int64)  # ticks above speed_on, per foot
        self._stance_since = np.zeros(self.n_feet, dtype=np.int64)
        self._stance = np.zeros(self.n_feet, dtype=bool)
        self._last_lower = -(10**12)
        self._last_slip = -(10**12)
        #: (time since reset [s], the new μ) of every lowering
        self.lowerings: list[tuple[float, float]] = []
        #: the largest horizontal speed of a judged stance foot so far [m/s]
        self.max_speed = 0.0

    def update(self, stance: np.ndarray, feet_vel_W: np.ndarray, normal_N: np.ndarray) -> GrfConfig:
        """One tick: ``stance`` (n_feet,) bool, the feet's velocities (n_feet, 3) [m/s], world
        frame, and their commanded normal forces (n_feet,) [N]. Returns the QP configuration to
        use from the next tick on (its ``mu`` lowered after a slip)."""
        c = self.config
        k = self.tick
        self.tick += 1
        new = stance & ~self._stance
        self._stance_since[new] = k
        self._stance = stance.copy()
        loaded = normal_N >= c.min_load_fraction * max(float(normal_N.sum()), 1e-9)
        judged = stance & loaded & (k - self._stance_since >= self._grace)
        speed = np.hypot(feet_vel_W[:, 0], feet_vel_W[:, 1])
        speed = np.where(judged, speed, 0.0)
        top = float(speed.max())
        self.max_speed = max(self.max_speed, top)
        fast = speed > c.speed_on_mps
        self._above = np.where(fast, self._above + 1, 0)
        if not self.slipping and np.any(self._above >= self._confirm):
            self.slipping = True
            self._lower(k)
        elif self.slipping and top < c.speed_off_mps:
            self.slipping = False
        elif self.slipping and k - self._last_lower >= self._cooldown:
            self._lower(k)
        if self.slipping:
            self._last_slip = k
        elif self._rising < self.nominal.mu and k - self._last_slip >= self._recover:
            self._rising = min(self.nominal.mu, self._rising + self._rise)
            if self._rising - self.mu >= RISE_STEP or self._rising == self.nominal.mu:
                self._set_mu(self._rising)  # in steps: the QP's rows are not rebuilt every tick
        return self.grf

    def _lower(self, k: int) -> None:
        self._last_lower = k
        mu = max(self.config.mu_min, self.config.factor * self.mu)
        if mu < self.mu:
            self._set_mu(mu)
            self.lowerings.append((k * self.config.period_s, mu))

    def _set_mu(self, mu: float) -> None:
        if mu != self.mu:
            self.grf = replace(self.nominal, mu=mu)
        self.mu = mu
        self._rising = mu

    def feet_velocities(self, Jc: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The feet's velocities (n_feet, 3) [m/s] from the stacked contact Jacobians
        (3 n_feet × nv, world-aligned) and the generalised velocity (nv,)."""
        return (Jc @ v).reshape(self.n_feet, 3)


__all__ = ["SlipConfig", "SlipDetector"]
