"""IMU error model: gyroscope and accelerometer from a named datasheet, seeded.

Each axis of each sensor measures ``y = x + b_on + b(t) + n(t)``:

* ``n``: white noise of one-sided density ``N`` (the datasheet's angle / velocity random walk),
  ``N·√fs`` standard deviation per sample, so that the Allan deviation is ``N/√τ``;
* ``b_on``: a constant turn-on bias, one draw per run, ``N(0, σ_on²)``;
* ``b``: the bias drift, a random walk ``b_{k+1} = b_k + K √dt w_k`` (rate random walk ``K``,
  Allan deviation ``K √(τ/3)``). ``K`` is set from the datasheet's *bias instability* ``B``,
  which datasheets quote as the floor (the minimum) of the Allan deviation: the minimum of
  ``N²/τ + K²τ/3`` is ``2NK/√3`` at ``τ* = √3 N/K``, so ``K = √3 B²/(2N)`` puts the floor at
  ``B``. (A real sensor's floor is flatter — flicker noise — and its drift beyond ``τ*``
  slower; the random walk is the pessimistic side, and it is exactly the bias model of the
  estimator, :mod:`quadarm.estimation.base_ekf`.)

The error process does not depend on the true signal (no scale-factor or g-sensitivity errors),
so it is generated in blocks of ``block`` samples (one vectorised call per block) and a tick
only adds a precomputed row; :meth:`ImuModel.errors` gives the very same stream as a batch.

Datasheets (values from memory of the public datasheets, not re-read against them):

* KVH 1775 (tactical grade: fibre-optic gyros, MEMS accelerometers), the IMU of HyQ (Nobili et
  al., RSS 2017); the 1750 has the same gyros and accelerometers. Gyro: angle random walk
  ≤ 0.012 °/√h, bias instability ≤ 0.05 °/h (1σ); accelerometer (±10 g): velocity random walk
  ≤ 0.12 mg/√Hz, bias instability ≤ 0.05 mg (1σ). Turn-on bias: gyro 2 °/h, accelerometer 1 mg
  (the least certain of these numbers).
* Bosch BMI088 (MEMS), typical of electric quadrupeds' boards. Gyro: noise density
  0.014 °/s/√Hz, bias stability 2 °/h, zero-rate offset ±1 °/s; accelerometer: noise density
  175 µg/√Hz, zero-g offset ±20 mg. The accelerometer's bias instability is not on the
  datasheet: 40 µg is an *estimate* typical of MEMS accelerometers of that class. The offsets
  are drawn with the datasheet's ± value as 1σ (a robot that calibrates its IMU at start-up
  has less).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadarm.analysis.allan import random_walk_avar, white_noise_avar
from quadarm.errors import ConfigError, UnknownNameError, check_range
from quadarm.interfaces import ImuSample

DEG = math.pi / 180.0
HOUR = 3600.0
G0 = 9.80665  # standard gravity [m/s²], the datasheets' "g"


@dataclass(frozen=True)
class ImuAxisSpec:
    """Error parameters of one sensor (gyroscope or accelerometer), the same on its 3 axes.

    Units: gyro rad/s (rates), accelerometer m/s² (specific force).

    Attributes:
        noise_density: white noise, one-sided density ``N`` [unit/√Hz] (ARW / VRW).
        bias_instability: the Allan deviation floor ``B`` [unit] (0: no bias drift).
        turn_on_bias_std: standard deviation of the per-run constant bias [unit].
    """

    noise_density: float
    bias_instability: float
    turn_on_bias_std: float = 0.0

    def __post_init__(self) -> None:
        for name in ("noise_density", "bias_instability", "turn_on_bias_std"):
            check_range(f"imu.{name}", getattr(self, name), 0.0, 100.0)
        if self.bias_instability > 0 and self.noise_density == 0:
            raise ConfigError(
                f"imu.bias_instability={self.bias_instability!r} needs a noise density > 0 "
                "(the floor is where white noise and bias walk meet); valid: noise_density > 0"
            )

    @property
    def rate_random_walk(self) -> float:
        """``K = √3 B²/(2N)`` [unit/s/√Hz]: the bias walk whose Allan floor with ``N`` is ``B``."""
        if self.bias_instability == 0.0:
            return 0.0
        return math.sqrt(3.0) * self.bias_instability**2 / (2.0 * self.noise_density)

    @property
    def floor_tau_s(self) -> float:
        """``τ* = √3 N/K`` [s]: where the Allan deviation has its floor (inf without drift)."""
        k = self.rate_random_walk
        return math.inf if k == 0.0 else math.sqrt(3.0) * self.noise_density / k

    def allan_deviation(self, tau: np.ndarray) -> np.ndarray:
        """The model's Allan deviation at ``tau`` [s] (closed form) [unit]."""
        t = np.asarray(tau, dtype=float)
        avar = white_noise_avar(self.noise_density, t) + random_walk_avar(self.rate_random_walk, t)
        return np.sqrt(avar)

    def scaled(self, factor: float) -> ImuAxisSpec:
        """Every error term times ``factor`` (0: a perfect sensor)."""
        return ImuAxisSpec(
            self.noise_density * factor,
            self.bias_instability * factor,
            self.turn_on_bias_std * factor,
        )


@dataclass(frozen=True)
class ImuSpec:
    """A named IMU: its gyroscope and accelerometer, and where the numbers come from."""

    name: str
    gyro: ImuAxisSpec
    acc: ImuAxisSpec
    source: str

    def scaled(self, factor: float) -> ImuSpec:
        """Every error term of both sensors times ``factor`` (0: perfect)."""
        return ImuSpec(self.name, self.gyro.scaled(factor), self.acc.scaled(factor), self.source)


