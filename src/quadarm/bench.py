"""``quadarm bench``: where the closed-loop tick's time goes, against bare MuJoCo stepping.

One process measures, on one robot:

* **stand** — the standing robot under the platform and TDE controllers, arm held
  (:class:`~quadarm.experiments.common.StandingReference`, experiment A's setup at rest);
* **walk** — experiment D's pieces (crawl planner, arm moving, online payload estimator on),
  built by the walk experiment itself, measured after the crawl has started;
* **grf** — the GRF step of the platform controller alone (centroidal PD of eqs. 3–4, the QP of
  eqs. 5–6 built and solved, eq. 7's torques), the bare ``daqp.solve`` call on the same
  problem, the compiled call of DAQP's C solver alone (``daqp_direct_call_us``,
  :mod:`~quadarm.control.daqp_direct`: what the workspace's solve calls) and the same QP
  solved by quadprog.

Each tick runs the loop of :func:`quadarm.experiments.loop.run_closed_loop` stage by stage,
with ``time.perf_counter_ns`` between the stages (the controller's own calls, not a copy of
its arithmetic): sensing (the plant's measurement in the oracle world; the real sensors'
reading in the realistic one), base-state estimator (the realistic world's contact estimator
and EKF, :meth:`~quadarm.sim.sensing.EstimatedSensing.update`; 0 in the oracle world, and 0
where :meth:`~quadarm.sim.sensing.EstimatedSensing.measure` runs the reading and the
estimator's tick in one compiled call, ``EstimatedSensing.fused``: ``sensing`` holds both),
reference, payload estimator, model state (its arrays' preparation alone where the platform
controller makes the state's kernel call inside its own,
``WholeBodyController.state_in_platform``: the kernel's time is then in ``platform``),
platform controller, arm controller, control output,
apply, loop statistics, ground truth, stability margin, recorder (the real
:class:`~quadarm.io.recorder.Recorder` writing to a temporary file, the estimate's columns
included in the realistic world; where :class:`~quadarm.experiments.loop.TickRecord` makes
the ground truth, the margin and the row in one compiled call, ``fused_record``, the
recorder holds the three and ground truth and stability margin read 0) and plant step.
Inside the platform controller the GRF build (on the in-place path with the centroidal PD of
eqs. 3–4, computed in the same call), the GRF solve and the leg IK are timed by wrapping those
calls for the run (restored afterwards).

The tick itself (``tick_median_us``, ``tick_p99_us``, the ratio and the real-time factor) is
timed whole on ``--ticks`` further ticks, the experiment loop's body as it runs (sensing,
reference, ``WholeBodyController.compute``, apply, the loop's statistics, the tail, the
step) with one clock read before and one after and nothing timed inside it: the stages'
clock reads and the wrapper that times the platform's compiled call are not part of the tick
(``stages_tick_median_us``: the stage-timed ticks' sum, as the tick was measured up to
0cba965, ≈ 1.5–3 µs more).

Physics alone is measured on a second ``MjData`` of the same model from the same states, under
the same machine load: after each tick timed whole the plant's state is saved
(``mj_getState``, not timed), and after every 250 of those ticks (``BARE_BLOCK``) one bare
``mj_step`` from each of their states is timed in a block (``mj_step_median_us``, the ratio's
denominator: MuJoCo stepping with nothing in between, as a physics-only loop runs), so that the
ratio's two medians come from the same minutes (up to 0cba965 every bare step came after all
the ticks, and a change of the host's speed between them moved the ratio).
``mj_step_interleaved_median_us`` is the same step timed right after a tick instead, with the
caches as the Python tick leaves them: after each of ``--ticks`` more ticks that follow those
(the state copied into the second ``MjData``, then stepped), so that no timed tick starts on
what that copy and step leave in the caches, which the experiment loop never has (when each
measured tick followed them, the same tree read 2–8 % more, alternated pairs, README; the
first tick after each block of bare steps above is one in 250).

Both scenarios run in the default world, realistic (base-state estimator on real sensors, model
error, the realistic floor: what ``quadarm experiment`` and ``reproduce`` run), and again in
the oracle world (the plant's base state, no model error) under ``oracle``.

Times are medians and 99th percentiles over the measured ticks [µs]; the stages'
instrumentation adds ≈ 1.5–3 µs to their ticks (about 20 clock reads, and the wrapper that
times the platform's compiled call, ≈ 0.5–1 µs of it, in ``platform``), which the tick timed
whole does not have. ``realtime_factor`` is simulated time over wall time of the ticks timed
whole (the mean tick, not the median).
"""

from __future__ import annotations

import math
import os
import platform as _platform
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import daqp
import mujoco
import numpy as np

from quadarm.control import platform as platform_mod
from quadarm.control import platform_tick
from quadarm.control.centroidal import desired_accelerations
from quadarm.control.contacts import flat_ground_contacts
from quadarm.control.daqp_direct import quadprog as quadprog_direct
from quadarm.control.grf import GrfProblem, GrfSolution, build_grf_qp, solve_grf
from quadarm.control.grf_constraints import ConstraintBlock, LegTorqueLimits
from quadarm.control.platform import PlatformController
from quadarm.control.platform_kernel import grf_leg_torques
from quadarm.control.state import ModelState, model_state
from quadarm.control.wholebody import WholeBodyController, control_output
from quadarm.errors import ConfigError, check_range
from quadarm.experiments.world import World
from quadarm.interfaces import GroundTruth, Measurement, Reference
from quadarm.io.recorder import Recorder
from quadarm.model import native
from quadarm.sim import measure_kernel
from quadarm.sim.plant import Plant
from quadarm.sim.sensing import EstimatedSensing

