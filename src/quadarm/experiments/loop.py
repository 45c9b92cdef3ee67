"""The closed loop shared by every experiment: the 1 kHz tick of the design page.

measure → reference → (estimators, inside the controller) → torques → apply → step → record.
The loop stops early when the robot falls; the log is closed in every case (also on an error,
Ctrl-C or SIGTERM), so a run that fails midway leaves a readable ``log.h5`` whose ``completed``
attribute stays false (``failed`` says why); it is flushed every 250 ticks (0.25 s simulated).
"""

from __future__ import annotations

import gc
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba as nb
import numpy as np

from quadarm.control.wholebody import WholeBodyController
from quadarm.experiments.events import EventQueue, PlantEvent
from quadarm.interfaces import ControlOutput, GroundTruth, Measurement, Reference
from quadarm.io.recorder import Recorder
from quadarm.packs import f1
from quadarm.planning.support_kernel import (
    _NO_POINT,
    HYPOT,
    REFERENCE,
    _margin_value,
    stance_margin,
)
from quadarm.sim import truth_kernel
from quadarm.sim.plant import Plant
from quadarm.sim.sensing import EstimatedSensing

#: The trunk counts as fallen when it touches the ground, tilts past this angle [rad] …
FALL_TILT_RAD = 0.5
#: … or its origin drops below this fraction of its height when the loop starts (the plant is
#: reset then, standing in its home pose). The fraction is the threshold used since the first
#: release, 0.35 m, over HyQ + HyArm's standing height 0.59926 m, so that robot keeps exactly
#: 0.35 m (see :func:`fall_height_m`).
HYQ_STANDING_HEIGHT_M = 0.5992595750374549
FALL_HEIGHT_FRACTION = 0.35 / HYQ_STANDING_HEIGHT_M  # ≈ 0.584
#: The fall is checked (and the progress bar advanced) every this many ticks (20 ms at 1 kHz).
FALL_CHECK_TICKS = 20
#: Whether the loop freezes Python's garbage collector's objects for its duration
#: (:func:`gc.freeze`, undone at its end): what exists when it starts (≈ 160 000 tracked
#: objects after a run's setup: the models, Numba's and LLVM's state) is left out of the
#: collections made while it runs. Without it, one full collection over them, ≈ 100 ms, fell
#: inside each 10 s walk measured (docs/benchmarks.md); the collections of what the ticks
#: make are unchanged. Left alone where the collector is off or something is frozen already.
FREEZE_GC = True


@contextmanager
def frozen_gc() -> Iterator[None]:
    """For its duration, the objects that exist when it starts are frozen
    (:data:`FREEZE_GC`; :func:`gc.unfreeze` at its end)."""
    frozen = FREEZE_GC and gc.isenabled() and gc.get_freeze_count() == 0
    if frozen:
        gc.freeze()
    try:
        yield
    finally:
        if frozen:
            gc.unfreeze()


def fall_height_m(standing_height_m: float) -> float:
    """The trunk height [m] below which a robot standing at ``standing_height_m`` has fallen."""
    return FALL_HEIGHT_FRACTION * float(standing_height_m)


def signals(plant: Plant, estimator: bool = False) -> dict[str, tuple[int, ...]]:
    """The logged signals and their shapes, from the plant's description (``log.h5``'s
    columns; ``qpos_true`` is the plant's MuJoCo qpos, ground truth, for replays).
    ``estimator``: add the base-state estimate (``base_*_est``) and the contact it used."""
    desc = plant.desc
    n = len(desc.actuated_joints)
    n_feet = len(desc.legs)
    extra: dict[str, tuple[int, ...]] = {}
    if estimator:
        extra = {
            "base_pos_est_W": (3,),
            "base_vel_est_W": (3,),
            "base_rpy_est": (3,),
            "contact_est": (n_feet,),
        }
    return {
        "t": (),
        "com_W": (3,),
        "com_des_W": (3,),
        "com_model_W": (3,),
        "base_pos_W": (3,),
        "base_rpy": (3,),
        "q": (n,),
        "qd": (n,),
        "arm_q_des": (len(desc.arm_joints),),
        "tau_cmd": (n,),
        "tau_meas": (n,),
        "forces_W": (3 * n_feet,),
        "feet_W": (3 * n_feet,),
        "stance": (n_feet,),
        "qp_ok": (),
        "qp_fallback": (),
        "qp_time_s": (),
        "cone_margin_N": (),
        "payload_true_kg": (),
        "payload_est_kg": (),
        "stability_margin_m": (),
        "qpos_true": (plant.model.nq,),
        "base_vel_W": (3,),
        **extra,
    }


