"""What the controller sees in the realistic world: real sensors → contact → base-state EKF.

The one object an experiment loop needs (:func:`make_estimated_sensing`)::

    sensing = make_estimated_sensing(plant)          # sensors, contact estimator, EKF
    meas = sensing.reset(plant)                      # at the start pose, before the first tick
    for each tick:
        meas = sensing.measure(plant, stance)        # instead of plant.measure()
        out = controller.compute(meas, reference(t, meas)); stance = reference.stance; …

``stance`` is the gait schedule's stance flags (the last reference's; all feet standing). Per
tick: :class:`~quadarm.sim.sensors.RealSensors` reads the plant; the contact of each foot is
the schedule's stance confirmed by the foot force estimated from the joint torques
(:class:`~quadarm.estimation.legs.ContactEstimator`, with the EKF's orientation) and by a slide
check: a foot whose velocity over the ground, ``v̂ + R̂(ω × s_i + J_i q̇_i)`` less the rolling
of its sphere, exceeds ``slip_speed_mps`` is not used (it slides: the crawl's feet do around
touchdown and before lift-off) and is re-initialised once it stops; the two slowest feet in
contact always stay (with fewer, an error of v̂ could drop them all and then grow unchecked); the
:class:`~quadarm.estimation.base_ekf.InvariantEkf` propagates with the IMU (the stance feet
moving by their rolling) and corrects with the contact feet. The returned
:class:`~quadarm.interfaces.Measurement` has the estimated base pose and velocity;
:attr:`EstimatedSensing.last` keeps the raw reading (IMU sample included).

The tick after the sensor reading runs as one compiled call
(:class:`~quadarm.estimation.ekf_kernel.FastTick`, ≈ 10 µs) unless ``SensingConfig(fast=False)``
asks for the NumPy/Pinocchio reference it is tested against (≈ 150 µs); where the sensors'
compiled reading applies too (no sensor faults), :meth:`EstimatedSensing.measure` runs both in
one compiled call and makes the raw reading (``last``) only when it is read.

Ground truth enters once: at :meth:`EstimatedSensing.reset` the estimator starts at the plant's
pose and velocity (the odometry frame is the world frame of the start), as a robot whose start
pose is defined as its origin.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numba as nb
import numpy as np

from quadarm.errors import SolverError, check_range
from quadarm.estimation.base_ekf import EkfConfig, InvariantEkf
from quadarm.estimation.ekf_kernel import MIN_FEET, FastTick, leg_chains, tick_packed
from quadarm.estimation.legs import ContactEstimator
from quadarm.interfaces import ImuMeasurement, Measurement
from quadarm.sim.plant import Plant
from quadarm.sim.sensors import (
    _ACC,
    _EXTRA,
    _GYRO,
    _W,
    RealSensorConfig,
    RealSensors,
    _reading_packed,
)

_ALL = np.ones(4, dtype=bool)


@nb.njit(cache=True)
def _read_and_estimate(  # type: ignore[no-untyped-def]
    RP, acc_adr, t, enc_noise, enc_std, step, inv_dt, filtered, tau_noise, h, o, imu_err, out,
    EP, dt, sched, out_contact,
):  # fmt: skip
    """:meth:`EstimatedSensing.measure`'s two compiled calls in one: the sensors' reading
    (:func:`~quadarm.sim.sensors._reading_packed`, pack ``RP``, into ``out``) and the
    estimator's tick (:func:`~quadarm.estimation.ekf_kernel.tick_packed`, pack ``EP``) on
    the views of ``out`` that the reading's :class:`ImuMeasurement` has as fields: the same
    calls on the same values in the same order."""
    _reading_packed(
        RP, acc_adr, t, enc_noise, enc_std, step, inv_dt, filtered, tau_noise, h, o, imu_err,
        out,
    )  # fmt: skip
    n = (out.shape[0] - _EXTRA) // 3
    e = 3 * n
    tick_packed(
        EP, out[:n], out[n : 2 * n], out[2 * n : e], out[e + _GYRO : e + _GYRO + 3],
        out[e + _ACC :], out[e + _W : e + _W + 3], dt, sched, out_contact,
    )  # fmt: skip


@dataclass(frozen=True)
class SensingConfig:
    """Settings of :class:`EstimatedSensing`.

    Attributes:
        sensors: the sensor models (default: HyQ's, with the plant's seed where ``seed`` is
            left at 0 — pass ``RealSensorConfig(seed=…)`` to choose it).
        ekf: the estimator's noise model; ``None``: from the IMU's datasheet and the encoders
            (:meth:`EkfConfig.for_imu`).
        force_contact: confirm the schedule's stance with the foot force (``False``: the
            schedule alone).
        contact_fraction: force threshold as a fraction of a foot's share of the weight.
        rolling: the stance feet's centres move as their spheres roll with the lower legs
            (:meth:`~quadarm.estimation.legs.ContactEstimator.foot_motion`).
        slip_speed_mps: a stance foot whose velocity over the ground, ``v̂ + R̂(ω × s + J q̇)``
            less its rolling, exceeds this [m/s] is sliding and not used (0: no check), except
            that the two slowest feet in contact always stay
            (:data:`~quadarm.estimation.ekf_kernel.MIN_FEET`); a dropped foot is re-initialised
            when it stops (a touchdown).
        fast: run the compiled per-tick kernel (:mod:`quadarm.estimation.ekf_kernel`);
            ``False``: the NumPy/Pinocchio reference it is tested against.
    """

    sensors: RealSensorConfig = field(default_factory=RealSensorConfig)
    ekf: EkfConfig | None = None
    force_contact: bool = True
    contact_fraction: float = 0.1
    rolling: bool = True
    slip_speed_mps: float = 0.05
    fast: bool = True

    def __post_init__(self) -> None:
        check_range("sensing.contact_fraction", self.contact_fraction, 0.0, 1.0)
        check_range("sensing.slip_speed_mps", self.slip_speed_mps, 0.0, 10.0, "m/s")


class EstimatedSensing:
    """Real sensors, contact estimation and the base-state EKF of one plant."""

    def __init__(self, plant: Plant, config: SensingConfig | None = None) -> None:
        self.config = cfg = config if config is not None else SensingConfig()
        sc = cfg.sensors
        if sc.seed == 0 and plant.config.seed != 0:
            sc = replace(sc, seed=plant.config.seed)
        self.sensors = RealSensors(plant, sc)
        imu = self.sensors.imu_spec
        ekf_cfg = cfg.ekf
        if ekf_cfg is None:
            ekf_cfg = EkfConfig.for_imu(imu.gyro, imu.acc, encoder_std_rad=sc.encoder_std_rad)
        self.contact_estimator = ContactEstimator(
            plant.desc, fraction=cfg.contact_fraction, mass_kg=plant.total_mass
        )
        self.ekf = InvariantEkf(plant.desc, ekf_cfg, legs=self.contact_estimator.kin)
        self.n_leg_joints = plant.desc.n_leg_joints
        self.contact = np.ones(len(plant.desc.legs), dtype=bool)
        self._last: ImuMeasurement | None = None
        #: the fused tick's reading (buffer, time, IMU time), made into ``last`` when read
        self._pending: tuple[np.ndarray, float, float] | None = None
        self._kernel: FastTick | None = None
        chain = leg_chains(self.contact_estimator.kin) if cfg.fast else None
        if chain is not None:
            radius = self.contact_estimator.foot_radius if cfg.rolling else 0.0
            self._kernel = FastTick(
                self.ekf, self.contact_estimator, chain, cfg.force_contact, radius,
                cfg.slip_speed_mps,
            )  # fmt: skip

    @property
    def fused(self) -> bool:
        """Whether :meth:`measure` runs the reading and the estimator's tick in one compiled
        call (the compiled tick is in use and no sensor fault applies)."""
        return self._kernel is not None and self.sensors.compiled_now

    @property
    def last(self) -> ImuMeasurement | None:
        """The last tick's raw reading (IMU sample included); None before the first. The
        fused tick (:meth:`measure`) makes it when it is read, from the reading's buffer."""
        if self._pending is not None:
            out, t, t_imu = self._pending
            self._last = self.sensors.reading_of(out, t, t_imu)
            self._pending = None
        return self._last

    @last.setter
    def last(self, raw: ImuMeasurement | None) -> None:
        self._last = raw
        self._pending = None

    def reset(self, plant: Plant) -> Measurement:
        """Start sensors and estimator at the plant's current state; the first measurement."""
        self.sensors.reset(plant)
        raw = self.sensors.measure(plant)
        gt = plant.ground_truth()
        return self.start(raw, gt.R_base_to_world, plant.data.qvel[:3], gt.p_base_W)

    def start(
        self, raw: ImuMeasurement, R: np.ndarray, v: np.ndarray, p: np.ndarray
    ) -> Measurement:
        """Start the estimator (not the sensors) from the reading ``raw`` at the base pose
        ``R``, velocity ``v`` [m/s] and position ``p`` [m] (world frame); the estimate."""
        start = replace(
            raw, p_base_W=np.array(p), R_base_to_world=np.array(R), v_base_W=np.array(v)
        )
        self.ekf.reset(start)
        self.contact[:] = True
        self.last = raw
        return self.ekf.estimate(raw)

    def measure(self, plant: Plant, stance: np.ndarray | None = None) -> Measurement:
        """One tick: read the sensors, decide the contacts, run the EKF; the estimated
        measurement. ``stance``: the schedule's stance flags (``None``: all feet).

        With the compiled reading and tick in use (no sensor faults) both run in one
        compiled call (:func:`_read_and_estimate`), the same values as
        ``update(sensors.measure(plant), stance)`` (tests/test_sensing.py)."""
        s, k = self.sensors, self._kernel
        if k is None or not s.compiled_now:
            return self.update(s.measure(plant), stance)
        sched = _ALL if stance is None else np.asarray(stance, dtype=bool)
        args, out, t, t_imu = s.compiled_prelude(plant)
        # the raw reading, as update's ``last``: kept even where the EKF's tick fails (the
        # reading, first in the call, cannot)
        self._pending = (out, t, t_imu)
        try:
            _read_and_estimate(*args, k.slots(), s.dt, sched, self.contact)  # type: ignore[call-arg]
        except ValueError as exc:  # the EKF's Cholesky factorisation's refusal
            raise SolverError(f"FastTick: {exc}") from exc
        n = s.n
        return k.estimate(t, out[:n], out[n : 2 * n], out[2 * n : 3 * n])

    def update(self, raw: ImuMeasurement, stance: np.ndarray | None = None) -> Measurement:
        """The estimator's part of :meth:`measure` for a reading ``raw`` already taken (replays
        of recorded readings, benchmarks)."""
        self.last = raw
        sched = _ALL if stance is None else np.asarray(stance, dtype=bool)
        if self._kernel is not None:
            return self._kernel.step(raw, sched, self.contact)
        self._update_reference(raw, sched)
        return self.ekf.estimate(raw)

    def _update_reference(self, raw: ImuMeasurement, sched: np.ndarray) -> None:
        """The NumPy/Pinocchio implementation of one tick (the fast kernel's reference)."""
        n = self.n_leg_joints
        ce, ekf, cfg = self.contact_estimator, self.ekf, self.config
        contact = ce.update(raw.q[:n], raw.tau[:n], ekf.R, sched)  # kinematics and forces
        self.contact[:] = contact if cfg.force_contact else sched
        w = raw.imu.gyro_B - ekf.b[:3]
        radius = ce.foot_radius if cfg.rolling else 0.0
        v_rel, roll = ce.foot_motion(raw.qd[:n], w, ekf.R, radius)
        if cfg.slip_speed_mps > 0.0:  # a foot sliding over the ground is not a contact …
            speed = np.linalg.norm(ekf.T[0] + v_rel - roll, axis=1)
            keep = self.contact & (speed <= cfg.slip_speed_mps)
            if keep.sum() < MIN_FEET:  # … but the MIN_FEET slowest feet in contact stay
                feet = np.flatnonzero(self.contact)
                keep[feet[np.argsort(speed[feet], kind="stable")[:MIN_FEET]]] = True
            self.contact &= keep
        ekf.propagate(raw.imu, roll)
        ekf.correct(ce.kin.feet_B, self.contact)


def make_estimated_sensing(plant: Plant, config: SensingConfig | None = None) -> EstimatedSensing:
    """Real sensors + contact + EKF for ``plant`` (see the module docstring); call
    :meth:`EstimatedSensing.reset` before the first tick."""
    return EstimatedSensing(plant, config)


__all__ = ["EstimatedSensing", "SensingConfig", "make_estimated_sensing"]