#: The tick's stages, in the order they run.
STAGES = (
    "sensing", "base_estimator", "reference", "payload_estimator", "model_state", "platform",
    "arm", "output", "apply", "loop_stats", "ground_truth", "stability_margin", "recorder", "step",
)  # fmt: skip
#: Calls inside the platform controller timed on their own (part of ``platform``): on the
#: call-by-call path the QP's build, its solve and the joint PD; with the fused tick
#: (control/platform_tick.py) its one call, ``fused_tick`` (the model state's kernel where the
#: controller hands it over, leg gravity, joint PD, the QP's build, solve, eq. 7), or where it
#: is two calls (``PlatformController.one_call`` off, or no
#: C clock) ``fused_front`` (to the QP's build) and ``fused_back`` (solve, eq. 7). The parts
#: of the path not taken read 0.
PLATFORM_PARTS = (
    "grf_build", "grf_solve", "joint_pd", "fused_front", "fused_back", "fused_tick",
)  # fmt: skip
#: Former names of platform parts, reported beside the new ones: ``leg_ik`` was the IK's
#: Newton step alone until the joint PD became one compiled call that contains it.
PLATFORM_PART_ALIASES = {"leg_ik": "joint_pd"}
#: Ticks run before the measured ones (stand); the walk also waits for the crawl to start.
WARMUP_TICKS = 200
#: The ticks timed whole are followed, every this many, by bare ``mj_step`` from their states
BARE_BLOCK = 250

ReferenceFn = Callable[[float, Measurement], Reference]
MarginFn = Callable[[Reference, GroundTruth], float]


@dataclass
class TickTimes:
    """Per-tick times [ns] of one scenario: ``stages`` (ticks, len(STAGES)), ``parts`` (ticks,
    len(PLATFORM_PARTS)), ``mj_step`` and ``mj_step_interleaved`` (ticks,); ``allocations``:
    the Numba runtime's heap allocations per tick (None where it has no statistics)."""

    stages: np.ndarray
    parts: np.ndarray
    mj_step: np.ndarray
    mj_step_interleaved: np.ndarray
    dt: float
    allocations: float | None = None
    #: (ticks,) the ticks timed whole, nothing timed inside them (None: the stages' sums)
    whole: np.ndarray | None = None
    #: whether the robot fell (the loop's fall check) on the ticks after the stage-timed ones
    fell: bool = False
    #: of the ticks timed whole, those the compiled tick made (the rest call by call)
    compiled_ticks: int = 0

    def summary(self) -> dict[str, Any]:
        """Medians and p99 [µs], ratio to bare ``mj_step`` and real-time factor."""
        by_stage = self.stages.sum(axis=1) * 1e-3
        tick = by_stage if self.whole is None else self.whole * 1e-3
        mj = self.mj_step * 1e-3
        med = float(np.median(tick))
        mj_med = float(np.median(mj))
        return {
            "tick_median_us": med,
            "tick_p99_us": float(np.percentile(tick, 99)),
            "stages_tick_median_us": float(np.median(by_stage)),
            "fell": self.fell,
            "compiled_ticks": self.compiled_ticks,
            "mj_step_median_us": mj_med,
            "mj_step_p99_us": float(np.percentile(mj, 99)),
            "mj_step_interleaved_median_us": float(np.median(self.mj_step_interleaved)) * 1e-3,
            "ratio": med / mj_med,
            "realtime_factor": self.dt / (float(tick.mean()) * 1e-6),
            "ticks": int(tick.size),
            "stages": _medians(STAGES, self.stages),
            "stages_p99": {k: float(v) for k, v in zip(STAGES, _p99(self.stages), strict=True)},
            "platform_parts": _with_aliases(_medians(PLATFORM_PARTS, self.parts)),
            "numba_allocations_per_tick": self.allocations,
        }


def _with_aliases(parts: dict[str, float]) -> dict[str, float]:
    return {**parts, **{old: parts[new] for old, new in PLATFORM_PART_ALIASES.items()}}


def _medians(names: tuple[str, ...], ns: np.ndarray) -> dict[str, float]:
    return {k: float(v) for k, v in zip(names, np.median(ns, axis=0) * 1e-3, strict=True)}


def _p99(ns: np.ndarray) -> np.ndarray:
    out: np.ndarray = np.percentile(ns, 99, axis=0) * 1e-3
    return out