def rpy_from_matrix(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (ZYX) [rad]."""
    out = np.empty(3)
    _rpy(np.ascontiguousarray(R, dtype=float), out)
    return out


@nb.njit(cache=True)
def _rpy(R: np.ndarray, out: np.ndarray) -> None:
    """``(atan2(r21, r22), atan2(−r20, hypot(r00, r10)), atan2(r10, r00))``, compiled:
    libm's functions, ``math.atan2``'s and ``np.hypot``'s bits (tests/test_loop_kernels.py;
    NumPy's ``arctan2`` gives them too except on processors where NumPy has a SIMD version of
    its own, AVX-512, which differs in the last bit)."""
    out[0] = np.arctan2(R[2, 1], R[2, 2])
    out[1] = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    out[2] = np.arctan2(R[1, 0], R[0, 0])


@nb.njit(cache=True)
def _put(row: np.ndarray, k: int, a: np.ndarray) -> int:
    """``a``'s values (C order; booleans as 0/1) into ``row`` from ``k``; the next free
    index, or −1 where they do not fit (nothing written)."""
    if k < 0 or k + a.size > row.shape[0]:
        return -1
    i = k
    for x in a.flat:
        row[i] = x
        i += 1
    return i


@nb.njit(cache=True)
def _tick_row(  # type: ignore[no-untyped-def]
    row, t, com_W, com_des_W, com_model_W, base_pos_W, R_base, q, qd, arm_q_des, tau_cmd,
    tau_meas, forces_W, feet_W, stance, qp_ok, qp_fallback, qp_time_s, cone_margin_N,
    payload_true_kg, payload_est_kg, margin, mj, est, p_est, v_est, R_est, contact_est,
):  # fmt: skip
    """One tick's log row, the :func:`signals` in their order (the values :func:`tick_values`
    gives, as the recorder's per-signal writes store them: booleans as 0/1, ``base_rpy`` by
    :func:`_rpy`); with ``est`` the estimator's four. ``mj``: the pack of MuJoCo's ``qpos`` and
    ``qvel`` (:meth:`Plant.packs <quadarm.sim.plant.Plant.packs>`). Returns the values
    written, or −1 where they do not fit the row (the caller refuses the tick)."""
    if row.shape[0] < 1:
        return -1
    row[0] = t
    k = _put(row, 1, com_W)
    k = _put(row, k, com_des_W)
    k = _put(row, k, com_model_W)
    k = _put(row, k, base_pos_W)
    if k < 0 or k + 3 > row.shape[0]:
        return -1
    _rpy(R_base, row[k : k + 3])
    k = _put(row, k + 3, q)
    k = _put(row, k, qd)
    k = _put(row, k, arm_q_des)
    k = _put(row, k, tau_cmd)
    k = _put(row, k, tau_meas)
    k = _put(row, k, forces_W)
    k = _put(row, k, feet_W)
    k = _put(row, k, stance)
    if k < 0 or k + 7 > row.shape[0]:
        return -1
    row[k] = qp_ok
    row[k + 1] = qp_fallback
    row[k + 2] = qp_time_s
    row[k + 3] = cone_margin_N
    row[k + 4] = payload_true_kg
    row[k + 5] = payload_est_kg
    row[k + 6] = margin
    k = _put(row, k + 7, f1(mj, 0))
    k = _put(row, k, f1(mj, 1)[:3])
    if est:
        k = _put(row, k, p_est)
        k = _put(row, k, v_est)
        if k < 0 or k + 3 > row.shape[0]:
            return -1
        _rpy(R_est, row[k : k + 3])
        k = _put(row, k + 3, contact_est)
    return k


#: :func:`_truth_row`'s result where the margin is the reference's to compute (non-finite
#: positions, no stance foot, a length left to ``math.hypot``): the caller takes the three calls
TRUTH_ROW_REFERENCE = -2


@nb.njit(cache=True)
def _truth_row(  # type: ignore[no-untyped-def]
    row, TP, trunk, scratch, t, com_des_W, com_model_W, q, qd, arm_q_des, tau_cmd, tau_meas,
    forces_W, stance, qp_ok, qp_fallback, qp_time_s, cone_margin_N, payload_true_kg,
    payload_est_kg, with_margin, mj, est, p_est, v_est, R_est, contact_est,
):  # fmt: skip
    """The plant's ground truth gathered into ``scratch`` (:func:`~quadarm.sim.truth_kernel.
    gather_packed` on the pack ``TP``: what :meth:`Plant.ground_truth
    <quadarm.sim.plant.Plant.ground_truth>` returns), the stability margin of its CoM over
    its ``stance`` feet where ``with_margin`` (:func:`stance_stability_margin`; else NaN)
    and :func:`_tick_row` of them: ``(values written, margin)``, or
    :data:`TRUTH_ROW_REFERENCE` where the margin is the reference's to compute."""
    truth_kernel.gather_packed(TP, trunk, scratch)
    com = scratch[truth_kernel.COM : truth_kernel.COM + 3]
    p_base = scratch[truth_kernel.P : truth_kernel.P + 3]
    R_base = scratch[truth_kernel.R : truth_kernel.R + 9].reshape((3, 3))
    feet = scratch[truth_kernel.FEET :].reshape((-1, 3))
    margin = np.nan
    if with_margin:
        code, margin = _margin_value(com, feet, stance, _NO_POINT)
        if code == REFERENCE or code == HYPOT:
            return TRUTH_ROW_REFERENCE, margin
    n = _tick_row(
        row, t, com, com_des_W, com_model_W, p_base, R_base, q, qd, arm_q_des, tau_cmd,
        tau_meas, forces_W, feet, stance, qp_ok, qp_fallback, qp_time_s, cone_margin_N,
        payload_true_kg, payload_est_kg, margin, mj, est, p_est, v_est, R_est, contact_est,
    )  # fmt: skip
    return n, margin


def stance_stability_margin(ref: Reference, gt: GroundTruth) -> float:
    """The stability margin [m] of the plant's CoM over the support polygon of the
    reference's stance feet where the plant has them (``stance_margin`` of the ground truth:
    ``stability_margin``'s bits); the experiment loop computes it with the tick's log row in
    one compiled call (:class:`TickRecord`)."""
    return stance_margin(gt.com_W, gt.feet_W, ref.stance)


@nb.njit(cache=True)
def torque_ratios(tau: np.ndarray, effort: np.ndarray, n_legs: int) -> tuple[float, float]:
    """The largest ``|τ| / τ_max`` of every joint and of the first ``n_legs`` (the legs'):
    ``(np.abs(tau) / effort).max()`` and its legs' slice's, NaN when one is NaN."""
    top = -np.inf
    top_legs = -np.inf
    for i in range(tau.shape[0]):
        r = abs(tau[i]) / effort[i]
        if r != r:
            top = r
            if i < n_legs:
                top_legs = r
            continue
        if top == top and r > top:
            top = r
        if i < n_legs and top_legs == top_legs and r > top_legs:
            top_legs = r
    return top, top_legs


@dataclass
class LoopStats:
    """Counters of one closed-loop run."""

    ticks: int = 0
    fell: bool = False
    fall_time_s: float | None = None
    qp_failures: int = 0
    max_torque_ratio: float = 0.0
    max_torque_ratio_legs: float = 0.0
    wall_time_s: float = 0.0
    sim_time_s: float = 0.0
    #: of ``ticks``, those made by the compiled tick (experiments/compiled_tick.py)
    compiled_ticks: int = 0

    def metrics(self) -> dict[str, object]:
        """The metrics every experiment reports (definitions in docs/metrics.md)."""
        return {
            "fell": self.fell,
            "fall_time_s": self.fall_time_s,
            "qp_failures": self.qp_failures,
            "max_torque_ratio": self.max_torque_ratio,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "realtime_factor": self.sim_time_s / max(self.wall_time_s, 1e-9),
        }


ReferenceFn = Callable[[float, Measurement], Reference]
MarginFn = Callable[[Reference, GroundTruth], float]


def run_closed_loop(
    plant: Plant,
    controller: WholeBodyController,
    reference: ReferenceFn,
    duration: float,
    log_path: Path,
    events: Iterable[PlantEvent] = (),
    label: str = "simulating",
    progress: bool | None = None,
    stability_margin: MarginFn | None = None,
    attrs: dict[str, object] | None = None,
    sensing: EstimatedSensing | None = None,
) -> LoopStats:
    """Run ``duration`` seconds of the closed loop, logging every tick to ``log_path``.

    Args:
        plant: the simulated robot (already reset).
        controller: the whole-body controller (reset here with the first measurement).
        reference: ``(t, measurement) → Reference``.
        duration: simulated time [s].
        log_path: HDF5 log file to write.
        events: scheduled plant events (attaching a payload, pushes), each applied once before
            the first tick with ``t ≥ event.t_s`` (see :mod:`quadarm.experiments.events`).
        progress: show a progress bar (default: when stderr is a terminal).
        stability_margin: ``(reference, ground truth) → margin [m]`` logged every tick.
        sensing: the base-state estimator on real sensors; the controller and the reference
            then see only its output (given the gait schedule's stance of the previous tick);
            ``None``: the plant's own measurement (the oracle's base state).
    """
    from quadarm.experiments.compiled_tick import NOT_RUN, CompiledTick  # it imports this

    stats = LoopStats()
    n_ticks = round(duration / plant.dt)
    effort = plant.effort
    legs = controller.robot.leg_slice
    if legs.start not in (0, None) or legs.step not in (1, None):
        raise ValueError(f"the legs' joints must come first: leg_slice={legs!r}")
    n_legs = int(legs.stop)
    show = sys.stderr.isatty() if progress is None else progress
    queue = EventQueue(events)
    fall_height = fall_height_m(plant.data.qpos[2])
    meas = plant.measure() if sensing is None else sensing.reset(plant)
    controller.reset(meas)
    stance: np.ndarray | None = None
    t_wall = time.perf_counter()
    columns = signals(plant, estimator=sensing is not None)
    with (
        Recorder(log_path, columns, attrs={**(attrs or {}), "completed": False}) as rec,
        _Progress(show, label, n_ticks) as bar,
        frozen_gc(),
    ):
        tail = TickRecord(rec, plant, sensing, stability_margin)
        # the tick in one compiled call where it applies (experiments/compiled_tick.py)
        fast = CompiledTick.build(plant, controller, reference, sensing, tail, stats)
        try:
            for k in range(n_ticks):
                t = plant.time
                if queue.apply_due(t, plant) and fast is not None:
                    fast.leave()  # the plant changed: the compiled tick takes it anew
                fall_check = k % FALL_CHECK_TICKS == 0
                gt = NOT_RUN if fast is None else fast.run(t, fall_check)
                if gt is NOT_RUN:  # the tick call by call
                    if fast is not None and fast.stance is not None:
                        stance = fast.stance  # the last tick's, if the compiled call made it
                    meas = plant.measure() if sensing is None else sensing.measure(plant, stance)
                    ref = reference(t, meas)
                    stance = ref.stance
                    out: ControlOutput = controller.compute(meas, ref)
                    plant.apply(out.tau)
                    top, top_legs = torque_ratios(out.tau, effort, n_legs)  # |τ| / τ_max
                    stats.max_torque_ratio = max(stats.max_torque_ratio, top)
                    stats.max_torque_ratio_legs = max(stats.max_torque_ratio_legs, top_legs)
                    stats.qp_failures += int(out.qp_fallback)
                    # ground truth (the trunk's contacts on the fall checks), margin, log row
                    gt = tail(t, meas, ref, out, controller.payload_estimate_kg, fall_check)
                    plant.step()
                stats.ticks = k + 1
                if fall_check and gt is not None:
                    bar.advance(FALL_CHECK_TICKS)
                    # min/max: np.clip's value for a float (NaN passes), without its ≈ 10 µs
                    tilt = np.arccos(min(max(gt.R_base_to_world[2, 2], -1.0), 1.0))
                    if gt.trunk_on_ground or tilt > FALL_TILT_RAD or gt.p_base_W[2] < fall_height:
                        stats.fell = True
                        stats.fall_time_s = t
                        rec.set_attr("fell_at_s", t)
                        break
        finally:  # the compiled ticks' rows and state where the log and the objects keep them
            if fast is not None:
                fast.leave()
                stats.compiled_ticks = fast.compiled_ticks
        rec.set_attr("completed", not stats.fell)
    stats.wall_time_s = time.perf_counter() - t_wall
    stats.sim_time_s = stats.ticks * plant.dt
    return stats


#: the log row in one compiled call (:func:`_tick_row`); False: the recorder's per-signal
#: writes of :func:`tick_values`, its reference (tests/test_loop_kernels.py)
COMPILED_ROW = True


def tick_values(
    t: float,
    meas: Measurement,
    ref: Reference,
    out: ControlOutput,
    gt: GroundTruth,
    margin: float,
    payload_est_kg: float,
    plant: Plant,
    sensing: EstimatedSensing | None,
) -> dict[str, Any]:
    """One tick's logged values by signal name (:func:`signals`)."""
    est: dict[str, Any] = {}
    if sensing is not None:
        est = {
            "base_pos_est_W": meas.p_base_W,
            "base_vel_est_W": meas.v_base_W,
            "base_rpy_est": rpy_from_matrix(meas.R_base_to_world),
            "contact_est": sensing.contact,
        }
    return {
        **est,
        "t": t,
        "com_W": gt.com_W,
        "com_des_W": ref.com_W,
        "com_model_W": out.com_W,
        "base_pos_W": gt.p_base_W,
        "base_rpy": rpy_from_matrix(gt.R_base_to_world),
        "q": meas.q,
        "qd": meas.qd,
        "arm_q_des": ref.arm_q,
        "tau_cmd": out.tau,
        "tau_meas": meas.tau,
        "forces_W": out.forces_W.ravel(),
        "feet_W": gt.feet_W.ravel(),
        "stance": ref.stance,
        "qp_ok": out.qp_ok,
        "qp_fallback": out.qp_fallback,
        "qp_time_s": out.qp_time_s,
        "cone_margin_N": out.cone_margin_N,
        "payload_true_kg": gt.payload_kg,
        "payload_est_kg": payload_est_kg,
        "stability_margin_m": margin,
        "qpos_true": plant.data.qpos,
        "base_vel_W": plant.data.qvel[:3],
    }


def record_tick(
    rec: Recorder,
    t: float,
    meas: Measurement,
    ref: Reference,
    out: ControlOutput,
    gt: GroundTruth,
    margin: float,
    payload_est_kg: float,
    plant: Plant,
    sensing: EstimatedSensing | None,
) -> None:
    """Log one tick into ``rec`` (whose signals are :func:`signals`' of the plant, with the
    estimator's where ``sensing`` is given): its row in one compiled call, or
    :func:`tick_values` signal by signal (:data:`COMPILED_ROW`)."""
    if not COMPILED_ROW:
        rec.record(**tick_values(t, meas, ref, out, gt, margin, payload_est_kg, plant, sensing))
        return
    est = sensing is not None
    contact = _NO_CONTACT if sensing is None else sensing.contact
    n = _tick_row(
        rec.row(), t, gt.com_W, ref.com_W, out.com_W, gt.p_base_W, gt.R_base_to_world, meas.q,
        meas.qd, ref.arm_q, out.tau, meas.tau, out.forces_W, gt.feet_W, ref.stance,
        out.qp_ok, out.qp_fallback, out.qp_time_s, out.cone_margin_N, gt.payload_kg,
        payload_est_kg, margin, plant.packs().state.slots, est, meas.p_base_W, meas.v_base_W,
        meas.R_base_to_world, contact,
    )  # fmt: skip
    _commit(rec, n)


def _commit(rec: Recorder, n: int) -> None:
    """Store the row a compiled writer filled with ``n`` values (all the log's columns)."""
    if n != rec.width:
        raise ValueError(
            f"a tick's values fill {n} of the log's {rec.width} columns (−1: too many); "
            "valid: the shapes of signals()"
        )
    rec.commit()


_NO_CONTACT = np.zeros(0, dtype=bool)  # the oracle world's (not read)


def fused_record(plant: Plant, stability_margin: MarginFn | None) -> bool:
    """Whether :class:`TickRecord` makes the ground truth, the margin and the log row in one
    compiled call for this plant and margin function."""
    return bool(
        COMPILED_ROW and plant.compiled_truth
        and stability_margin in (None, stance_stability_margin)
    )  # fmt: skip


class TickRecord:
    """The tail of a tick: the plant's ground truth, the stability margin and the log row.

    Where the row is compiled (:data:`COMPILED_ROW`), so is the plant's truth
    (``Plant.compiled_truth``) and the margin is :func:`stance_stability_margin` or none, the
    three are one compiled call (:func:`_truth_row`, ≈ 3 calls' dispatch and the truth's
    object saved), and the ground truth is made as an object only where the caller asks for
    it (the loop's fall checks); otherwise ``plant.ground_truth``, the margin function and
    :func:`record_tick`, one after another. The log is the same to the bit either way
    (tests/test_loop_kernels.py).
    """

    def __init__(
        self,
        rec: Recorder,
        plant: Plant,
        sensing: EstimatedSensing | None,
        stability_margin: MarginFn | None,
    ) -> None:
        self.rec = rec
        self.plant = plant
        self.sensing = sensing
        self.stability_margin = stability_margin
        #: whether the three run as one compiled call
        self.fused = fused_record(plant, stability_margin)
        self._scratch = np.empty(truth_kernel.FEET + 3 * len(plant.foot_site_ids))

    def __call__(
        self,
        t: float,
        meas: Measurement,
        ref: Reference,
        out: ControlOutput,
        payload_est_kg: float,
        contacts: bool,
    ) -> GroundTruth | None:
        """Record the tick ``t``. Returns its ground truth, with the trunk's contacts where
        ``contacts``; on the fused path only then (else None)."""
        plant, rec = self.plant, self.rec
        sensing = self.sensing
        if self.fused:
            packs = plant.packs()
            contact = _NO_CONTACT if sensing is None else sensing.contact
            n, _ = _truth_row(
                rec.row(), packs.truth.slots, plant.trunk_id, self._scratch, t, ref.com_W,
                out.com_W, meas.q, meas.qd, ref.arm_q, out.tau, meas.tau, out.forces_W,
                ref.stance, out.qp_ok, out.qp_fallback, out.qp_time_s, out.cone_margin_N,
                plant.payload_kg, payload_est_kg, self.stability_margin is not None,
                packs.state.slots, sensing is not None, meas.p_base_W, meas.v_base_W,
                meas.R_base_to_world, contact,
            )  # fmt: skip
            if n != TRUTH_ROW_REFERENCE:
                _commit(rec, n)
                return plant.ground_truth(contacts=True) if contacts else None
        gt = plant.ground_truth(contacts=contacts)
        fn = self.stability_margin
        margin = np.nan if fn is None else fn(ref, gt)
        record_tick(rec, t, meas, ref, out, gt, margin, payload_est_kg, plant, sensing)
        return gt


class _Progress:
    """A rich progress bar, or nothing."""

    def __init__(self, show: bool, label: str, total: int) -> None:
        self.show = show
        self.label = label
        self.total = total
        self._progress: Any = None
        self._task: Any = None

    def __enter__(self) -> _Progress:
        if self.show:
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self._progress = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                TextColumn("{task.percentage:>3.0f}%"),
                TimeRemainingColumn(),
                transient=True,
            )
            self._progress.__enter__()
            self._task = self._progress.add_task(self.label, total=self.total)
        return self

    def advance(self, n: int) -> None:
        if self._progress is not None and self._task is not None:
            self._progress.advance(self._task, n)

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.__exit__(None, None, None)