KVH_1775 = ImuSpec(
    name="kvh-1775",
    gyro=ImuAxisSpec(
        noise_density=0.012 * DEG / math.sqrt(HOUR),  # ARW 0.012 °/√h = 3.5e-6 rad/s/√Hz
        bias_instability=0.05 * DEG / HOUR,  # 0.05 °/h
        turn_on_bias_std=2.0 * DEG / HOUR,  # 2 °/h
    ),
    acc=ImuAxisSpec(
        noise_density=0.12e-3 * G0,  # VRW 0.12 mg/√Hz
        bias_instability=0.05e-3 * G0,  # 0.05 mg
        turn_on_bias_std=1.0e-3 * G0,  # 1 mg
    ),
    source="KVH 1775/1750 datasheet (values from memory); HyQ's IMU (Nobili et al. 2017)",
)

BMI088 = ImuSpec(
    name="bmi088",
    gyro=ImuAxisSpec(
        noise_density=0.014 * DEG,  # 0.014 °/s/√Hz
        bias_instability=2.0 * DEG / HOUR,  # 2 °/h
        turn_on_bias_std=1.0 * DEG,  # zero-rate offset ±1 °/s, taken as 1σ
    ),
    acc=ImuAxisSpec(
        noise_density=175e-6 * G0,  # 175 µg/√Hz
        bias_instability=40e-6 * G0,  # estimate, not on the datasheet
        turn_on_bias_std=20e-3 * G0,  # zero-g offset ±20 mg, taken as 1σ
    ),
    source="Bosch BMI088 datasheet BST-BMI088-DS001 (values from memory; acc. bias "
    "instability estimated)",
)

#: IMUs by name.
IMUS: dict[str, ImuSpec] = {s.name: s for s in (KVH_1775, BMI088)}


def imu_spec(name: str) -> ImuSpec:
    """The IMU called ``name``; refuses an unknown name with one line listing the known."""
    try:
        return IMUS[name]
    except KeyError:
        raise UnknownNameError(f"imu={name!r} is unknown; valid: {', '.join(IMUS)}") from None


def default_imu(legs_actuation: str) -> ImuSpec:
    """HyQ's tactical-grade IMU for hydraulic robots, a MEMS one for electric ones."""
    return KVH_1775 if legs_actuation == "hydraulic" else BMI088


class ImuModel:
    """Seeded gyroscope + accelerometer errors at a fixed sample period.

    Args:
        spec: the IMU.
        dt: sample period [s] (the control period, 1 ms by default).
        seed: seed of this IMU's generator (turn-on biases first, then the blocks of errors).
        block: samples generated per vectorised call.
    """

    def __init__(self, spec: ImuSpec, dt: float = 1e-3, seed: int = 0, block: int = 1000):
        check_range("imu dt", dt, 1e-5, 10.0, "s")
        if block < 1:
            raise ConfigError(f"block={block!r} must be ≥ 1")
        self.spec = spec
        self.dt = float(dt)
        self.block = int(block)
        self._rng = np.random.default_rng(seed)
        axes = (spec.gyro,) * 3 + (spec.acc,) * 3  # channels: gyro x y z, acc x y z
        self._white = np.array([a.noise_density / math.sqrt(self.dt) for a in axes])
        self._walk = np.array([a.rate_random_walk * math.sqrt(self.dt) for a in axes])
        on = np.array([a.turn_on_bias_std for a in axes])
        #: The run's constant biases (gyro [rad/s] 3, acc [m/s²] 3).
        self.turn_on_bias = on * self._rng.standard_normal(6)
        self._drift = np.zeros(6)  # the bias walk's state after the last generated sample
        self._err = np.empty((0, 6))
        self._bias = np.empty((0, 6))
        self._i = 0

    def _next_block(self) -> None:
        n = self.block
        w = self._rng.standard_normal((2, n, 6))
        drift = self._drift + np.cumsum(self._walk * w[1], axis=0)
        self._drift = drift[-1].copy()
        self._bias = self.turn_on_bias + drift
        self._err = self._bias + self._white * w[0]
        self._i = 0

    def errors(self, n: int) -> np.ndarray:
        """The next ``n`` samples' total errors (n, 6): gyro x y z [rad/s], acc x y z [m/s²];
        the same stream :meth:`sample` adds (both consume it)."""
        rows = []
        need = int(n)
        while need > 0:
            if self._i >= len(self._err):
                self._next_block()
            take = min(need, len(self._err) - self._i)
            rows.append(self._err[self._i : self._i + take])
            self._i += take
            need -= take
        return np.concatenate(rows) if rows else np.empty((0, 6))

    def next_error(self) -> np.ndarray:
        """The next sample's total error (6,): gyro x y z [rad/s], acc x y z [m/s²] (a view of
        the stream :meth:`sample` adds)."""
        if self._i >= len(self._err):
            self._next_block()
        e = self._err[self._i]
        self._i += 1
        return e

    def sample(self, t: float, gyro_true_B: np.ndarray, acc_true_B: np.ndarray) -> ImuSample:
        """The measured sample from the true angular rate [rad/s] and specific force [m/s²]."""
        e = self.next_error()
        return ImuSample(t, self.dt, gyro_true_B + e[:3], acc_true_B + e[3:])

    @property
    def bias(self) -> np.ndarray:
        """The bias (turn-on + drift) of the last sample (6,), white noise excluded."""
        if self._i == 0:  # nothing drawn from the current block yet
            return self.turn_on_bias + self._drift if len(self._bias) == 0 else self._bias[-1]
        return np.array(self._bias[self._i - 1])


__all__ = [
    "BMI088",
    "IMUS",
    "KVH_1775",
    "ImuAxisSpec",
    "ImuModel",
    "ImuSpec",
    "default_imu",
    "imu_spec",
]