@contextmanager
def _timed_platform_parts(controller: WholeBodyController, acc: np.ndarray) -> Iterator[None]:
    """For the duration, ``acc[i]`` accumulates the time [ns] of PLATFORM_PARTS[i]'s calls."""
    platform = controller.platform
    if not isinstance(platform, PlatformController):
        yield
        return
    clock = time.perf_counter_ns

    def wrap(i: int, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                acc[i] += clock() - t0

        return timed

    build, solve = platform_mod.build_grf_qp, platform_mod.solve_grf
    platform_mod.build_grf_qp = wrap(0, build)  # type: ignore[assignment]
    platform_mod.solve_grf = wrap(1, solve)  # type: ignore[assignment]
    ws = getattr(platform, "grf", None)  # the in-place path (the calls above: the hand's)
    # the instance attributes wrapped, as they were (a caller's own wrapper is put back)
    held = [(platform, "_joint_pd", vars(platform).get("_joint_pd"))]
    if ws is not None:
        held += [(ws, name, vars(ws).get(name)) for name in ("build", "build_pd", "solve")]
    if ws is not None:
        ws.build = wrap(0, ws.build)
        ws.build_pd = wrap(0, ws.build_pd)  # the controller's call: eqs. (3)–(4) included
        ws.solve = wrap(1, ws.solve)
    platform._joint_pd = wrap(2, platform._joint_pd)  # type: ignore[method-assign]
    front, back = platform_tick.front, platform_tick.back
    one, with_state = platform_tick.tick, platform_tick.tick_state
    platform_tick.front = wrap(3, front)  # type: ignore[assignment]
    platform_tick.back = wrap(4, back)  # type: ignore[assignment]
    platform_tick.tick = wrap(5, one)  # type: ignore[assignment]
    platform_tick.tick_state = wrap(5, with_state)  # type: ignore[assignment]
    try:
        yield
    finally:
        platform_tick.front, platform_tick.back = front, back
        platform_tick.tick, platform_tick.tick_state = one, with_state
        platform_mod.build_grf_qp = build
        platform_mod.solve_grf = solve
        for obj, name, before in held:
            if before is None:
                delattr(obj, name)  # the instance attribute; the method shows again
            else:
                setattr(obj, name, before)


def run_ticks(
    plant: Plant,
    controller: WholeBodyController,
    reference: ReferenceFn,
    ticks: int,
    warmup: int,
    stability_margin: MarginFn | None = None,
    sensing: EstimatedSensing | None = None,
) -> TickTimes:
    """Run ``warmup`` then ``3 ticks`` closed-loop ticks: the first ``ticks`` after the
    warm-up stage by stage (the stages' times), the next ``ticks`` timed whole (the tick's
    time, and bare ``mj_step`` from their states), and bare ``mj_step`` right after each of
    the last ``ticks`` (module doc).

    The tick is :func:`~quadarm.experiments.loop.run_closed_loop`'s (without plant events) and
    :meth:`WholeBodyController.compute`'s, called piece by piece where it is timed stage by
    stage; the robot moves exactly as under the experiment loop (tests/test_bench.py checks
    it). ``sensing``: the realistic world's estimator (reset here, as the loop does);
    ``None``: the plant's measurement.
    """
    from quadarm.experiments.compiled_tick import NOT_RUN, CompiledTick
    from quadarm.experiments.events import EventQueue
    from quadarm.experiments.loop import (
        FALL_CHECK_TICKS,
        FALL_TILT_RAD,
        LoopStats,
        TickRecord,
        _Progress,
        fall_height_m,
        frozen_gc,
        record_tick,
        signals,
        torque_ratios,
    )

    n_stages = len(STAGES)
    stages = np.zeros((ticks, n_stages), dtype=np.int64)
    parts = np.zeros((ticks, len(PLATFORM_PARTS)), dtype=np.int64)
    mj_times = np.zeros(ticks, dtype=np.int64)
    mj_inter = np.zeros(ticks, dtype=np.int64)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    states = np.zeros((ticks, mujoco.mj_stateSize(plant.model, spec)))
    acc = np.zeros(len(PLATFORM_PARTS), dtype=np.int64)
    stamps = [0] * (n_stages + 1)
    clock = time.perf_counter_ns
    model, data = plant.model, plant.data
    bare = mujoco.MjData(model)
    effort = plant.effort
    ctrl = controller
    robot = ctrl.robot
    arm_sl = ctrl.arm_sl
    n_legs = robot.leg_slice.stop
    estimator = ctrl.payload_estimator
    max_ratio = max_ratio_legs = 0.0
    qp_failures = 0
    ctrl.reset(plant.measure() if sensing is None else sensing.reset(plant))
    fused_sensing = sensing is not None and sensing.fused
    counter = _AllocationCounter()
    stance: np.ndarray | None = None
    whole = np.zeros(ticks, dtype=np.int64)
    with (
        tempfile.TemporaryDirectory(prefix="quadarm-bench-") as tmp,
        Recorder(Path(tmp) / "log.h5", signals(plant, sensing is not None)) as rec,
        frozen_gc(),  # as the experiment loop's collector
        ExitStack() as timed_parts,
    ):
        timed_parts.enter_context(_timed_platform_parts(ctrl, acc))
        tail = TickRecord(rec, plant, sensing, stability_margin)
        for k in range(warmup + ticks):  # the warm-up, then the ticks timed stage by stage
            acc[:] = 0
            stamps[0] = clock()
            t = plant.time
            if sensing is None:
                meas = plant.measure()
                stamps[1] = stamps[2] = clock()
            elif fused_sensing:  # the reading and the estimator's tick in one compiled call
                meas = sensing.measure(plant, stance)
                stamps[1] = stamps[2] = clock()
            else:
                raw = sensing.sensors.measure(plant)
                stamps[1] = clock()
                meas = sensing.update(raw, stance)
                stamps[2] = clock()
            ref = reference(t, meas)
            stance = ref.stance
            stamps[3] = clock()
            if estimator is not None:
                ctrl.update_payload(estimator.update(robot, meas))
            stamps[4] = clock()
            s, call = ctrl.tick_state(meas)  # the state's call may be the platform's to make
            ctrl.state = s
            stamps[5] = clock()
            out_legs = ctrl.platform_compute(s, ref, meas, call)
            stamps[6] = clock()
            tau_arm = ctrl.arm.compute(
                meas.q[arm_sl], meas.qd[arm_sl], meas.tau[arm_sl], ref.arm_q, ref.arm_qd,
                ref.arm_qdd,
            )  # fmt: skip
            stamps[7] = clock()
            out = control_output(out_legs, tau_arm, s)  # as WholeBodyController.compute
            stamps[8] = clock()
            plant.apply(out.tau)
            stamps[9] = clock()
            top, top_legs = torque_ratios(out.tau, effort, n_legs)
            max_ratio = max(max_ratio, top)
            max_ratio_legs = max(max_ratio_legs, top_legs)
            qp_failures += int(out.qp_fallback)
            stamps[10] = clock()
            fall_check = k % FALL_CHECK_TICKS == 0
            if tail.fused:  # the truth, the margin and the row in one compiled call
                stamps[11] = stamps[12] = clock()
                tail(t, meas, ref, out, ctrl.payload_estimate_kg, fall_check)  # as the loop's
            else:
                gt = plant.ground_truth(contacts=fall_check)  # as the loop's
                stamps[11] = clock()
                margin = np.nan if stability_margin is None else stability_margin(ref, gt)
                stamps[12] = clock()
                record_tick(rec, t, meas, ref, out, gt, margin, ctrl.payload_estimate_kg,
                            plant, sensing)  # fmt: skip
            stamps[13] = clock()
            plant.step()
            stamps[14] = clock()
            i = k - warmup
            if i >= 0:  # the ticks timed stage by stage
                stages[i] = np.diff(stamps)
                parts[i] = acc
        timed_parts.close()  # the platform's calls as the loop makes them
        queue = EventQueue(())  # the loop's, with no events
        bar = _Progress(False, "", 0)  # the loop's progress bar, not shown
        fall_z = fall_height_m(plant.data.qpos[2])
        stats = LoopStats()  # the loop's counters (the bench reads the fall)
        stats.max_torque_ratio, stats.max_torque_ratio_legs = max_ratio, max_ratio_legs
        stats.qp_failures = qp_failures
        # the loop's compiled tick where it applies (experiments/compiled_tick.py)
        fast = CompiledTick.build(plant, ctrl, reference, sensing, tail, stats)
        compiled = 0
        timed_parts.enter_context(_leaving(fast))
        for j in range(2 * ticks):
            # the experiment loop's tick (run_closed_loop's body, without plant events and
            # the progress bar), timed whole: the goals' tick and the bare steps from its
            # states, then as many more, each followed by its state stepped bare, timed (a
            # copy and a step of a second MjData: the experiment loop has neither, and a tick
            # after them took 2–8 % longer, measured, so no timed tick follows); those count
            # the Numba runtime's allocations
            k = warmup + ticks + j
            t0 = clock()
            t = plant.time
            if queue.apply_due(t, plant) and fast is not None:
                fast.leave()
            fall_check = k % FALL_CHECK_TICKS == 0
            truth = NOT_RUN if fast is None else fast.run(t, fall_check)
            if truth is NOT_RUN:
                if fast is not None and fast.stance is not None:
                    stance = fast.stance  # as the loop's
                meas = plant.measure() if sensing is None else sensing.measure(plant, stance)
                ref = reference(t, meas)
                stance = ref.stance
                out = ctrl.compute(meas, ref)
                plant.apply(out.tau)
                top, top_legs = torque_ratios(out.tau, effort, n_legs)
                stats.max_torque_ratio = max(stats.max_torque_ratio, top)
                stats.max_torque_ratio_legs = max(stats.max_torque_ratio_legs, top_legs)
                stats.qp_failures += int(out.qp_fallback)
                truth = tail(t, meas, ref, out, ctrl.payload_estimate_kg, fall_check)
                plant.step()
            stats.ticks = k + 1
            if fall_check and truth is not None:  # the loop's fall check (the bench goes on)
                bar.advance(FALL_CHECK_TICKS)
                tilt = np.arccos(min(max(truth.R_base_to_world[2, 2], -1.0), 1.0))
                if truth.trunk_on_ground or tilt > FALL_TILT_RAD or truth.p_base_W[2] < fall_z:
                    stats.fell = True
            t1 = clock()
            if j < ticks:
                whole[j] = t1 - t0
                mujoco.mj_getState(model, data, states[j], spec)
                if j % BARE_BLOCK == BARE_BLOCK - 1 or j == ticks - 1:
                    # physics alone from this block's states, nothing in between: the
                    # ratio's two medians taken over the same minutes (the host's speed
                    # drifts between minutes)
                    for i in range(j - j % BARE_BLOCK, j + 1):
                        mujoco.mj_setState(model, bare, states[i], spec)
                        t0 = clock()
                        mujoco.mj_step(model, bare)
                        mj_times[i] = clock() - t0
                if j == ticks - 1:
                    counter.start()
                    compiled = 0 if fast is None else fast.compiled_ticks
            else:
                mujoco.mj_copyData(bare, model, data)
                t0 = clock()
                mujoco.mj_step(model, bare)
                mj_inter[j - ticks] = clock() - t0
    allocations = counter.stop(ticks)
    return TickTimes(
        stages, parts, mj_times, mj_inter, plant.dt, allocations, whole, stats.fell, compiled
    )  # fmt: skip


@contextmanager
def _leaving(fast: Any) -> Iterator[None]:
    """:meth:`CompiledTick.leave` at the end (the log's rows, the objects' state)."""
    try:
        yield
    finally:
        if fast is not None:
            fast.leave()


class _AllocationCounter:
    """The Numba runtime's own count of its heap allocations (arrays the compiled calls make,
    and the descriptor of each array a call from Python is handed), switched on between
    :meth:`start` and :meth:`stop`; None where this Numba has no runtime statistics. It is
    counted on ticks whose stages are not timed: the count adds to each allocation."""

    def __init__(self) -> None:
        import importlib

        try:
            nrt: Any = importlib.import_module("numba.core.runtime._nrt_python")
        except ImportError:  # pragma: no cover - every supported Numba has it
            nrt = None
        self._nrt = nrt if hasattr(nrt, "memsys_enable_stats") else None
        self._was = False
        self._at: int | None = None

    def start(self) -> None:
        nrt = self._nrt
        if nrt is None:
            return
        self._was = bool(nrt.memsys_stats_enabled())
        nrt.memsys_enable_stats()
        self._at = int(nrt.memsys_get_stats_alloc())

    def stop(self, ticks: int) -> float | None:
        """Allocations per tick over the ``ticks`` since :meth:`start` (None: not counted)."""
        nrt, at = self._nrt, self._at
        if nrt is None or at is None:
            return None
        count = int(nrt.memsys_get_stats_alloc()) - at
        if not self._was:
            nrt.memsys_disable_stats()
        self._at = None
        return count / ticks


# ------------------------------------------------------------------ the scenarios


#: The worlds a scenario runs in (docs/worlds.md); the first is the default.
WORLDS = ("realistic", "oracle")


@dataclass
class Scenario:
    """One benchmarked setup: plant, controller, reference, stability margin (or None), the
    realistic world's estimator (None in the oracle world) and the ticks before the measured
    motion starts (the walk's crawl start; 0 standing)."""

    plant: Plant
    controller: WholeBodyController
    reference: ReferenceFn
    stability_margin: MarginFn | None
    sensing: EstimatedSensing | None
    start: int = 0


def stand_scenario(robot: str, world: str = "realistic") -> Scenario:
    """Standing, arm held, in ``world``; the reference holds the pose of the first estimate."""
    from quadarm.experiments.common import (
        RobotSetup,
        StandingReference,
        build_system,
        home_arm,
        make_sensing,
    )
    from quadarm.planning.arm_trajectories import ArmTrajectory

    setup = RobotSetup(robot=robot, world=_world(world))
    plant, model, wbc = build_system(setup)
    sensing = make_sensing(setup, plant)
    meas = plant.measure() if sensing is None else sensing.reset(plant)
    reference = StandingReference(model, meas, ArmTrajectory(home_arm(model)))
    return Scenario(plant, wbc, reference, None, sensing)


def walk_scenario(robot: str, world: str = "realistic") -> Scenario:
    """Experiment D's pieces in ``world`` (arm moving, payload estimator on, the robot's walking
    speed as ``quadarm reproduce --robot`` uses it), built by the walk experiment itself."""
    from quadarm.experiments.common import make_sensing
    from quadarm.experiments.registry import get_experiment, make_config
    from quadarm.reproduce import robot_overrides

    # the reproduction's walk on this robot: its derived speed (hyq-hyarm: the paper's case)
    case = robot_overrides(robot, "walk", (("arm_motion", "sine"), ("duration_s", 60.0)))
    config = make_config("walk", {**dict(case), "robot": robot, "world": _world(world)})
    setup = get_experiment("walk").build(config)
    start = round(config.crawl.start_s / setup.plant.dt)
    sensing = make_sensing(config.setup, setup.plant)
    return Scenario(
        setup.plant, setup.controller, setup.reference, setup.stability_margin, sensing, start
    )


def _world(world: str) -> World:
    if world not in WORLDS:
        raise ConfigError(f"world (--world)={world!r} is unknown; valid: {', '.join(WORLDS)}")
    return cast(World, world)


def run_scenario(sc: Scenario, ticks: int, warmup: int) -> TickTimes:
    """:func:`run_ticks` of a scenario, the measured ticks after ``sc.start + warmup``."""
    return run_ticks(
        sc.plant, sc.controller, sc.reference, ticks, sc.start + warmup, sc.stability_margin,
        sc.sensing,
    )  # fmt: skip


# ------------------------------------------------------------------ the GRF step


def grf_step(
    platform: PlatformController, s: ModelState, ref: Reference, g_legs: np.ndarray
) -> tuple[GrfProblem, GrfSolution, np.ndarray]:
    """The platform controller's GRF step alone (:meth:`PlatformController.compute`'s lines,
    without the leg gravity, computed once by the caller, and the joint PD): centroidal PD
    (eqs. 3–4), the stance feet's QP (eqs. 5–6) built in place and solved
    (:class:`~quadarm.control.grf_fast.GrfWorkspace`), and the leg torques of eq. (7) [Nm].
    Returns the problem, the solution and those torques."""
    _, sol, tau_ff = _grf_step(platform, s, ref, g_legs)
    return platform.grf.problem(), sol, tau_ff


_NO_PD: dict[int, np.ndarray] = {}  # zero joint-PD torques per number of leg joints


def _grf_step(
    platform: PlatformController, s: ModelState, ref: Reference, g_legs: np.ndarray
) -> tuple[Any, GrfSolution, np.ndarray]:
    ws = platform.grf
    buf = ws.build_pd(
        ref.stance, platform.config.gains, ref, s.feet_W, s.com_W, s.com_vel_W, s.R, s.w_W,
        s.mass, s.I_G, s.Jc, g_legs,
    )  # fmt: skip
    sol = ws.solve(buf)
    forces = np.zeros((platform.n_feet, 3))
    tau_ff = np.empty(platform.n_leg_joints)
    no_pd = _NO_PD.get(platform.n_leg_joints)  # the joint PD is not part of this step
    if no_pd is None:
        no_pd = _NO_PD[platform.n_leg_joints] = np.zeros(platform.n_leg_joints)
    grf_leg_torques(sol.forces, buf.legs, s.Jc, platform.leg_v, g_legs, no_pd, forces, tau_ff)
    return buf, sol, tau_ff


def reference_grf_step(
    platform: PlatformController, s: ModelState, ref: Reference, g_legs: np.ndarray
) -> tuple[GrfProblem, GrfSolution, np.ndarray]:
    """:func:`grf_step` on the reference path (``build_grf_qp``, ``solve_grf``): the
    contacts, torque-limit block and problem objects made anew, as before the in-place path."""
    cfg = platform.config
    stance = ref.stance
    xdd_d, wd_d = _accelerations(platform, s, ref)
    legs = np.flatnonzero(stance)
    nf = platform.n_feet
    J_legs = None
    blocks: tuple[ConstraintBlock, ...] = ()
    if cfg.torque_limit_ratio is not None:
        n = len(legs)
        J = s.Jc.reshape(nf, 3, -1)[legs][:, :, platform.leg_v].reshape(n, 3, nf, 3)
        J_legs = J[np.arange(n), :, legs, :]
        tau_max = cfg.torque_limit_ratio * platform.effort_legs[legs]
        blocks = (LegTorqueLimits(g_legs.reshape(nf, 3)[legs], tau_max),)
    names = tuple(platform.robot.desc.legs[i] for i in legs)
    feet = flat_ground_contacts(names, s.feet_W[legs], cfg.grf, J_legs)
    problem = build_grf_qp(feet, s.com_W, s.mass, s.I_G, xdd_d, wd_d, cfg.grf, blocks=blocks)
    sol = solve_grf(problem)
    forces = np.zeros((nf, 3))
    forces[stance] = sol.forces
    tau_ff = -(s.Jc.T @ forces.ravel())[platform.leg_v] + g_legs
    return problem, sol, tau_ff


def _accelerations(
    platform: PlatformController, s: ModelState, ref: Reference
) -> tuple[np.ndarray, np.ndarray]:
    cfg = platform.config
    return desired_accelerations(
        cfg.gains, ref.com_W, s.com_W, ref.com_vel_W, s.com_vel_W, ref.R_base_W, s.R,
        ref.w_base_W, s.w_W,
    )  # fmt: skip


def quadprog_form(problem: GrfProblem) -> tuple[np.ndarray, ...]:
    """The GRF QP in quadprog's form ``min ½xᵀGx − aᵀx s.t. Cᵀx ≥ b``: (G, a, C, b); each
    finite bound of ``lower ≤ C f ≤ upper`` is one inequality."""
    C, lo, up = problem.C, problem.lower, problem.upper
    fu, fl = np.isfinite(up), np.isfinite(lo)
    Cq = np.ascontiguousarray(np.vstack([-C[fu], C[fl]]).T)
    bq = np.concatenate([-up[fu], lo[fl]])
    return np.ascontiguousarray(problem.H), -problem.g, Cq, bq


def _median_call_us(fn: Callable[[], Any], n: int) -> float:
    clock = time.perf_counter_ns
    out = np.empty(n, dtype=np.int64)
    for i in range(n):
        t0 = clock()
        fn()
        out[i] = clock() - t0
    return float(np.median(out)) * 1e-3


def bench_grf(
    platform: PlatformController, meas: Measurement, ref: Reference, calls: int
) -> dict[str, Any]:
    """The GRF step, the bare DAQP call, the wrapper and quadprog on the problem of ``meas``
    (medians over ``calls`` repeated calls each on that one problem, so with warm caches: the
    same calls inside the tick, ``platform_parts``, take longer) [µs]. ``quadprog_us`` is None
    where quadprog is not importable (it comes with the ``dev`` extras)."""
    import pinocchio as pin

    robot = platform.robot
    s = model_state(robot, meas)
    g_legs = pin.computeGeneralizedGravity(robot.model, robot.data, s.q)[platform.leg_v]
    ws = getattr(platform, "grf", None)
    if ws is None:  # a controller without the in-place path: its reference path alone
        problem, sol, _ = reference_grf_step(platform, s, ref, g_legs)
        step = _median_call_us(lambda: reference_grf_step(platform, s, ref, g_legs), calls)
        solve = _median_call_us(lambda: solve_grf(problem), calls)
        qp: tuple[np.ndarray, ...] = (problem.H, problem.g, problem.C, problem.upper, problem.lower)
        call = None
    else:
        problem, sol, _ = grf_step(platform, s, ref, g_legs)
        buf = ws.build(
            ref.stance, s.feet_W, s.com_W, s.mass, s.I_G, *_accelerations(platform, s, ref),
            s.Jc, g_legs,
        )  # fmt: skip
        step = _median_call_us(lambda: _grf_step(platform, s, ref, g_legs), calls)
        solve = _median_call_us(lambda: ws.solve(buf), calls)
        qp = (buf.H, buf.g, buf.C, buf.upper, buf.lower)
        call = buf.daqp_call
    H, C = problem.H, problem.C
    daqp_call = _median_call_us(lambda: daqp.solve(*qp), calls)
    direct = (
        None
        if call is None
        else _median_call_us(lambda: quadprog_direct(call.ptrs, call.words, call.sense), calls)
    )
    ref_step = _median_call_us(lambda: reference_grf_step(platform, s, ref, g_legs), calls)
    ref_solve = _median_call_us(lambda: solve_grf(problem), calls)
    out: dict[str, Any] = {
        "step_median_us": step,
        "solve_grf_us": solve,
        "daqp_call_us": daqp_call,
        "wrapper_overhead_us": solve - daqp_call,
        "daqp_direct_call_us": direct,
        "reference_step_median_us": ref_step,
        "reference_solve_grf_us": ref_solve,
        "quadprog_us": None,
        "quadprog_note": "",
        "quadprog_max_force_diff_N": None,
        "n_contacts": problem.n_contacts,
        "n_variables": int(H.shape[0]),
        "n_constraint_rows": int(C.shape[0]),
        "calls": calls,
    }
    try:
        import quadprog
    except ImportError:
        out["quadprog_note"] = "quadprog is not installed (pip install 'quadarm[dev]')"
        return out
    G, a, Cq, bq = quadprog_form(problem)
    x = quadprog.solve_qp(G, a, Cq, bq, 0)[0]
    out["quadprog_us"] = _median_call_us(lambda: quadprog.solve_qp(G, a, Cq, bq, 0), calls)
    out["quadprog_max_force_diff_N"] = float(np.abs(x - sol.forces.ravel()).max())
    return out


# ------------------------------------------------------------------ all of it


def machine() -> dict[str, Any]:
    """What ran the benchmark: processor, cores, Python, load average (1, 5, 15 min)."""
    proc = _platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                proc = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "processor": proc or _platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "mujoco": mujoco.__version__,
        "native_kernels": native.STATUS,  # model/native.py: compiled Pinocchio stages or not
        # sim/measure_kernel.py: the oracle world's reading compiled (MuJoCo's C functions found)
        "compiled_oracle_reading": measure_kernel.available(),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }


