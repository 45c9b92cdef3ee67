"""The sensors of a real robot, read off the plant: IMU, encoders, joint torque sensors, delay.

:class:`RealSensors` replaces :meth:`Plant.measure` where the controller should see only what
the robot's sensors give. Per tick it returns an :class:`~quadarm.interfaces.ImuMeasurement`:

* ``q``: encoder angles, quantised to ``2π / counts_per_rev`` (round to the nearest count) after
  optional white noise; ``q_meas = Δ · round((q + n)/Δ)``;
* ``qd``: joint rates from the *encoders*, not from the plant: the backward difference
  ``(q_k − q_{k−1})/dt`` of the quantised angles through a Butterworth low-pass (order 1 or 2,
  :mod:`quadarm.estimation.filters`, identical to ``scipy.signal.lfilter`` of
  ``butter(order, cutoff)``);
* ``tau``: the actuators' output torques plus a per-run offset ``N(0, σ_off²)`` and white noise
  ``N(0, σ²)`` per joint (legs and arm separately);
* ``imu``: an :class:`~quadarm.interfaces.ImuSample` from :class:`~quadarm.sim.imu.ImuModel`;
  its true values are the plant's: the specific force of MuJoCo's accelerometer at the trunk
  site (``Rᵀ(a − g)``, computed for the physics step that just ended, so it is the mean
  acceleration of that step) and the trunk's angular rate ``ω_B`` the step integrated with (the
  free joint's angular velocity; the site's frame is the trunk's);
* ``w_base_B``: the raw gyro; ``p_base_W``, ``v_base_W``, ``quat_base_xyzw``,
  ``R_base_to_world``: NaN — no sensor gives them; a base-state estimator fills them
  (:mod:`quadarm.estimation.base_ekf`), and a controller fed this measurement directly fails
  loudly instead of silently using ground truth.

A delay of ``delay_samples`` ticks applies to every channel (a ring buffer of the last
``delay_samples + 1`` readings): the reading returned at tick k was taken at tick
``k − delay_samples`` (``t`` of the measurement is the current time, ``imu.t`` the sample's).
Before ``delay_samples`` ticks have passed the oldest reading is repeated.

The plant's faults (:mod:`quadarm.sim.faults`) act here too: ``sensor_noise_scale`` multiplies
the IMU's error terms, the torque noise and offsets and the encoder noise (``imu_spec`` stays
the datasheet's: what an estimator is told); ``sensor_delay_s`` and the dropouts run the
reading through :class:`~quadarm.sim.fault_runtime.SensorFaultStage` after the delay line.

Seeds: one :class:`numpy.random.SeedSequence` per run spawns independent streams for the IMU,
the encoders and the torque sensors, so changing one sensor's settings does not change the
others' draws. Noise is drawn in blocks of ``block`` ticks (no per-tick generator calls).

Defaults (HyQ): 80 000 counts per revolution (HyQ's high-resolution relative encoders — from
memory), no encoder noise, a 2nd-order 100 Hz velocity filter, torque noise 0.5 Nm (legs) /
0.2 Nm (arm) and offsets of 1.0 Nm / 0.3 Nm (1σ; assumptions), no delay. A torque sensor's
error is specified as a fraction of its range, so on another robot the torque defaults scale
with its joints' torque limits (:func:`torque_sensor_scale`: the mean leg limit over HyQ's
150 Nm, the mean arm limit over the HyArm's): ANYmal's 80 Nm legs get 0.53 Nm of offset, a
Go2's 24–45 Nm legs 0.21 Nm. With HyQ's absolute 1 Nm, ANYmal's derived stance stiffness
(30 Nm/rad, 0.3 × HyQ's) turned seed 0's −1.9 Nm on RF's hip into a 0.06 rad error; its foot
slid at up to 0.25 m/s while in stance, and the walk left its support polygon (measured,
docs/worlds.md).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np

from quadarm.errors import ConfigError, check_range
from quadarm.estimation.filters import _UNFILTERED, LowPassConfig, _iir_channel, make_lowpass
from quadarm.interfaces import ImuMeasurement, ImuSample
from quadarm.packs import Pack, f1, f2, i1
from quadarm.sim.fault_runtime import sensor_stage
from quadarm.sim.imu import ImuModel, ImuSpec, default_imu, imu_spec
from quadarm.sim.plant import Plant

_NAN3 = np.full(3, np.nan)
_NAN4 = np.full(4, np.nan)
_NAN33 = np.full((3, 3), np.nan)


@dataclass(frozen=True)
class RealSensorConfig:
    """Settings of :class:`RealSensors` (units in brackets).

    Attributes:
        imu: IMU name (``kvh-1775``, ``bmi088``) or ``None``: the robot's kind (hydraulic legs:
            the KVH, electric: the BMI088).
        imu_error_scale: factor on every IMU error term (0: a perfect IMU, 1: the datasheet).
        counts_per_rev: encoder counts per joint revolution, or ``None`` for no quantisation.
        encoder_noise_std_rad: white noise added before quantisation [rad].
        velocity_cutoff_hz: cutoff of the joint-rate low-pass [Hz]; ``None``: raw differences.
        velocity_filter_order: 1 or 2.
        torque_noise_std_legs_nm, torque_noise_std_arm_nm: torque sensor white noise [Nm];
            ``None``: HyQ's 0.5 / 0.2 Nm times the robot's :func:`torque_sensor_scale`.
        torque_offset_std_legs_nm, torque_offset_std_arm_nm: per-run offset, 1σ [Nm];
            ``None``: HyQ's 1.0 / 0.3 Nm times the robot's :func:`torque_sensor_scale`.
        torque_loop_on_sensor: the joint's torque loop (hydraulic) or current loop (electric)
            is closed on this sensor's reading, as on the robots: the loop drives the reading
            to the command, so the offset becomes an error of the joint's true torque (the
            plant applies its output − offset) and the reading is the loop's output + noise.
            ``False``: the loop tracks the true torque and the offset is in the reading only.
        delay_samples: ticks between a reading and its delivery (every channel).
        seed: seed of the draws (the plant's seed where the caller passes none).
        block: ticks of noise drawn per vectorised call.
    """

    imu: str | None = None
    imu_error_scale: float = 1.0
    counts_per_rev: int | None = 80_000
    encoder_noise_std_rad: float = 0.0
    velocity_cutoff_hz: float | None = 100.0
    velocity_filter_order: int = 2
    torque_noise_std_legs_nm: float | None = None
    torque_noise_std_arm_nm: float | None = None
    torque_offset_std_legs_nm: float | None = None
    torque_offset_std_arm_nm: float | None = None
    torque_loop_on_sensor: bool = True
    delay_samples: int = 0
    seed: int = 0
    block: int = 1000

    def __post_init__(self) -> None:
        if self.imu is not None:
            imu_spec(self.imu)  # refuses an unknown name
        check_range("sensors.imu_error_scale", self.imu_error_scale, 0.0, 100.0)
        if self.counts_per_rev is not None and not (4 <= self.counts_per_rev <= 2**32):
            raise ConfigError(
                f"sensors.counts_per_rev={self.counts_per_rev!r} is out of range; "
                "valid: 4 … 2**32, or None (no quantisation)"
            )
        check_range("sensors.encoder_noise_std_rad", self.encoder_noise_std_rad, 0.0, 0.1, "rad")
        if self.velocity_filter_order not in (1, 2):
            raise ConfigError(
                f"sensors.velocity_filter_order={self.velocity_filter_order!r}; valid: 1, 2"
            )
        for name in (
            "torque_noise_std_legs_nm",
            "torque_noise_std_arm_nm",
            "torque_offset_std_legs_nm",
            "torque_offset_std_arm_nm",
        ):
            if getattr(self, name) is not None:
                check_range(f"sensors.{name}", getattr(self, name), 0.0, 100.0, "Nm")
        if not (0 <= self.delay_samples <= 100):
            raise ConfigError(f"sensors.delay_samples={self.delay_samples!r}; valid: 0 … 100")
        if self.seed < 0:
            raise ConfigError(f"sensors.seed={self.seed!r} must be ≥ 0")
        if self.block < 1:
            raise ConfigError(f"sensors.block={self.block!r} must be ≥ 1")

    @classmethod
    def ideal(cls, **kw: object) -> RealSensorConfig:
        """Noise-free sensors: a perfect IMU, no quantisation, exact torques, unfiltered
        encoder differences, no delay."""
        base: dict[str, object] = {
            "imu_error_scale": 0.0,
            "counts_per_rev": None,
            "velocity_cutoff_hz": None,
            "torque_noise_std_legs_nm": 0.0,
            "torque_noise_std_arm_nm": 0.0,
            "torque_offset_std_legs_nm": 0.0,
            "torque_offset_std_arm_nm": 0.0,
        }
        base.update(kw)
        return cls(**base)  # type: ignore[arg-type]

    @property
    def encoder_step_rad(self) -> float:
        """The quantisation step ``2π / counts_per_rev`` [rad] (0 without quantisation)."""
        return 0.0 if self.counts_per_rev is None else 2.0 * math.pi / self.counts_per_rev

    @property
    def encoder_std_rad(self) -> float:
        """Standard deviation of an encoder reading's error: ``√(σ² + Δ²/12)`` [rad]."""
        return math.hypot(self.encoder_noise_std_rad, self.encoder_step_rad / math.sqrt(12.0))


#: HyQ's torque sensor errors [Nm] (legs, arm): white noise and per-run offset, 1σ
#: (assumptions; what a ``None`` field of :class:`RealSensorConfig` scales).
HYQ_TORQUE_NOISE_NM = (0.5, 0.2)
HYQ_TORQUE_OFFSET_NM = (1.0, 0.3)


@functools.cache
def _reference_efforts() -> tuple[float, float]:
    """Mean torque limit [Nm] of the paper robot's leg joints and of its arm's joints (from its
    description): the ranges of the sensors :data:`HYQ_TORQUE_NOISE_NM` and
    :data:`HYQ_TORQUE_OFFSET_NM` describe (HyQ: 150 Nm; the HyArm: 125 Nm)."""
    from quadarm.robots.registry import PAPER_ROBOT, load_robot

    ref = load_robot(PAPER_ROBOT)
    e = np.array([ref.limits[j].effort for j in ref.actuated_joints])
    return float(np.mean(e[: ref.n_leg_joints])), float(np.mean(e[ref.n_leg_joints :]))


def torque_sensor_scale(effort: np.ndarray, n_leg_joints: int) -> tuple[float, float]:
    """(legs, arm) factors on HyQ's torque sensor errors for a robot with joint torque limits
    ``effort`` (actuated order, legs first) [Nm]: its mean leg limit over HyQ's, its mean arm
    limit over the HyArm's (1, 1 for HyQ + HyArm; an arm-less robot's arm factor is 1, unused).
    A torque sensor's error is a fraction of its range, as datasheets state it."""
    e = np.asarray(effort, dtype=float)
    ref_legs, ref_arm = _reference_efforts()
    legs = float(np.mean(e[:n_leg_joints])) / ref_legs
    arm = float(np.mean(e[n_leg_joints:])) / ref_arm if e.size > n_leg_joints else 1.0
    return legs, arm


def torque_error_std(
    hyq: tuple[float, float],
    legs: float | None,
    arm: float | None,
    effort: np.ndarray,
    n_leg_joints: int,
) -> np.ndarray:
    """Per actuated joint, a torque sensor error's σ [Nm]: ``legs`` on the leg joints and
    ``arm`` on the arm's, or for a ``None`` HyQ's (``hyq``: legs, arm) times
    :func:`torque_sensor_scale`."""
    k_legs, k_arm = torque_sensor_scale(effort, n_leg_joints)
    out = np.full(len(effort), hyq[1] * k_arm if arm is None else arm)
    out[:n_leg_joints] = hyq[0] * k_legs if legs is None else legs
    return out


def torque_sensor_stds(
    config: RealSensorConfig, effort: np.ndarray, n_leg_joints: int
) -> tuple[np.ndarray, np.ndarray]:
    """Per actuated joint, the torque sensor's white-noise σ and per-run offset σ [Nm]: the
    config's values, or for a ``None`` field HyQ's times :func:`torque_sensor_scale`."""
    c = config
    std = torque_error_std(HYQ_TORQUE_NOISE_NM, c.torque_noise_std_legs_nm,
                           c.torque_noise_std_arm_nm, effort, n_leg_joints)  # fmt: skip
    off = torque_error_std(HYQ_TORQUE_OFFSET_NM, c.torque_offset_std_legs_nm,
                           c.torque_offset_std_arm_nm, effort, n_leg_joints)  # fmt: skip
    return std, off


def imu_of(config: RealSensorConfig, legs_actuation: str) -> ImuSpec:
    """The IMU a config names (or the robot's default), its errors scaled."""
    spec = default_imu(legs_actuation) if config.imu is None else imu_spec(config.imu)
    return spec.scaled(config.imu_error_scale)


@nb.njit(cache=True)
def _joint_readings(
    qpos: np.ndarray,
    q_idx: np.ndarray,
    enc_noise: np.ndarray,
    enc_std: float,
    step: float,
    q_prev: np.ndarray,
    inv_dt: float,
    filtered: bool,
    lp_c: np.ndarray,
    lp_z: np.ndarray,
    lp_y: np.ndarray,
    tau_out: np.ndarray,
    offset: np.ndarray,
    tau_noise: np.ndarray,
    ring_q: np.ndarray,
    ring_qd: np.ndarray,
    ring_tau: np.ndarray,
    h: int,
) -> None:
    """One tick of every joint's encoder, velocity and torque reading into row ``h`` of the
    delay line: ``q = rint((q_true + σ n) / step) step`` (``np.round``'s half-to-even),
    ``q̇ = LP((q − q_prev) / T)``, ``τ = τ_out + offset + noise``; ``q_prev ← q``. The
    element-wise NumPy expressions of :meth:`RealSensors.measure`, the same operations in the
    same order (tests/test_real_sensors.py)."""
    for i in range(q_idx.shape[0]):
        q = qpos[q_idx[i]] + enc_std * enc_noise[i]
        if step > 0.0:
            q = np.rint(q / step) * step
        raw = (q - q_prev[i]) * inv_dt
        q_prev[i] = q
        if filtered:
            qd = _iir_channel(raw, lp_c, lp_z, i)
            lp_y[i] = qd
        else:
            qd = raw
        ring_q[h, i] = q
        ring_qd[h, i] = qd
        ring_tau[h, i] = tau_out[i] + offset[i] + tau_noise[i]


#: Layout of :func:`_reading`'s buffer after the 3n joint values: the four unmeasured base
#: fields (NaN: p 3, quaternion 4, R 9, v 3), the gyro as ``w_base_B``, the IMU sample's gyro
#: and specific force.
_BASE, _W, _GYRO, _ACC, _EXTRA = 0, 19, 22, 25, 28


@nb.njit(cache=True)
def _reading(  # type: ignore[no-untyped-def]
    qpos, qvel, sensordata, acc_adr, t, q_idx, enc_noise, enc_std, step, q_prev, inv_dt,
    filtered, lp_c, lp_z, lp_y, tau_out, offset, tau_noise, ring_q, ring_qd, ring_tau, ring_imu,
    h, o, imu_err, out,
):  # fmt: skip
    """:meth:`RealSensors.measure` without faults in one call: :func:`_joint_readings` into
    row ``h``, the IMU sample (true rate and specific force plus this tick's errors
    ``imu_err``) into the IMU's row ``h``, then the reading of row ``o`` into ``out``
    (3n + 28; :data:`_EXTRA`)."""
    _joint_readings(qpos, q_idx, enc_noise, enc_std, step, q_prev, inv_dt, filtered, lp_c, lp_z,
                    lp_y, tau_out, offset, tau_noise, ring_q, ring_qd, ring_tau, h)  # fmt: skip
    ring_imu[h, 0] = t
    for j in range(3):
        ring_imu[h, 1 + j] = qvel[3 + j] + imu_err[j]
        ring_imu[h, 4 + j] = sensordata[acc_adr + j] + imu_err[3 + j]
    n = q_idx.shape[0]
    for i in range(n):
        out[i] = ring_q[o, i]
        out[n + i] = ring_qd[o, i]
        out[2 * n + i] = ring_tau[o, i]
    e = 3 * n
    for j in range(_W):
        out[e + _BASE + j] = np.nan
    for j in range(3):
        out[e + _W + j] = ring_imu[o, 1 + j]
        out[e + _GYRO + j] = ring_imu[o, 1 + j]
        out[e + _ACC + j] = ring_imu[o, 4 + j]


#: :func:`_reading_packed`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`): MuJoCo's
#: qpos, qvel and sensordata, the encoders' qpos indices, the previous angles, the rate
#: low-pass's coefficients, state and output, the actuator's output, the torque offset and the
#: four delay rings (angles, rates, torques, IMU)
_READING_PACK = "f1 f1 f1 i1 f1 f1 f2 f1 f1 f1 f2 f2 f2 f2"


@nb.njit(cache=True)
def _reading_packed(  # type: ignore[no-untyped-def]
    P, acc_adr, t, enc_noise, enc_std, step, inv_dt, filtered, tau_noise, h, o, imu_err, out
):  # fmt: skip
    """:func:`_reading` with the arrays that live as long as the sensors from their pack ``P``
    (:data:`_READING_PACK`)."""
    _reading(
        f1(P, 0), f1(P, 1), f1(P, 2), acc_adr, t, i1(P, 3), enc_noise, enc_std, step, f1(P, 4),
        inv_dt, filtered, f1(P, 5), f2(P, 6), f1(P, 7), f1(P, 8), f1(P, 9), tau_noise,
        f2(P, 10), f2(P, 11), f2(P, 12), f2(P, 13), h, o, imu_err, out,
    )  # fmt: skip


class RealSensors:
    """What a real robot's sensors read from one :class:`Plant` (see the module docstring).

    Args:
        plant: the plant read (its joint maps, actuator outputs and IMU sensors).
        config: sensor settings (default: HyQ's, the plant's seed).
    """

    def __init__(self, plant: Plant, config: RealSensorConfig | None = None) -> None:
        self.config = cfg = (
            config if config is not None else RealSensorConfig(seed=plant.config.seed)
        )
        self.n = n = plant.n
        self.dt = plant.dt
        #: the IMU's datasheet (what an estimator is told; a noise fault does not change it)
        self.imu_spec = imu_of(cfg, plant.desc.actuators.get("legs", "hydraulic"))
        faults = plant.config.faults
        k = faults.sensor_noise_scale  # the faults' noise multiple (1: as configured)
        actual = self.imu_spec if k == 1.0 else self.imu_spec.scaled(k)
        ss = np.random.SeedSequence(cfg.seed)
        s_imu, s_enc, s_tau = ss.spawn(3)
        self.imu = ImuModel(actual, plant.dt, int(s_imu.generate_state(1)[0]), cfg.block)
        self._rng_enc = np.random.default_rng(s_enc)
        self._rng_tau = np.random.default_rng(s_tau)
        std, off = torque_sensor_stds(cfg, plant.robot.effort, plant.robot.n_legs)
        std *= k
        off *= k
        self._enc_std = cfg.encoder_noise_std_rad * k
        #: The run's torque sensor offsets [Nm], actuated order.
        self.torque_offset = off * self._rng_tau.standard_normal(n)
        # the reading's offset from the true torque is ``torque_offset`` either way; with the
        # loop on the sensor it is the joint that is off, by −offset
        plant.torque_error[:] = self.torque_offset if cfg.torque_loop_on_sensor else 0.0
        self._reading_offset = 0.0 if cfg.torque_loop_on_sensor else self.torque_offset
        self._offset_n = np.broadcast_to(np.asarray(self._reading_offset, dtype=float), (n,)).copy()
        self._tau_std = std
        self._step = cfg.encoder_step_rad
        self._lp = (
            None
            if cfg.velocity_cutoff_hz is None
            else make_lowpass(
                cfg.velocity_filter_order,
                LowPassConfig(cfg.velocity_cutoff_hz, 1.0 / plant.dt),
                n,
            )
        )
        self._acc_adr = int(plant.model.sensor("imu_acc").adr[0])
        self._q_idx = plant.map.mj_q_idx
        self._blk_tau = np.empty((0, n))
        self._blk_enc = np.empty((0, n))
        self._k = 0
        d = cfg.delay_samples + 1
        self._ring_q = np.zeros((d, n))
        self._ring_qd = np.zeros((d, n))
        self._ring_tau = np.zeros((d, n))
        self._ring_imu = np.zeros((d, 7))  # t, gyro, acc
        self._head = -1
        self._filled = 0
        self._q_prev = np.zeros(n)
        #: the compiled reading's pack, with the MjData and angle buffer it was made of
        self._pack_key: tuple[object, np.ndarray, Pack] | None = None
        groups = ["encoders"] * (2 * n) + ["torque"] * n + ["imu"] * 7
        self._faults = sensor_stage(faults, groups, plant.dt, cfg.seed)  # delays, dropouts
        #: measure in one compiled call where no fault applies (:func:`_reading`); False: the
        #: NumPy path, the reference
        self.compiled = True
        self.reset(plant)

    # ------------------------------------------------------------------ state
    def reset(self, plant: Plant) -> None:
        """Start from the plant's current state at rest (encoder history, filters, delay line)."""
        self._q_prev = self._encoders(plant.data.qpos[self._q_idx])  # updated in place per tick
        if self._lp is not None:
            self._lp.reset(0.0)
        self._head = -1
        self._filled = 0
        if self._faults is not None:
            self._faults.reset()

    def _noise_rows(self) -> tuple[np.ndarray, np.ndarray]:
        if self._k >= len(self._blk_tau):
            b = self.config.block
            self._blk_tau = self._rng_tau.standard_normal((b, self.n)) * self._tau_std
            self._blk_enc = self._rng_enc.standard_normal((b, self.n))
            self._k = 0
        k = self._k
        self._k += 1
        return self._blk_tau[k], self._blk_enc[k]

    def _advance(self) -> tuple[int, int]:
        """The delay line one tick on: the row this tick writes and the oldest kept reading."""
        depth = len(self._ring_q)
        self._head = h = (self._head + 1) % depth
        self._filled = min(self._filled + 1, depth)
        return h, (h - self._filled + 1) % depth

    def _encoders(self, q_true: np.ndarray, noise: np.ndarray | None = None) -> np.ndarray:
        q = q_true if noise is None else q_true + self._enc_std * noise
        if self._step > 0.0:
            return np.round(q / self._step) * self._step
        return np.array(q, dtype=float)

    # ------------------------------------------------------------------ one tick
    def measure(self, plant: Plant) -> ImuMeasurement:
        """The sensors' reading at the plant's current time (delayed by ``delay_samples``)."""
        if self.compiled and self._faults is None:
            return self._measure_compiled(plant)
        d = plant.data
        tau_noise, enc_noise = self._noise_rows()
        h, o = self._advance()  # the row this tick writes, the oldest kept reading
        lp = self._lp
        f = _UNFILTERED if lp is None else lp  # the placeholder is not read
        # encoders, their rates and the torque sensors, into the delay line's row h
        _joint_readings(
            d.qpos, self._q_idx, enc_noise, self._enc_std, self._step, self._q_prev,
            1.0 / self.dt, lp is not None, f._c, f._z, f._y, plant.actuator.output, self._offset_n,
            tau_noise, self._ring_q, self._ring_qd, self._ring_tau, h,
        )  # fmt: skip
        a = self._acc_adr
        imu = self.imu.sample(float(d.time), d.qvel[3:6], d.sensordata[a : a + 3])
        self._ring_imu[h, 0] = imu.t
        self._ring_imu[h, 1:4] = imu.gyro_B
        self._ring_imu[h, 4:7] = imu.acc_B
        if o != h:
            r = self._ring_imu[o]
            imu = ImuSample(float(r[0]), self.dt, r[1:4].copy(), r[4:7].copy())
        q, qd, tau = self._ring_q[o], self._ring_qd[o], self._ring_tau[o]
        if self._faults is not None:  # delayed or held readings (faults)
            n = self.n
            x = self._faults(
                np.concatenate([q, qd, tau, [imu.t], imu.gyro_B, imu.acc_B]), float(d.time)
            )
            q, qd, tau = x[:n], x[n : 2 * n], x[2 * n : 3 * n]
            m = 3 * n
            imu = ImuSample(float(x[m]), self.dt, x[m + 1 : m + 4].copy(), x[m + 4 :].copy())
        return ImuMeasurement(
            t=float(d.time),
            q=q.copy(),
            qd=qd.copy(),
            tau=tau.copy(),
            p_base_W=_NAN3.copy(),
            quat_base_xyzw=_NAN4.copy(),
            R_base_to_world=_NAN33.copy(),
            v_base_W=_NAN3.copy(),
            w_base_B=imu.gyro_B.copy(),
            imu=imu,
        )

    def _measure_compiled(self, plant: Plant) -> ImuMeasurement:
        """:meth:`measure` in one compiled call (:func:`_reading`); no faults."""
        args, out, t, t_imu = self.compiled_prelude(plant)
        _reading_packed(*args)
        return self.reading_of(out, t, t_imu)

    @property
    def compiled_now(self) -> bool:
        """Whether :meth:`measure` takes the compiled reading (no faults)."""
        return self.compiled and self._faults is None

    def compiled_prelude(self, plant: Plant) -> tuple[tuple[Any, ...], np.ndarray, float, float]:
        """The compiled reading's Python part: :func:`_reading_packed`'s arguments, for the
        call here or inside a larger compiled call
        (:class:`~quadarm.sim.sensing.EstimatedSensing`), with this tick's encoder and
        torque noise rows, the delay line's rows (written, read), the IMU's errors and a
        fresh buffer for the reading (3n + 28); then that buffer, the time and the time of
        the IMU sample the reading holds (row ``o`` is not the row the call writes, or is
        ``t``'s)."""
        d = plant.data
        tau_noise, enc_noise = self._noise_rows()
        imu_err = self.imu.next_error()  # ImuModel.sample's stream
        h, o = self._advance()
        out = np.empty(3 * self.n + _EXTRA)  # one buffer per tick; the fields view it
        t = float(d.time)
        t_imu = t if h == o else float(self._ring_imu[o, 0])
        args = (
            self.reading_pack(plant).slots, self._acc_adr, t, enc_noise, self._enc_std,
            self._step, 1.0 / self.dt, self._lp is not None, tau_noise, h, o, imu_err, out,
        )  # fmt: skip
        return args, out, t, t_imu

    def reading_pack(self, plant: Plant) -> Pack:
        """:func:`_reading_packed`'s pack of the plant's and the sensors' arrays (made again
        where the plant's data or the angle buffer was replaced)."""
        d = plant.data
        key = self._pack_key
        if key is None or key[0] is not d or key[1] is not self._q_prev:
            lp = self._lp
            f = _UNFILTERED if lp is None else lp  # the placeholder is not read
            pack = Pack(
                [d.qpos, d.qvel, d.sensordata, np.asarray(self._q_idx, dtype=np.int64),
                 self._q_prev, f._c, f._z, f._y, plant.actuator.output, self._offset_n,
                 self._ring_q, self._ring_qd, self._ring_tau, self._ring_imu],
                _READING_PACK,
            )  # fmt: skip
            key = self._pack_key = (d, self._q_prev, pack)
        return key[2]

    def reading_of(self, out: np.ndarray, t: float, t_imu: float) -> ImuMeasurement:
        """The :class:`ImuMeasurement` whose fields view the compiled reading ``out`` taken at
        ``t`` (its IMU sample's time ``t_imu``)."""
        n = self.n
        e = 3 * n
        imu = ImuSample(t_imu, self.dt, out[e + _GYRO : e + _GYRO + 3], out[e + _ACC :])
        return ImuMeasurement(
            t=t,
            q=out[:n],
            qd=out[n : 2 * n],
            tau=out[2 * n : e],
            p_base_W=out[e : e + 3],
            quat_base_xyzw=out[e + 3 : e + 7],
            R_base_to_world=out[e + 7 : e + 16].reshape(3, 3),
            v_base_W=out[e + 16 : e + 19],
            w_base_B=out[e + _W : e + _W + 3],
            imu=imu,
        )


__all__ = [
    "RealSensorConfig",
    "RealSensors",
    "imu_of",
    "torque_error_std",
    "torque_sensor_scale",
    "torque_sensor_stds",
]
