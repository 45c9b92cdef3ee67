"""The experiment loop's tick in one compiled call, bar the physics: standing and walking.

A run whose pieces are the common ones (in the realistic world the base-state estimator on
real sensors, in the oracle world the plant's compiled reading; the platform controller's
fused tick; the TDE arm controller, or none on a base alone; the actuators' compiled update:
hydraulic loops, gear motors or both; a :class:`~quadarm.experiments.common.
StandingReference` or experiment D's :class:`~quadarm.experiments.walk.WalkReference` on the
compiled crawl planner; the online
payload estimator or none; the stance stability margin or none) makes the same compiled calls
every tick, and the Python between them (building their arguments, making their results into
the tick's objects: ``Measurement``, ``Reference``, the GRF solution, ``ControlOutput``; the
sensors' counters, the planner's clock, the payload's bookkeeping) costs about as much as the
calls themselves (docs/benchmarks.md, "Stage by stage"). :func:`compiled_tick` makes those
calls, in the loop's order and on the same arrays, inside one compiled function:

1. the sensors' reading and the estimator's tick (:func:`~quadarm.sim.sensing.
   _read_and_estimate`), their noise, IMU and delay-line counters advanced in the int state;
2. the reference: standing, the arm's (:func:`~quadarm.planning.arm_trajectories.
   _hold_and_sines`); walking, the measured feet (:func:`~quadarm.control.leg_ik_kernel.
   feet_world_packed`), the crawl planner's tick (:func:`~quadarm.planning.crawl_kernel.tick`,
   its clock and lateness in the float state) and the arm's;
3. the payload estimate (:func:`~quadarm.estimation.online_payload._fused_update`, eq. 20)
   and the controller's model updated with it (the payload point's C entry point);
4. the model state and the platform controller's tick (:func:`~quadarm.control.
   platform_tick.tick_state`) on the estimate's views;
5. the TDE step (:func:`~quadarm.control.tde._tde_step`), the torques side by side, the
   actuators' update (:func:`~quadarm.sim.actuators._delayed_apply_packed`, or the gear
   motors' or a composite's), the torque
   ratios (:func:`~quadarm.experiments.loop.torque_ratios`) and the log row with the ground
   truth and the margin (:func:`~quadarm.experiments.loop._truth_row`);

then Python makes ``mj_step``. The objects of the call-by-call tick are made only where Python
reads them: when the compiled ticks stop (:meth:`CompiledTick.leave`) their last values are
put where the call-by-call tick keeps them (the sensors' counters and raw reading, the model
state, the platform's solution, the reference's arrays, the planner's clock, the payload
estimate, the loop's statistics, the log's row count), and the next call-by-call tick goes on
from them.

A tick is left to the call-by-call path, nothing done in the compiled call (:data:`BEFORE`),
where a noise or IMU block is used up (Python draws the next), during the arm's approach, and
on a run's first tick. Where the compiled call stops partway, Python finishes the tick from
its results, with the call-by-call path's own code: at a gait event (:data:`EVENT`: a
touchdown or the next phase, the planner's Python), where the platform's QP gives no solution
(:data:`PLATFORM`: the workspace's fallback), where the margin is the reference's to
compute (:data:`MARGIN`) and where the actuators' compiled update refuses the command
(:data:`APPLY`: ``Plant.apply``'s Python path). The log and every metric are the same to the
bit as the call-by-call tick's (tests/test_compiled_tick.py). :data:`ENABLED` False: the
call-by-call tick, the reference.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import mujoco
import numba as nb
import numpy as np

from quadarm.control import platform_tick, state
from quadarm.control.arm import NoArm
from quadarm.control.grf_constraints import FrictionPyramid
from quadarm.control.grf_fast import solution
from quadarm.control.grf_kernel import BUILD_OK
from quadarm.control.leg_ik_kernel import feet_world_packed
from quadarm.control.platform import PlatformController, PlatformOutput
from quadarm.control.tde import TimeDelayController, _tde_step
from quadarm.control.wholebody import WholeBodyController
from quadarm.errors import SolverError
from quadarm.estimation.online_payload import OnlinePayloadEstimator, _fused_update
from quadarm.experiments.loop import (
    TRUTH_ROW_REFERENCE,
    _commit,
    _truth_row,
    record_tick,
    torque_ratios,
)
from quadarm.interfaces import ControlOutput, Measurement, Reference
from quadarm.model import native
from quadarm.packs import Pack, b1, f1, f2, i1
from quadarm.planning import crawl_kernel
from quadarm.planning.arm_trajectories import _hold_and_sines
from quadarm.planning.crawl import _KINDS
from quadarm.sim import measure_kernel
from quadarm.sim.actuators import (
    CompositeActuator,
    HydraulicTorqueLoop,
    _composite_apply_packed,
    _delayed_apply_packed,
)
from quadarm.sim.electric import GearMotorActuator, _gear_motor_apply_packed
from quadarm.sim.plant import Plant
from quadarm.sim.sensing import EstimatedSensing, _read_and_estimate
from quadarm.sim.sensors import _EXTRA, RealSensors

if TYPE_CHECKING:
    from quadarm.experiments.loop import LoopStats, TickRecord
    from quadarm.interfaces import GroundTruth

#: runs take the compiled tick where it applies (:meth:`CompiledTick.build`); False: the
#: call-by-call tick everywhere, its reference
ENABLED = True

#: :func:`compiled_tick`'s results: the tick done (all but ``mj_step``) …
OK = 0
#: … nothing done: the call-by-call tick's to make (a block of noise used up, the approach) …
BEFORE = 1
#: … done up to the platform's call, whose QP gave no solution: Python finishes it …
PLATFORM = 2
#: … done but for the log row, which does not fill the log's columns (the loop's refusal) …
ROW = 3
#: … done up to the crawl planner's call, which ended in a gait event …
EVENT = 4
#: … done but for the log row, whose margin is the reference's to compute …
MARGIN = 5
#: … done up to the payload estimate, which the controller's model refuses (out of range) or
#: whose kernel failed: Python raises as the call-by-call tick does …
PAYLOAD = 6
#: … done up to the actuators' update, which their compiled update refused (Python's takes it)
APPLY = 7

# the int state and parameters (``iv``)
I_ACC, I_HEAD, I_FILLED, I_DEPTH, I_K, I_IMU, I_FILTERED = 0, 1, 2, 3, 4, 5, 6
I_STATE_CALL, I_STATE_KERNEL, I_CLOCK, I_CLOCK_ID = 7, 8, 9, 10
I_GRAVITY_CALL, I_GRAVITY_KERNEL, I_GRAVITY_ADDRS, I_FIXED, I_MEASURED = 11, 12, 13, 14, 15
I_ITERATIONS, I_INCLUDE_PD, I_TORQUE_ROWS, I_ARM_FILTERED, I_FILTER_TAU = 16, 17, 18, 19, 20
I_PD_ONLY, I_HAS_LIMIT, I_TRUNK, I_N_LEGS, I_FILL, I_CONE = 21, 22, 23, 24, 25, 26
I_CODE, I_DAQP, I_SOL_STATUS, I_WIDTH, I_RAN, I_WRITTEN, I_SOLVED = 27, 28, 29, 30, 31, 32, 33
I_WALK, I_KIND, I_LEG, I_FOLLOW, I_POW, I_USE_RATES, I_USE_FF, I_EVENT = (
    34, 35, 36, 37, 38, 39, 40, 41,
)  # fmt: skip
I_PAYLOAD, I_PAY_CALL, I_PAY_KERNEL, I_PAY_ADDRS, I_ARM_START, I_HOLD = 42, 43, 44, 45, 46, 47
I_POINT_CALL, I_POINT, I_POINT_ADDRS, I_PAY_OK, I_MARGIN, I_PAY_FAILED = 48, 49, 50, 51, 52, 53
I_ORACLE, I_NOISE, I_QUAT_ADR, I_GYRO_ADR, I_QUAT_FN, I_QUAT2MAT_FN = 54, 55, 56, 57, 58, 59
#: the log's rows: those the compiled ticks wrote, as a total with the recorder's (``I_FILL``),
#: and the recorder's rows in its file when the kernel last looked (``I_FLUSHED``): the row a
#: tick writes is the buffer's ``I_FILL − I_FLUSHED``. One running count, so that an
#: exception between the buffer's write to the file and Python's note of it (a signal) can
#: neither write a chunk twice nor lose it (:meth:`CompiledTick.leave` reads the recorder's own
#: count of the rows in its file)
I_FLUSHED = 60
#: the actuators' compiled update: :data:`APPLY_HYDRAULIC`, :data:`APPLY_GEAR` or
#: :data:`APPLY_COMPOSITE`
I_APPLY = 61
I_TDE = 62  # the arm's TDE step (0: a base alone, control/arm.py NoArm: no arm torques)
I_LEG_ROWS, I_LEG_COLS = 63, 64  # WalkReference.leg_shape: the legs' joint angles as FK reads them
N_I = 65
APPLY_HYDRAULIC, APPLY_GEAR, APPLY_COMPOSITE = 0, 1, 2
# the float state and parameters (``fv``)
F_ENC_STD, F_STEP, F_INV_DT, F_DT, F_DAMPING, F_MASS = 0, 1, 2, 3, 4, 5
F_ARM_INV_DT, F_ARM_INV_DT2, F_T_START, F_PAYLOAD, F_PAYLOAD_EST = 6, 7, 8, 9, 10
F_TOP, F_TOP_LEGS, F_KP, F_KD, F_T = 11, 12, 13, 14, 15
F_RESIDUAL, F_SOLVE_S, F_SOL_RESIDUAL, F_SOL_SOLVE_S = 16, 17, 18, 19
F_T0, F_DURATION, F_LATE, F_WALK_T, F_H, F_G0, F_G1, F_COM_HEIGHT = 20, 21, 22, 23, 24, 25, 26, 27
F_FILTER_S, F_PLAN_DT, F_CLEARANCE, F_THRESHOLD, F_BLOCKED, F_MAX_LATE = 28, 29, 30, 31, 32, 33
F_GROUND_Z, F_YAW0, F_YAW_RATE = 34, 35, 36
F_SIGMA, F_DAMP_MAX, F_GRAVITY, F_BIAS, F_MAX_PAYLOAD, F_BASE_MASS = 37, 38, 39, 40, 41, 42
F_PAY_MASS, F_PAY_RAW, F_PAY_SIGMA, F_MODEL_PAYLOAD = 43, 44, 45, 46
F_RATE_STD, F_GYRO_STD, F_ORIENTATION_STD = 47, 48, 49
N_F = 50

#: :func:`compiled_tick`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`;
#: :meth:`CompiledTick.enter` names each slot)
TICK_PACK = (
    "i1 f2 f2 f2 f1 i1 b1 b1 f1 i1 "  # 0–9: sensing and the estimate
    "i1 i1 f1 f1 f2 f2 f2 f2 f1 f1 i1 f1 f2 f1 i1 "  # 10–24: the platform's tick
    "i1 f1 f2 f1 f1 f1 f1 "  # 25–31: the arm's reference and step
    "i1 f1 f1 f2 i1 f1 f1 f1 i1 "  # 32–40: the actuators, the ratios, the row
    "f1 f1 f1 f1 f1 "  # 41–45: the last solution's record; DAQP's x and λ
    "i1 f2 i1 f2 f2 i1 f1 "  # 46–52: walking (feet, planner, rates), the payload's
    "i1 i1"  # 53–54: a composite actuator's parts' packs (hydraulic, gear motors)
)


@nb.njit(cache=True)
def compiled_tick(P, iv, fv, t):  # type: ignore[no-untyped-def]
    """One tick at time ``t`` but its ``mj_step`` (module docstring), on the pack ``P``
    (:data:`TICK_PACK`), the int state ``iv`` and the float state ``fv``: :data:`OK`,
    :data:`BEFORE`, :data:`PLATFORM`, :data:`ROW`, :data:`EVENT`, :data:`MARGIN` or
    :data:`PAYLOAD` or :data:`APPLY`."""
    blk_enc, blk_tau, imu_err = f2(P, 1), f2(P, 2), f2(P, 3)
    k, i_imu = iv[I_K], iv[I_IMU]
    reading, stance, contact = f1(P, 4), b1(P, 6), b1(P, 7)
    oracle = iv[I_ORACLE] != 0
    if oracle:  # the plant's measurement: Plant._measure_compiled (its noise's block ``blk_enc``)
        noise = iv[I_NOISE] != 0
        if (noise and k >= blk_enc.shape[0]) or t < fv[F_T_START]:
            return BEFORE
        if noise:
            iv[I_K] = k + 1
        measure_kernel.oracle_reading_packed(
            i1(P, 0), iv[I_QUAT_ADR], iv[I_GYRO_ADR], noise, blk_enc[k if noise else 0],
            fv[F_ENC_STD], fv[F_RATE_STD], fv[F_GYRO_STD], fv[F_ORIENTATION_STD],
            iv[I_QUAT_FN], iv[I_QUAT2MAT_FN], reading,
        )  # fmt: skip
        n = (reading.shape[0] - measure_kernel.EXTRA) // 3
        e = 3 * n  # the Measurement's base fields, as Plant._measure_compiled views them
        p_est = reading[e + measure_kernel.P : e + measure_kernel.P + 3]
        quat = reading[e + measure_kernel.QUAT : e + measure_kernel.QUAT + 4]
        R_est = reading[e + measure_kernel.R : e + measure_kernel.R + 9].reshape((3, 3))
        v_est = reading[e + measure_kernel.V : e + measure_kernel.V + 3]
        w_est = reading[e + measure_kernel.GYRO : e + measure_kernel.GYRO + 3]
    else:
        if k >= blk_enc.shape[0] or i_imu >= imu_err.shape[0] or t < fv[F_T_START]:
            return BEFORE
        # 1. the reading and the estimator: EstimatedSensing.measure (RealSensors'
        # compiled_prelude: _noise_rows, ImuModel.next_error, _advance) and its call
        iv[I_K] = k + 1
        iv[I_IMU] = i_imu + 1
        depth = iv[I_DEPTH]
        h = (iv[I_HEAD] + 1) % depth
        filled = min(iv[I_FILLED] + 1, depth)
        iv[I_HEAD] = h
        iv[I_FILLED] = filled
        o = (h - filled + 1) % depth
        _read_and_estimate(
            i1(P, 0), iv[I_ACC], t, blk_enc[k], fv[F_ENC_STD], fv[F_STEP], fv[F_INV_DT],
            iv[I_FILTERED] != 0, blk_tau[k], h, o, imu_err[i_imu], reading, i1(P, 5),
            fv[F_DT], stance, contact,
        )  # fmt: skip
        n = (reading.shape[0] - _EXTRA) // 3
        # the Measurement's estimate (FastTick.estimate's copy: read here before it changes)
        est = f1(P, 8)
        p_est, quat, R_est = est[0:3], est[3:7], est[7:16].reshape((3, 3))
        v_est, w_est = est[16:19], est[19:22]
    fv[F_T] = t
    iv[I_RAN] = 1
    q, qd, tau_meas = reading[:n], reading[n : 2 * n], reading[2 * n : 3 * n]
    nl = iv[I_N_LEGS]
    feet_ref, R_des, w_des = f2(P, 15), f2(P, 14), f1(P, 19)
    feet_vel, feet_acc = f2(P, 49), f2(P, 50)
    # 2. the reference
    if iv[I_WALK] != 0:  # WalkReference: the measured feet, then CrawlPlanner.reference
        feet_meas = f2(P, 47)
        leg_q = q[:nl].reshape((iv[I_LEG_ROWS], iv[I_LEG_COLS]))  # WalkReference's reshape
        feet_world_packed(i1(P, 46), leg_q, R_est, p_est, feet_meas)
        kind = iv[I_KIND]
        if kind != crawl_kernel.STAND:
            fv[F_WALK_T] += fv[F_PLAN_DT]
        heading = fv[F_YAW0] + fv[F_YAW_RATE] * fv[F_WALK_T]  # CrawlPlanner._heading
        yaw_rate = fv[F_YAW_RATE] if kind != crawl_kernel.STAND else 0.0
        event, late = crawl_kernel.tick(
            i1(P, 48), kind, t - fv[F_T0], fv[F_DURATION], iv[I_LEG], fv[F_LATE],
            iv[I_FOLLOW] != 0, fv[F_H], fv[F_G0], fv[F_G1], fv[F_COM_HEIGHT], fv[F_FILTER_S],
            fv[F_PLAN_DT], fv[F_CLEARANCE], feet_meas, fv[F_THRESHOLD], fv[F_BLOCKED],
            fv[F_MAX_LATE], fv[F_GROUND_Z], iv[I_POW], heading, yaw_rate, feet_ref, feet_vel,
            feet_acc, R_des, w_des,
        )  # fmt: skip
        fv[F_LATE] = late
        if event != crawl_kernel.NONE:
            iv[I_EVENT] = event
            return EVENT
    arm_q, arm_qd, arm_qdd = f1(P, 28), f1(P, 29), f1(P, 30)
    _hold_and_sines(t, f1(P, 26), f2(P, 27), arm_q, arm_qd, arm_qdd)
    # 3. the payload estimate (OnlinePayloadEstimator.update; WholeBodyController.
    # update_payload and RobotModel.set_payload)
    mass = fv[F_MASS]
    if iv[I_PAYLOAD] != 0:
        a0 = iv[I_ARM_START]
        sigma_min, raw, filtered, ok = _fused_update(
            iv[I_PAY_CALL], iv[I_PAY_KERNEL], iv[I_PAY_ADDRS], i1(P, 51), q, a0, p_est, quat,
            qd, R_est, v_est, w_est, tau_meas[a0:], fv[F_SIGMA], fv[F_DAMP_MAX],
            fv[F_GRAVITY], iv[I_HOLD] != 0,
        )  # fmt: skip
        fv[F_PAY_SIGMA], fv[F_PAY_RAW], fv[F_PAY_MASS] = sigma_min, raw, filtered
        if not ok:
            iv[I_PAY_FAILED] = 1
            return PAYLOAD
        estimate = filtered - fv[F_BIAS]  # the tare's bias, its window over
        m = estimate  # Python's min(max(m, 0.0), max_payload)
        if 0.0 > m:
            m = 0.0
        if fv[F_MAX_PAYLOAD] < m:
            m = fv[F_MAX_PAYLOAD]
        fv[F_PAYLOAD_EST] = estimate
        if not 0.0 <= m <= fv[F_MAX_PAYLOAD]:  # NaN: set_payload's refusal
            return PAYLOAD
        f1(P, 52)[0] = m
        if native.call_kernel(iv[I_POINT_CALL], iv[I_POINT], iv[I_POINT_ADDRS]) != 0:  # type: ignore[call-arg]
            iv[I_PAY_FAILED] = 2
            return PAYLOAD
        iv[I_PAY_OK] = 1
        fv[F_MODEL_PAYLOAD] = m
        mass = fv[F_BASE_MASS] + m  # RobotModel.total_mass
        fv[F_MASS] = mass
    # 4. the model state and the platform's tick: PlatformController._fused's one call
    wrench_error, forces, tau_legs = f1(P, 21), f2(P, 22), f1(P, 23)
    forces[:] = 0.0
    use_rates, use_ff = iv[I_USE_RATES] != 0, iv[I_USE_FF] != 0
    no_feet = f2(P, 17)
    rates = feet_vel if use_rates else no_feet
    feedforward = feet_acc if use_ff else no_feet
    code, status, residual, solve_s = platform_tick.tick_state(
        iv[I_STATE_CALL], iv[I_STATE_KERNEL], i1(P, 9), q, p_est, quat, qd, R_est, v_est,
        w_est, mass, iv[I_CLOCK], iv[I_CLOCK_ID], i1(P, 24), iv[I_GRAVITY_CALL],
        iv[I_GRAVITY_KERNEL], iv[I_GRAVITY_ADDRS], i1(P, 10), i1(P, 11), R_est, f1(P, 12),
        iv[I_FIXED] != 0, f1(P, 13), R_des, feet_ref, stance, iv[I_MEASURED] != 0,
        fv[F_DAMPING], iv[I_ITERATIONS], f2(P, 16), q[:nl], qd[:nl],
        rates, use_rates, feedforward, use_ff,
        iv[I_INCLUDE_PD] != 0, iv[I_TORQUE_ROWS] != 0, f1(P, 18), w_des, mass, i1(P, 20),
        wrench_error, forces, tau_legs,
    )  # fmt: skip
    iv[I_CODE] = code
    iv[I_DAQP] = status
    fv[F_RESIDUAL] = residual
    fv[F_SOLVE_S] = solve_s
    if code != BUILD_OK or residual == -1.0:
        return PLATFORM
    # the solution's record, what its GrfSolution holds (the next call-by-call tick's
    # previous solution; DAQP's buffers are the next solve's)
    f1(P, 41)[:] = f1(P, 44)
    f1(P, 42)[:] = f1(P, 45)
    f1(P, 43)[:] = wrench_error
    iv[I_SOL_STATUS] = status
    iv[I_SOLVED] = 1
    fv[F_SOL_RESIDUAL] = residual
    fv[F_SOL_SOLVE_S] = solve_s
    # 5. the arm (WholeBodyController.finish), the output, the actuators, the ratios, the row
    tau_arm = f1(P, 31)
    if iv[I_TDE] != 0:
        _tde_step(
            i1(P, 25), q[nl:], fv[F_ARM_INV_DT], fv[F_ARM_INV_DT2], iv[I_ARM_FILTERED] != 0,
            tau_meas[nl:], iv[I_FILTER_TAU] != 0, arm_q, arm_qd, qd[nl:], arm_qdd, fv[F_KP],
            fv[F_KD], iv[I_PD_ONLY] != 0, iv[I_HAS_LIMIT] != 0, tau_arm,
        )  # fmt: skip
    tau = f1(P, 33)
    tau[:nl] = tau_legs
    tau[nl:] = tau_arm
    apply = iv[I_APPLY]  # Plant.apply's compiled update, the actuator's own
    if apply == APPLY_HYDRAULIC:
        done = _delayed_apply_packed(i1(P, 32), tau)
    elif apply == APPLY_GEAR:
        done = _gear_motor_apply_packed(i1(P, 32), tau)
    else:
        done = _composite_apply_packed(i1(P, 32), i1(P, 53), i1(P, 54), tau)
    if not done:
        return APPLY
    top, top_legs = torque_ratios(tau, f1(P, 34), nl)
    if top > fv[F_TOP]:  # Python's max(current, top)
        fv[F_TOP] = top
    if top_legs > fv[F_TOP_LEGS]:
        fv[F_TOP_LEGS] = top_legs
    fill = iv[I_FILL] - iv[I_FLUSHED]
    written, _ = _truth_row(
        f2(P, 35)[fill], i1(P, 36), iv[I_TRUNK], f1(P, 37), t, f1(P, 13), f1(P, 39), q, qd,
        arm_q, tau, tau_meas, forces, stance, True, False, solve_s, f1(P, 38)[iv[I_CONE]],
        fv[F_PAYLOAD], fv[F_PAYLOAD_EST], iv[I_MARGIN] != 0, i1(P, 40), not oracle, p_est,
        v_est, R_est, contact,
    )  # fmt: skip
    if written == TRUTH_ROW_REFERENCE:
        return MARGIN
    if written != iv[I_WIDTH]:
        iv[I_WRITTEN] = written
        return ROW
    iv[I_FILL] += 1
    return OK


_SIGNATURE = (
    nb.types.Array(nb.types.int64, 1, "C"), nb.types.Array(nb.types.int64, 1, "C"),
    nb.types.Array(nb.types.float64, 1, "C"), nb.types.float64,
)  # fmt: skip

#: a :meth:`CompiledTick.run` that did nothing: the call-by-call tick's to make
NOT_RUN: Any = object()


class CompiledTick:
    """The experiment loop's tick as :func:`compiled_tick` and ``mj_step``, for one run
    (:meth:`build`); the loop calls :meth:`run` each tick, and :meth:`leave` after a plant
    event and at its end."""

    def __init__(
        self,
        plant: Plant,
        controller: WholeBodyController,
        reference: Any,
        sensing: EstimatedSensing | None,
        tail: TickRecord,
        stats: LoopStats,
        walk: bool,
    ) -> None:
        self.plant = plant
        self.controller = controller
        self.reference = reference
        self.sensing = sensing  # None: the oracle world, the plant's measurement
        self._last_reading: np.ndarray | None = None  # the oracle's, when the ticks stopped
        self.tail = tail
        self.stats = stats
        self.walk = walk
        self.platform: PlatformController = controller.platform  # type: ignore[assignment]
        #: the TDE arm controller (None: a base alone, NoArm)
        self.arm: TimeDelayController | None = (
            controller.arm if type(controller.arm) is TimeDelayController else None
        )
        self.estimator: OnlinePayloadEstimator | None = controller.payload_estimator  # type: ignore[assignment]
        self.planner: Any = reference.planner if walk else None
        self._rec = tail.rec
        self._model, self._data = plant.model, plant.data
        self._I = np.zeros(N_I, dtype=np.int64)
        self._F = np.zeros(N_F)
        self._pack: Pack | None = None
        self._slots = np.zeros(0, dtype=np.int64)
        self._in = False  # whether the compiled state is the current one
        self._plan: Any = None  # the platform's plan of the stance set
        self._keep: np.ndarray | None = None  # the payload point's address array, kept alive
        self._chunk = self._rec.chunk
        #: the stance flags of the last tick made here (the loop's next sensing reads them)
        self.stance: np.ndarray | None = None
        #: ticks made by the compiled call (for the tests and the bench)
        self.compiled_ticks = 0

    @classmethod
    def build(
        cls,
        plant: Plant,
        controller: WholeBodyController,
        reference: Any,
        sensing: EstimatedSensing | None,
        tail: TickRecord,
        stats: LoopStats,
    ) -> CompiledTick | None:
        """The compiled tick of this run, or None where its pieces are not the ones it makes
        (the module docstring's list; then every tick is call by call)."""
        from quadarm.experiments.common import StandingReference
        from quadarm.experiments.loop import stance_stability_margin
        from quadarm.experiments.walk import WalkReference

        if not ENABLED:
            return None
        if sensing is None:  # the oracle world: Plant._measure_compiled's reading
            if not plant.compiled_measure or plant._sensor_faults is not None:
                return None
        elif sensing._kernel is None or not isinstance(sensing.sensors, RealSensors):
            return None
        walk = type(reference) is WalkReference
        if walk:
            planner = reference.planner
            if (
                not planner.compiled or reference.ik.chain is None
                or len(reference.leg_shape) != 2
                or reference.leg_shape[0] != len(planner.stance)
                or reference.n_leg_joints != controller.robot.n_legs
                or planner.stance.dtype != np.bool_
            ):  # fmt: skip
                return None
            if tail.stability_margin not in (None, stance_stability_margin):
                return None
        elif type(reference) is StandingReference:
            ref = reference.ref
            if (
                ref.hand_contact or ref.feet_W is None or ref.feet_vel_W is not None
                or ref.feet_acc_W is not None or ref.stance.dtype != np.bool_
                or tail.stability_margin is not None
            ):  # fmt: skip
                return None
        else:
            return None
        platform, arm, robot = controller.platform, controller.arm, controller.robot
        if type(platform) is not PlatformController or type(arm) not in (
            TimeDelayController,
            NoArm,
        ):
            return None
        cfg = platform.config
        if not (
            platform._tick is not None and platform.fused_tick and cfg.leg_gravity
            and platform.fast_grf and platform.slip is None and platform.fused_joint_pd
            and platform.grf.direct_daqp and platform.one_call and platform_tick.CLOCK
        ):  # fmt: skip
            return None
        estimator = controller.payload_estimator
        if estimator is not None and (
            type(estimator) is not OnlinePayloadEstimator or not estimator.fused
            or robot.payload_point is None or not native.PAYLOAD_POINT_CALL
        ):  # fmt: skip
            return None
        if not controller.state_in_platform:
            return None
        buffers = controller.model_state
        if not state.FUSED or buffers.kernel is None or robot.state_kernel is not buffers.kernel:
            return None
        n, nl = plant.n, robot.n_legs
        if controller.arm_sl != slice(nl, n) or robot.leg_slice != slice(0, nl):
            return None
        if _apply_kind(plant) is None:
            return None
        if (
            not plant.compiled_apply or plant._commands is not None
            or plant._pushes is not None or plant._drop_t is not None or not tail.fused
        ):  # fmt: skip
            return None
        # compiled (or loaded from Numba's cache, under a second) here, not in the first tick
        compiled_tick.compile(_SIGNATURE)
        return cls(plant, controller, reference, sensing, tail, stats, walk)

    # ------------------------------------------------------------------ the ticks
    def run(self, t: float, fall_check: bool) -> Any:
        """The tick at ``t`` (``plant.time``), ``mj_step`` included: its ground truth where
        ``fall_check`` (the loop's fall test reads it), else None; :data:`NOT_RUN` where it is
        the call-by-call tick's to make."""
        if not self._in and not self.enter():
            return NOT_RUN
        try:
            code = compiled_tick(self._slots, self._I, self._F, t)
        except ValueError as exc:  # the EKF's Cholesky factorisation's refusal
            self.leave()
            raise SolverError(f"FastTick: {exc}") from exc
        if code != OK:
            return self._stopped(code, t, fall_check)
        iv = self._I
        rec = self._rec
        if iv[I_FILL] - iv[I_FLUSHED] == self._chunk:  # the log's buffer full: written
            rec.filled = self._chunk
            iv[I_FLUSHED] = rec.rows
        self.compiled_ticks += 1
        gt = self.plant.ground_truth(contacts=True) if fall_check else None
        mujoco.mj_step(self._model, self._data)
        return gt

    def _stopped(self, code: int, t: float, fall_check: bool) -> Any:
        """The tick whose compiled call returned ``code`` (not :data:`OK`), finished in
        Python where the call made part of it."""
        self.leave()
        if code == BEFORE:
            return NOT_RUN
        if code == ROW:
            _commit(self._rec, int(self._I[I_WRITTEN]))  # refuses the row
        meas = self._measurement(t)
        if code == PAYLOAD:  # the call-by-call tick's refusal, from the same values
            failed = int(self._I[I_PAY_FAILED])
            if failed == 1:
                raise SolverError("the payload estimator's Pinocchio kernel failed")
            if failed == 0:
                self.controller.update_payload(float(self._F[F_PAYLOAD_EST]))  # raises
            raise SolverError("the payload point's kernel failed")
        if code == EVENT:  # the planner's Python, then the rest call by call
            ref = self._event_reference(t)
            control = self.controller.compute(meas, ref)
            return self._rest(t, meas, ref, control, fall_check, record=True)
        ref = self._reference_object()
        if code == PLATFORM:
            control = self._finish_platform(meas, ref)
            return self._rest(t, meas, ref, control, fall_check, record=True)
        control = self._control_object()
        if code == APPLY:  # the output made: Plant.apply's Python path, then the tail
            return self._rest(t, meas, ref, control, fall_check, record=True)
        # MARGIN: everything but the row done; the tail's reference path
        return self._rest(t, meas, ref, control, fall_check, record=False)

    def _rest(
        self,
        t: float,
        meas: Measurement,
        ref: Reference,
        control: ControlOutput,
        fall_check: bool,
        record: bool,
    ) -> GroundTruth | None:
        """The experiment loop's tick (run_closed_loop) after the controller's output; with
        ``record`` False the output was applied already and only the log's row is left."""
        plant, stats, ctrl, tail = self.plant, self.stats, self.controller, self.tail
        if record:
            plant.apply(control.tau)
            top, top_legs = torque_ratios(control.tau, plant.effort, ctrl.robot.n_legs)
            stats.max_torque_ratio = max(stats.max_torque_ratio, top)
            stats.max_torque_ratio_legs = max(stats.max_torque_ratio_legs, top_legs)
            stats.qp_failures += int(control.qp_fallback)
            gt = tail(t, meas, ref, control, ctrl.payload_estimate_kg, fall_check)
        else:  # TickRecord's reference path (the margin's)
            gt = plant.ground_truth(contacts=fall_check)
            fn = tail.stability_margin
            margin = np.nan if fn is None else fn(ref, gt)
            record_tick(
                tail.rec, t, meas, ref, control, gt, margin, ctrl.payload_estimate_kg, plant,
                self.sensing,
            )  # fmt: skip
        self.stance = ref.stance
        plant.step()
        return gt

    def _measurement(self, t: float) -> Measurement:
        """The tick's :class:`Measurement`, as ``EstimatedSensing.measure`` (or, in the oracle
        world, ``Plant.measure``) returns it."""
        sensing, n = self.sensing, self.plant.n
        if sensing is None:
            out = self._last_reading
            assert out is not None
            e, k = 3 * n, measure_kernel
            return Measurement(
                t, out[:n], out[n : 2 * n], out[2 * n : e], out[e + k.P : e + k.P + 3],
                out[e + k.QUAT : e + k.QUAT + 4], out[e + k.R : e + k.R + 9].reshape(3, 3),
                out[e + k.V : e + k.V + 3], out[e + k.GYRO : e + k.GYRO + 3],
            )  # fmt: skip
        assert sensing._pending is not None and sensing._kernel is not None
        out = sensing._pending[0]
        return sensing._kernel.estimate(t, out[:n], out[n : 2 * n], out[2 * n : 3 * n])

    def _event_reference(self, t: float) -> Reference:
        """The planner's reference of a tick whose compiled call ended in a gait event
        (:meth:`CrawlPlanner.after_tick`, from the call's outputs)."""
        P = self._pack
        assert P is not None
        feet_ref, vel, acc, R, w = (P.arrays[i].copy() for i in (15, 49, 50, 14, 19))
        ref = self.reference
        return cast(
            Reference,
            self.planner.after_tick(
                int(self._I[I_EVENT]), t, P.arrays[47].copy(), ref.dt, feet_ref, vel, acc, R, w
            ),
        )

    def _reference_object(self) -> Reference:
        """The tick's :class:`Reference` (the reference's own, standing; the planner's, as its
        ``_reference`` makes it, walking)."""
        if not self.walk:
            return cast(Reference, self.reference.ref)
        P = self._pack
        assert P is not None
        pl = self.planner
        a = P.arrays
        return Reference(
            pl.com.copy(), pl.com_vel.copy(), a[14].copy(), a[19].copy(), a[28].copy(),
            a[29].copy(), a[30].copy(), pl.stance.copy(), a[15].copy(), a[49].copy(),
            a[50].copy(),
        )  # fmt: skip

    def _control_object(self) -> ControlOutput:
        """The tick's :class:`ControlOutput` from the compiled call's buffers."""
        P = self._pack
        assert P is not None
        a, fv = P.arrays, self._F
        cone = float(a[38][self._I[I_CONE]])
        s = self.controller.model_state.state
        assert s is not None
        return ControlOutput(
            a[33].copy(), a[22].copy(), True, False, float(fv[F_SOL_SOLVE_S]), cone,
            s.com_W.copy(),
        )  # fmt: skip

    def _finish_platform(self, meas: Measurement, ref: Reference) -> ControlOutput:
        """The tick whose platform call found no solution, finished as the call-by-call tick
        goes on after :meth:`PlatformController._fused`'s call (its fallback)."""
        iv, fv = self._I, self._F
        code = int(iv[I_CODE])
        if code == platform_tick.STATE_FAILED:
            raise SolverError("the model state's Pinocchio kernel failed")
        ctrl, platform = self.controller, self.platform
        s = ctrl.model_state.state
        assert s is not None
        plan = platform._plans[platform._stance_key]
        P = self._pack
        assert P is not None
        legs: PlatformOutput = platform._after_call(
            code, int(iv[I_DAQP]), float(fv[F_RESIDUAL]), float(fv[F_SOLVE_S]), code == BUILD_OK,
            s, ref, ref.stance, plan, P.arrays[12], platform._q_des, P.arrays[21].copy(),
            P.arrays[22].copy(), P.arrays[23].copy(),
        )  # fmt: skip
        return ctrl.finish(meas, ref, s, legs)

    # ------------------------------------------------------------------ state in and out
    def enter(self) -> bool:
        """Take the call-by-call tick's state into the compiled one; False (nothing taken)
        where the next tick is not yet one it makes (the run's first, a sensor fault)."""
        sensing, ctrl, platform, arm = self.sensing, self.controller, self.platform, self.arm
        s = ctrl.model_state.state
        planner = self.planner
        if self.walk:
            stance = planner.stance
            trajectory = planner.arm
        else:
            stance = self.reference.ref.stance
            trajectory = self.reference.arm
        key = stance.tobytes()
        cfg = platform.config
        plan = platform._plans.get(key) if cfg is platform._plan_config else None
        estimator = self.estimator
        if (
            s is None or (sensing is not None and not sensing.fused) or plan is None
            or plan.back is None
            or platform._stance is None or key != platform._stance_key or platform._hand
            or platform._state_pack is None or platform._state_src is not s
            or (not cfg.stance_ik_compensation and platform._com_B0 is None)
            or (arm is not None and (
                not arm.fused or not arm._started or arm._pack.arrays[13] is not arm.m_bar
            ))
            or ctrl._tau_arm_ff is not None
        ):  # fmt: skip
            return False
        if estimator is not None and estimator.tare is not None and not estimator._tared:
            return False  # the tare's window: its sums are Python's
        plant, rec = self.plant, self._rec
        assert platform._tick is not None
        buf = plan.buf
        call = buf.daqp_call
        assert call is not None
        com_B0 = None if cfg.stance_ik_compensation else platform._com_B0
        n_arm = trajectory.q_hold.shape[0]
        packs = plant.packs()
        shape = (platform.n_feet, 3)
        if self.walk:
            ref_com, ref_com_vel = planner.com, planner.com_vel
            walk_arrays = [
                self.reference.ik._feet_pack.slots,
                np.empty(shape),
                planner._pack.slots,
                np.empty(shape),
                np.empty(shape),
            ]
            feet_ref, R_des, w_des = np.empty(shape), np.empty((3, 3)), np.empty(3)
        else:
            ref = self.reference.ref
            ref_com, ref_com_vel = ref.com_W, ref.com_vel_W
            walk_arrays = [_NO_SLOTS, _NO_FEET, _NO_SLOTS, _NO_FEET, _NO_FEET]
            feet_ref, R_des, w_des = ref.feet_W, ref.R_base_W, ref.w_base_W
        mass_buffer = np.zeros(1)
        apply = _apply_packs(plant)
        if apply is None:  # the actuator's packs not made yet (before its first apply)
            return False
        if sensing is None:  # the plant's reading (its noise's block, or none)
            z = plant._z_block if plant._noise else plant._no_normals.reshape(1, -1)
            sensing_arrays = [
                packs.reading.slots, z, _NO_FEET, _NO_FEET,
                np.empty(3 * plant.n + measure_kernel.EXTRA), _NO_SLOTS, stance, _NO_CONTACT,
                _NO_EST,
            ]  # fmt: skip
        else:
            sensors, fast = sensing.sensors, sensing._kernel
            assert fast is not None
            sensing_arrays = [
                sensors.reading_pack(plant).slots, sensors._blk_enc, sensors._blk_tau,
                sensors.imu._err, np.empty(3 * sensors.n + _EXTRA), fast.slots(), stance,
                sensing.contact, fast.out,
            ]  # fmt: skip
        arrays = [
            *sensing_arrays, ctrl.model_state._pack.slots,
            plan.front.slots, platform._state_pack.slots,
            platform._com_B if com_B0 is None else com_B0, ref_com, R_des, feet_ref,
            platform._q_des, platform._no_feet, ref_com_vel, w_des, plan.back.slots,
            np.empty(6), np.zeros(shape), np.empty(platform.n_leg_joints), platform._ts,
            _NO_SLOTS if arm is None else arm._pack.slots, trajectory.q_hold,
            trajectory._term_rows, np.empty(n_arm), np.empty(n_arm), np.empty(n_arm),
            np.empty(n_arm),
            apply[1],
            np.empty(plant.n), plant.effort, rec.rows_buffer, packs.truth.slots,
            self.tail._scratch, buf.block_min, s.com_W, packs.state.slots,
            np.empty_like(call.x), np.empty_like(call.lam), np.empty(6), call.x, call.lam,
            *walk_arrays,
            _NO_SLOTS if estimator is None else estimator._pack.slots, mass_buffer,
            apply[2], apply[3],
        ]  # fmt: skip
        try:
            pack = Pack(arrays, TICK_PACK)
        except ValueError:  # an array of another layout (a reference given by a caller)
            return False
        gravity = platform._tick[0]
        iv, fv = self._I, self._F
        iv[:] = 0
        fv[:] = 0.0
        if sensing is None:
            iv[I_ORACLE], iv[I_NOISE], iv[I_K] = 1, plant._noise, plant._k_noise
            iv[I_QUAT_ADR] = plant._sens["imu_quat"][0]
            iv[I_GYRO_ADR] = plant._sens["imu_gyro"][0]
            iv[I_QUAT_FN] = measure_kernel.QUAT_INTEGRATE
            iv[I_QUAT2MAT_FN] = measure_kernel.QUAT2MAT
            fv[F_ENC_STD], fv[F_RATE_STD], fv[F_GYRO_STD], fv[F_ORIENTATION_STD] = plant._std
        else:
            sensors = sensing.sensors
            iv[I_ACC], iv[I_HEAD] = sensors._acc_adr, sensors._head
            iv[I_FILLED], iv[I_DEPTH] = sensors._filled, len(sensors._ring_q)
            iv[I_K], iv[I_IMU] = sensors._k, sensors.imu._i
            iv[I_FILTERED] = sensors._lp is not None
            fv[F_ENC_STD], fv[F_STEP] = sensors._enc_std, sensors._step
            fv[F_INV_DT], fv[F_DT] = 1.0 / sensors.dt, sensors.dt
        iv[I_STATE_CALL], iv[I_STATE_KERNEL] = native.STATE_CALL, ctrl.model_state.kernel.address
        iv[I_CLOCK], iv[I_CLOCK_ID] = platform_tick.CLOCK, platform_tick.CLOCK_ID
        iv[I_GRAVITY_CALL], iv[I_GRAVITY_KERNEL], iv[I_GRAVITY_ADDRS] = gravity
        iv[I_FIXED] = com_B0 is not None
        all_stance = plan.all_stance
        iv[I_MEASURED] = cfg.swing_in_measured_trunk and not all_stance
        iv[I_ITERATIONS] = platform.ik.iterations
        iv[I_INCLUDE_PD] = cfg.torque_limits_include_pd
        iv[I_TORQUE_ROWS] = buf.jac_src.size > 0
        if arm is not None:
            pd_only = arm.config.pd_only
            iv[I_TDE], iv[I_ARM_FILTERED] = 1, arm._filtered
            iv[I_FILTER_TAU] = not pd_only and arm._tau_filter is not None
            iv[I_PD_ONLY], iv[I_HAS_LIMIT] = pd_only, arm._limit is not None
            fv[F_ARM_INV_DT], fv[F_ARM_INV_DT2] = arm._inv_dt, arm._inv_dt2
            fv[F_KP], fv[F_KD] = arm._kp, arm._kd
        iv[I_TRUNK], iv[I_N_LEGS] = plant.trunk_id, ctrl.robot.n_legs
        iv[I_FILL], iv[I_FLUSHED], iv[I_WIDTH] = rec.rows + rec.filled, rec.rows, rec.width
        iv[I_CONE] = buf.block_names.index(FrictionPyramid.name)
        iv[I_MARGIN] = self.tail.stability_margin is not None
        iv[I_APPLY] = apply[0]
        fv[F_DAMPING], fv[F_MASS] = platform.ik.damping, ctrl.robot.total_mass
        fv[F_T_START] = -np.inf if trajectory.approach is None else trajectory.approach.t_end
        fv[F_PAYLOAD], fv[F_PAYLOAD_EST] = plant.payload_kg, ctrl.payload_estimate_kg
        fv[F_TOP] = self.stats.max_torque_ratio
        fv[F_TOP_LEGS] = self.stats.max_torque_ratio_legs
        if self.walk:
            c, ph = planner.config, planner._phase
            iv[I_WALK] = 1
            iv[I_LEG_ROWS], iv[I_LEG_COLS] = self.reference.leg_shape
            iv[I_KIND], iv[I_LEG], iv[I_FOLLOW] = _KINDS[ph.kind], ph.leg, c.follow_terrain
            iv[I_POW] = crawl_kernel.POW
            feet_vel_given = True  # the planner's reference carries the feet's rates
            iv[I_USE_RATES] = feet_vel_given and not all_stance
            iv[I_USE_FF] = cfg.swing_feedforward and not all_stance
            fv[F_T0], fv[F_DURATION], fv[F_LATE] = ph.t0, ph.duration, ph.late
            fv[F_WALK_T], fv[F_H] = planner._walk_t, planner.ground.h
            fv[F_G0], fv[F_G1] = planner.ground.gradient
            fv[F_COM_HEIGHT], fv[F_FILTER_S] = planner._com_height, c.terrain_filter_s
            fv[F_PLAN_DT], fv[F_CLEARANCE] = self.reference.dt, c.clearance_m
            fv[F_THRESHOLD], fv[F_BLOCKED] = c.touchdown_threshold_m, c.blocked_touchdown_m
            fv[F_MAX_LATE], fv[F_GROUND_Z] = c.max_late_s, planner.ground_z
            fv[F_YAW0], fv[F_YAW_RATE] = planner.yaw0, c.yaw_rate_rps
        if estimator is not None:
            ec = estimator.estimator.config
            iv[I_PAYLOAD] = 1
            iv[I_PAY_CALL], iv[I_PAY_KERNEL], iv[I_PAY_ADDRS] = estimator._call
            iv[I_ARM_START], iv[I_HOLD] = estimator.arm.start, ec.hold_when_singular
            point_addrs = native.addresses([("mass", mass_buffer, 1)])
            self._keep = point_addrs  # alive while its address is used
            iv[I_POINT_CALL] = native.PAYLOAD_POINT_CALL
            point = ctrl.robot.payload_point
            assert point is not None
            iv[I_POINT] = point.address
            iv[I_POINT_ADDRS] = point_addrs.ctypes.data
            fv[F_SIGMA], fv[F_DAMP_MAX], fv[F_GRAVITY] = (
                ec.sigma_threshold, ec.damping_max, ec.gravity,
            )  # fmt: skip
            fv[F_BIAS], fv[F_MAX_PAYLOAD] = estimator.bias_kg, ctrl.robot.max_payload_kg
            fv[F_BASE_MASS], fv[F_MODEL_PAYLOAD] = ctrl.robot.base_mass, ctrl.robot.payload_kg
        self._pack = pack
        self._slots = pack.slots
        self._plan = plan
        self._in = True
        return True

    def leave(self) -> None:
        """Put the compiled ticks' state where the call-by-call tick keeps it (a no-op where
        it is already there)."""
        if not self._in:
            return
        self._in = False
        iv, fv, P = self._I, self._F, self._pack
        assert P is not None
        if not iv[I_RAN]:
            return
        rec = self._rec  # first: the log's rows (the recorder's count of those in its file)
        rec.filled = int(iv[I_FILL]) - rec.rows
        sensing, ctrl, platform = self.sensing, self.controller, self.platform
        if sensing is None:
            if iv[I_NOISE]:
                self.plant._k_noise = int(iv[I_K])
            reading = self._last_reading = P.arrays[4].copy()
            e = 3 * self.plant.n + measure_kernel.R
            R = reading[e : e + 9].reshape(3, 3)
        else:
            sensors = sensing.sensors
            sensors._k, sensors.imu._i = int(iv[I_K]), int(iv[I_IMU])
            h, filled, depth = int(iv[I_HEAD]), int(iv[I_FILLED]), int(iv[I_DEPTH])
            sensors._head, sensors._filled = h, filled
            o = (h - filled + 1) % depth
            t = float(fv[F_T])
            t_imu = t if h == o else float(sensors._ring_imu[o, 0])
            sensing._pending = (P.arrays[4].copy(), t, t_imu)  # the raw reading, made when read
            R = P.arrays[8][7:16].reshape(3, 3).copy()
        s = ctrl.model_state.state
        assert s is not None
        s.R = R  # StateBuffers.pending's
        s.mass = float(fv[F_MASS])
        ctrl.state = s
        plan = self._plan
        grf, buf = platform.grf, plan.buf
        grf.last = buf
        grf._mass = float(s.mass)
        buf.finite = True
        if iv[I_SOLVED]:  # the last tick whose QP was solved: its solution, as _fused made it
            platform._previous = solution(
                buf, P.arrays[41].copy(), P.arrays[42].copy(), int(iv[I_SOL_STATUS]),
                float(fv[F_SOL_RESIDUAL]), P.arrays[43].copy(), 0.0, float(fv[F_SOL_SOLVE_S]),
            )  # fmt: skip
        stats = self.stats
        stats.max_torque_ratio = float(fv[F_TOP])
        stats.max_torque_ratio_legs = float(fv[F_TOP_LEGS])
        arm = tuple(P.arrays[i].copy() for i in (28, 29, 30))
        if self.walk:
            planner = self.planner
            planner._walk_t = float(fv[F_WALK_T])
            planner._phase.late = float(fv[F_LATE])
            planner._meas = P.arrays[47].copy()
            self.stance = planner.stance.copy()
        else:
            ref = self.reference.ref
            ref.arm_q, ref.arm_qd, ref.arm_qdd = arm
            self.stance = ref.stance
        estimator = self.estimator
        if estimator is not None and iv[I_PAY_OK]:
            estimator._last_fused = (float(fv[F_PAY_MASS]), float(fv[F_PAY_RAW]),
                                     float(fv[F_PAY_SIGMA]))  # fmt: skip
            ctrl.payload_estimate_kg = float(fv[F_PAYLOAD_EST])
            ctrl.robot.payload_kg = float(fv[F_MODEL_PAYLOAD])  # its model's inertia set
        iv[I_RAN] = 0
        iv[I_SOLVED] = 0
        iv[I_PAY_OK] = 0


def _apply_kind(plant: Plant) -> int | None:
    """Which compiled update the plant's actuator has (``Plant.apply``'s ``apply_into``), or
    None where it has none that applies."""
    a = plant.actuator
    if type(a) is HydraulicTorqueLoop and a.compiled_ready and not plant._apply_qd:
        return APPLY_HYDRAULIC
    if type(a) is GearMotorActuator and a.compiled_ready and plant._apply_qd:
        return APPLY_GEAR
    if type(a) is CompositeActuator and a._pair is not None and plant._apply_qd:
        return APPLY_COMPOSITE
    return None


def _apply_packs(plant: Plant) -> tuple[int, np.ndarray, np.ndarray, np.ndarray] | None:
    """The actuator's kind and the packs its ``apply_into`` made for the plant's arrays (the
    same update on the same arrays: a composite's pack holds its parts' own buffers), or None
    before its first compiled apply."""
    kind = _apply_kind(plant)
    a: Any = plant.actuator
    bound = a._bound
    d = plant.data
    if kind is None or bound is None or bound[0] is not d.ctrl:
        return None
    if kind == APPLY_HYDRAULIC:
        return kind, bound[3].slots, _NO_SLOTS, _NO_SLOTS
    if bound[3] is not d.qvel:
        return None
    if kind == APPLY_GEAR:
        return kind, bound[5].slots, _NO_SLOTS, _NO_SLOTS
    m, ph, pe = bound[5]
    return kind, m.slots, ph.slots, pe.slots


_NO_SLOTS = np.zeros(4, dtype=np.int64)  # a pack's slot not read (standing; no estimator)
_NO_FEET = np.zeros((1, 3))
_NO_CONTACT = np.zeros(0, dtype=bool)  # the oracle world's (not read)
_NO_EST = np.zeros(22)  # the oracle world's estimate buffer (not read)