def run_world(robot: str, world: str, ticks: int, warmup: int) -> dict[str, Any]:
    """Stand and walk of ``robot`` in ``world``: their summaries and the standing scenario."""
    from quadarm.experiments.loop import fused_record

    stand_sc = stand_scenario(robot, world)
    stand = run_scenario(stand_sc, ticks, warmup).summary()
    walk_sc = walk_scenario(robot, world)
    walk = run_scenario(walk_sc, ticks, warmup).summary()
    walk["walking"] = True
    walk["payload_estimator"] = walk_sc.controller.payload_estimator is not None
    for r, sc in ((stand, stand_sc), (walk, walk_sc)):
        r["world"] = world
        r["base_estimator"] = sc.sensing is not None
        # the reading and the estimator's tick in one call, timed as ``sensing``
        r["fused_sensing"] = sc.sensing is not None and sc.sensing.fused
        # the model state's kernel called by the platform controller, timed in ``platform``
        r["state_in_platform"] = sc.controller.state_in_platform
        # the ground truth, the margin and the log row in one call, timed as ``recorder``
        r["fused_record"] = fused_record(sc.plant, sc.stability_margin)
        r["warmup_ticks"] = sc.start + warmup
        # bare mj_step includes the plant's noslip solver: the ratio's denominator depends on it
        r["noslip_iterations"] = int(sc.plant.model.opt.noslip_iterations)
    return {"stand": stand, "walk": walk, "_stand": stand_sc}


def run_bench(
    robot: str = "hyq-hyarm",
    ticks: int = 2000,
    warmup: int = WARMUP_TICKS,
    world: str = "realistic",
    oracle: bool = True,
) -> dict:
    """``quadarm bench``'s measurements (its ``--json`` object): ``stand`` and ``walk`` in
    ``world`` and, when that is the realistic world and ``oracle``, again in the oracle world
    (``oracle``: its ``stand`` and ``walk``); ``grf`` on the oracle's standing robot."""
    check_range("ticks (--ticks)", ticks, 10, 1_000_000)
    _world(world)
    before = machine()
    main = run_world(robot, world, ticks, warmup)
    result: dict[str, Any] = {
        "robot": robot,
        "ticks": ticks,
        "world": world,
        "stand": main["stand"],
        "walk": main["walk"],
    }
    sc = main["_stand"]
    if world != "oracle" and oracle:
        extra = run_world(robot, "oracle", ticks, warmup)
        result["oracle"] = {"stand": extra["stand"], "walk": extra["walk"]}
        sc = extra["_stand"]
    meas = sc.plant.measure()
    platform = sc.controller.platform
    grf: dict[str, Any] = {}
    if isinstance(platform, PlatformController):
        grf = bench_grf(platform, meas, sc.reference(sc.plant.time, meas), max(ticks, 200))
    result["grf"] = grf
    result["machine"] = {**before, "load_average_after": machine()["load_average"]}
    return result


def _fmt(x: float | None) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.1f}"


def print_table(result: dict[str, Any]) -> None:
    """The measurements as rich tables."""
    from rich.console import Console
    from rich.table import Table

    m = result["machine"]
    console = Console(width=140)
    console.print(
        f"quadarm bench — {result['robot']}, {result['ticks']} ticks per scenario; "
        f"{m['processor']}, {m['cpu_count']} cores, load average {m['load_average']} → "
        f"{m['load_average_after']}; plant: MuJoCo noslip "
        f"{result['stand']['noslip_iterations']} iterations (in bare mj_step too); "
        f"compiled Pinocchio stages (native/): {m['native_kernels']}; oracle reading "
        f"{'compiled' if m['compiled_oracle_reading'] else 'in Python'}"
    )
    cols = [
        (f"{result['world']} stand", result["stand"]),
        (f"{result['world']} walk", result["walk"]),
    ]
    if "oracle" in result:
        cols += [
            ("oracle stand", result["oracle"]["stand"]),
            ("oracle walk", result["oracle"]["walk"]),
        ]
    table = Table(title="closed-loop tick [µs] (medians; p99 in brackets)")
    table.add_column("stage")
    for label, _ in cols:
        table.add_column(label, justify="right")
    rs = [r for _, r in cols]
    for k in STAGES:
        table.add_row(k, *(f"{_fmt(r['stages'][k])} ({_fmt(r['stages_p99'][k])})" for r in rs))
    for k in PLATFORM_PARTS:  # the parts of the path the ticks took
        if any(r["platform_parts"][k] > 0 for r in rs):
            table.add_row(f"  platform: {k}", *(_fmt(r["platform_parts"][k]) for r in rs))
    rows = (
        ("tick", "tick_median_us", "tick_p99_us"),
        ("bare mj_step", "mj_step_median_us", "mj_step_p99_us"),
    )
    for label, med, p99 in rows:
        table.add_row(f"[b]{label}[/b]", *(f"{_fmt(r[med])} ({_fmt(r[p99])})" for r in rs))
    table.add_row(
        "tick timed by stage (their sum)", *(_fmt(r["stages_tick_median_us"]) for r in rs)
    )
    table.add_row(
        "bare mj_step, right after each tick",
        *(_fmt(r["mj_step_interleaved_median_us"]) for r in rs),
    )
    table.add_row("[b]tick / mj_step[/b]", *(f"{r['ratio']:.1f}×" for r in rs))
    table.add_row("[b]real-time factor[/b]", *(f"{r['realtime_factor']:.2f}×" for r in rs))
    if any(r.get("numba_allocations_per_tick") is not None for r in rs):
        table.add_row(
            "Numba heap allocations per tick",
            *(_fmt(r.get("numba_allocations_per_tick")) for r in rs),
        )
    console.print(table)
    console.print(
        "  tick: timed whole, nothing timed inside it (the stages: on other ticks, their clock "
        "reads and the platform's timing wrapper added)"
    )
    if any(r.get("fused_sensing") for r in rs):
        console.print(
            "  sensing: where the base-state estimator is on, the sensors' reading and its tick "
            "run in one compiled call, timed as sensing (base_estimator then 0)"
        )
    if any(r.get("fused_record") for r in rs):
        console.print(
            "  recorder: the plant's ground truth, the stability margin and the log row in one "
            "compiled call (ground_truth and stability_margin then 0)"
        )
    grf = result["grf"]
    if grf:
        t = Table(
            title=f"GRF step, standing ({grf['n_contacts']} feet, {grf['n_constraint_rows']} "
            f"rows; {grf['calls']} calls on one problem) [µs]"
        )
        t.add_column("what")
        t.add_column("median", justify="right")
        t.add_row("GRF step (PD law + problem + solve + torques)", _fmt(grf["step_median_us"]))
        t.add_row("GrfWorkspace.solve (solve_grf's result)", _fmt(grf["solve_grf_us"]))
        t.add_row("bare daqp.solve", _fmt(grf["daqp_call_us"]))
        t.add_row("wrapper overhead (solve − daqp.solve)", _fmt(grf["wrapper_overhead_us"]))
        t.add_row("DAQP's C solver called from compiled code", _fmt(grf["daqp_direct_call_us"]))
        t.add_row(
            "reference GRF step (build_grf_qp, solve_grf)", _fmt(grf["reference_step_median_us"])
        )
        t.add_row("reference solve_grf", _fmt(grf["reference_solve_grf_us"]))
        t.add_row("quadprog.solve_qp, same QP", _fmt(grf["quadprog_us"]) + (
            f"  ({grf['quadprog_note']})" if grf["quadprog_note"] else ""))  # fmt: skip
        console.print(t)
