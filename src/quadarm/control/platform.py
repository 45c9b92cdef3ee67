"""The mobile platform controller of Section IV: CoM and trunk orientation PD on the centroidal
dynamics (eqs. 3–4), ground reaction forces from a QP (eqs. 5–6), mapped to leg torques
(eq. 7) and superimposed on a low-gain joint PD (higher gains on swing legs).

The joint PD references of the stance legs come from leg IK of the *desired* trunk pose with the
feet where they stand, so the PD and the force feed-forward push the same way; the trunk pose
is derived from the desired CoM and the current CoM offset in the trunk frame (arm and payload
included).
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from quadarm.control import platform_tick
from quadarm.control.centroidal import CentroidalGains, desired_accelerations
from quadarm.control.contacts import Contact, append_contact, flat_ground_contacts
from quadarm.control.daqp_direct import QUADPROG
from quadarm.control.grf import GrfConfig, GrfSolution, build_grf_qp, solve_grf
from quadarm.control.grf_constraints import ArmTorqueLimits, ConstraintBlock, LegTorqueLimits
from quadarm.control.grf_fast import GrfWorkspace, _Buffers, solution
from quadarm.control.grf_kernel import BUILD_BAD_SHAPES, BUILD_OK
from quadarm.control.hand_contact import HandContactConfig, hand_jacobian
from quadarm.control.leg_ik import LegIK
from quadarm.control.platform_kernel import (
    grf_leg_torques,
    joint_pd,
    joint_pd_torques,
    swing_feedforward,
    swing_rates,
    trunk_frame_targets,
)
from quadarm.control.slip import SlipConfig, SlipDetector
from quadarm.control.state import ModelState, run_state
from quadarm.errors import ConfigError, SolverError, check_range
from quadarm.interfaces import Reference
from quadarm.model import native
from quadarm.model.robot_model import RobotModel
from quadarm.packs import Pack


@dataclass(frozen=True)
class PlatformConfig:
    """Gains of the platform controller.

    Attributes:
        gains: CoM / orientation PD, acceleration gains (eqs. 3–4).
        grf: GRF QP weights and limits (eqs. 5–6).
        kp_stance, kd_stance: low joint PD gains of stance legs [Nm/rad], [Nm·s/rad].
        kp_swing, kd_swing: higher joint PD gains of swing legs. A swing lower leg is light
            (≈ 0.03 kg·m² about the knee with armature): kd 10 Nm·s/rad put its damping pole
            above the 40 Hz torque loop and the knee chattered at ±250 Nm (measured); 300 / 4
            tracks the swing and stays below the limits. One value for every leg joint, or one
            per leg joint (legs' order, ``n_leg_joints`` values): the derived gains of a robot
            other than HyQ are per joint (:mod:`quadarm.control.tuning`).
        leg_gravity: add the legs' own gravity torques g(q) to eq. (7). The paper's model
            has massless legs; HyQ's legs weigh 6.4 kg each (a quarter of its mass), and without
            this term the joint PD has to hold them, leaving a CoM error of ≈ 4 mm standing
            (measured; 1 mm with it, see tests/test_platform.py).
        torque_limit_ratio: keep the stance legs' feed-forward torques within this fraction
            of their limits inside the GRF QP (leaving the rest to the joint PD); ``None``
            disables it (the paper's QP). Beyond the paper: walking with a 5 kg payload the
            unconstrained QP asked up to 2.8× HFE's 150 Nm (measured).
        torque_limits_include_pd: the torque-limit rows bound the stance legs' whole command,
            the feed-forward of eq. (7) *plus* this tick's joint-PD torque (computed before the
            QP: it does not depend on the forces), not the feed-forward alone. Measured reason:
            walking with 5 kg (realistic world, seed 0, 60 s) the feed-forward stayed within
            0.9 of the limit but the PD on top took a knee to 1.002 of it (23 ticks).
            ``False``: the feed-forward alone, as before.
        stance_ik_compensation: the joint PD references of the stance legs are the leg IK of
            the *compensated* trunk pose, the one that puts the CoM (arm and payload included,
            its current offset in the trunk frame) at the desired CoM. Beyond the paper, which
            says only that the joint PD has low gains (Section IV-C). ``False``: the IK of the
            trunk pose with the CoM offset frozen at the first tick after a reset, so the PD
            targets do not follow the arm's CoM and the PD pulls against the GRF feed-forward
            when the arm moves (see docs/experiment-a.md, the ablation table).
        swing_feedforward: add the swing legs' inertia times their reference joint
            accelerations to the swing PD (``M_leg q̈_des``: each leg's 3×3 joint-space mass
            block at home with the actuators' reflected rotor inertia, computed once; ``q̈_des``
            from the swing foot's reference acceleration through the IK's leg Jacobian, the
            ``J̇ q̇`` term left out). Beyond the paper. Measured reason: with the PD alone (HyQ's
            swing HFE has a damping ratio ≈ 0.2) a swing foot lagged its 0.2 s min-jerk path by
            4 cm and then overshot it by 5–14 cm (HyQ, ANYmal), landing late by up to 50 ms
            per step, which slowed the crawl below its command. ``False``: PD only, as before.
        swing_in_measured_trunk: a swing foot's joint reference is the IK of its world target
            seen from the measured trunk pose (stance feet: from the desired pose, which is
            what makes their PD push the trunk to its reference). Beyond the paper. Measured
            reason: from the desired pose, the trunk's tracking error moved the swing foot's
            landing point by up to 3 cm (ANYmal). ``False``: every leg from the desired pose.
        hand: limits of the hand as a fifth contact, used on the ticks whose reference sets
            ``hand_contact`` (:mod:`quadarm.control.hand_contact`; beyond the paper).
        slip: slip detection from the stance feet's velocities, lowering the QP's μ online
            (:mod:`quadarm.control.slip`; off by default; beyond the paper).
    """

    gains: CentroidalGains = field(default_factory=CentroidalGains)
    grf: GrfConfig = field(default_factory=GrfConfig)
    kp_stance: float = 100.0
    kd_stance: float = 4.0
    kp_swing: float | tuple[float, ...] = 300.0
    kd_swing: float | tuple[float, ...] = 4.0
    leg_gravity: bool = True
    torque_limit_ratio: float | None = 0.9
    torque_limits_include_pd: bool = True
    stance_ik_compensation: bool = True
    swing_feedforward: bool = True
    swing_in_measured_trunk: bool = True
    hand: HandContactConfig = field(default_factory=HandContactConfig)
    slip: SlipConfig = field(default_factory=SlipConfig)

    @functools.cached_property
    def swing_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """``kp_swing``, ``kd_swing`` as arrays (0-d or one per leg joint), made once per config
        rather than from the tuples every tick."""
        return np.asarray(self.kp_swing, dtype=float), np.asarray(self.kd_swing, dtype=float)

    def __post_init__(self) -> None:
        for name in ("kp_stance", "kd_stance", "kp_swing", "kd_swing"):
            value = getattr(self, name)
            for v in value if isinstance(value, tuple) else (value,):
                check_range(name, v, 0.0, 5000.0)
        if self.torque_limit_ratio is not None:
            check_range("torque_limit_ratio", self.torque_limit_ratio, 0.1, 1.0)


@dataclass
class PlatformOutput:
    tau_legs: np.ndarray  # (n_leg_joints,) [Nm]
    forces_W: np.ndarray  # (n_legs, 3) [N]
    solution: GrfSolution | None
    q_legs_des: np.ndarray  # (n_leg_joints,)
    hand_force_W: np.ndarray | None = None  # (3,) [N] on the robot, when the hand is a contact
    tau_arm_ff: np.ndarray | None = None  # (n_arm,) [Nm]: −J_handᵀ f_hand (eq. 7's analogue)


class _TickPlan(NamedTuple):
    """:meth:`PlatformController._fused`'s arrays of one stance set (``_plan``): whether every
    foot is in stance, the QP's buffers, the stance legs and the packs of
    :func:`~quadarm.control.platform_tick.front` and ``back`` (None: no direct DAQP call)."""

    all_stance: bool
    buf: _Buffers
    legs: np.ndarray
    front: Pack
    back: Pack | None


class PlatformController:
    """Section IV's controller for the leg joints (3 per leg)."""

    def __init__(self, robot: RobotModel, config: PlatformConfig | None = None) -> None:
        self.robot = robot
        self.config = config if config is not None else PlatformConfig()
        self.ik = LegIK(robot.desc)
        self.leg_v = robot.v_idx[robot.leg_slice]
        #: the generalized gravity and its leg entries in one compiled call (None: the
        #: bindings; model/native.py)
        self._gravity = native.gravity_kernel(robot.model, robot.data, self.leg_v)
        self.n_feet = robot.desc.n_legs
        self.n_leg_joints = robot.n_legs  # joints of all legs (3 per leg)
        for name in ("kp_swing", "kd_swing"):
            value = getattr(self.config, name)
            if isinstance(value, tuple) and len(value) != self.n_leg_joints:
                raise ConfigError(
                    f"{name} has {len(value)} values; valid: one, or {self.n_leg_joints} (one "
                    f"per leg joint of {robot.desc.name})"
                )
        self.effort_legs = robot.effort[robot.leg_slice].reshape(self.n_feet, 3)
        self._leg_names = tuple(robot.desc.legs)
        self._legs = np.arange(self.n_feet)  # stance legs and their names, set with _stance
        self._names = self._leg_names
        self._previous: GrfSolution | None = None
        self._q_des = np.array([robot.desc.home[j] for j in robot.desc.actuated_joints])[
            robot.leg_slice
        ].reshape(self.n_feet, 3)
        self._stance: np.ndarray | None = None
        self._stance_key = b""
        #: per stance set: the joints' stance mask and the joint PD's gains (see _pd_gains)
        self._pd_cache: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray, bool]] = {}
        self._pd_config: PlatformConfig | None = None
        self._hand = False  # whether the hand was a contact at the last tick
        self._com_B0: np.ndarray | None = None  # CoM offset at the first tick (uncompensated)
        self._com_B = np.zeros(3)  # this tick's CoM offset in the trunk frame
        #: each leg's joint-space inertia at home (n_legs, 3, 3), reflected rotor inertia
        #: included: the swing feed-forward's constant mass matrix
        self.swing_inertia = swing_leg_inertia(robot)
        self._no_feet = np.zeros((self.n_feet, 3))  # joint_pd's unread feet velocities
        #: the fused tick's pack of the model state's arrays (platform_tick.STATE_PACK) and the
        #: ModelState it was made of: the controller's StateBuffers give the same one every tick
        self._state_src: ModelState | None = None
        self._state_pack: Pack | None = None
        #: the joint PD as one compiled call (platform_kernel.joint_pd) where the legs allow;
        #: False: call by call, its reference
        self.fused_joint_pd = True
        self.arm_v = robot.v_idx[robot.arm_slice]
        self.effort_arm = robot.effort[robot.arm_slice]
        ratio = self.config.torque_limit_ratio
        #: The stance feet's QP built in place; ``fast_grf = False`` takes the reference path
        #: (build_grf_qp, solve_grf) it equals (tests/test_grf_fast.py). With slip detection
        #: the QP's μ changes online, and the reference path is taken.
        self.grf = GrfWorkspace(
            self.config.grf, self._leg_names, self.leg_v,
            None if ratio is None else ratio * self.effort_legs,
        )  # fmt: skip
        self.fast_grf = True
        #: the common path (gravity, joint PD, the QP's build, its solve and eq. (7)) as two
        #: compiled calls (control/platform_tick.py) where the kernels allow; False: call by
        #: call, its reference
        self.fused_tick = True
        #: with the fused tick, its two calls as one (platform_tick.tick: the solve timed by
        #: the C library's clock inside it) where that clock is there; False: two calls
        self.one_call = True
        self._ts = np.zeros(2, dtype=np.int64)  # the clock's seconds and nanoseconds
        self._tick = self._tick_buffers()
        #: the fused tick's arrays per stance set (see _plan) and the configuration they are of
        self._plans: dict[bytes, _TickPlan] = {}
        self._plan_config: PlatformConfig | None = None
        # the fused tick's joint PD outputs and torque bias, written every tick (packed)
        self._tau_pd = np.zeros(self.n_leg_joints)
        self._feet_B_des = np.zeros((self.n_feet, 3))
        self._bias = np.zeros(self.n_leg_joints)
        self.slip = (
            SlipDetector(self.config.slip, self.config.grf, self.n_feet)
            if self.config.slip.enabled
            else None
        )

    def _tick_buffers(self) -> tuple[tuple[int, int, int], np.ndarray, np.ndarray] | None:
        """The fused tick's gravity call (the entry point, the kernel and the address of the
        addresses of its ``q``, generalized gravity and leg gravity buffers) and the ``q`` and
        leg gravity buffers; None where a piece is not compiled (the call-by-call path)."""
        if self._gravity is None or not native.GRAVITY_CALL or QUADPROG is None:
            return None
        if self.ik.chain is None:
            return None
        r = self.robot
        q, g_full, g_legs = np.empty(r.model.nq), np.empty(r.nv), np.empty(self.n_leg_joints)
        addrs = native.addresses(
            [("q", q, r.model.nq), ("g_full", g_full, r.nv), ("g_sel", g_legs, g_legs.size)]
        )
        self._tick_keep = (g_full, addrs)  # alive while the addresses are used
        return (native.GRAVITY_CALL, self._gravity.address, addrs.ctypes.data), q, g_legs

    def reset(self, q_legs: np.ndarray) -> None:
        self._q_des = np.asarray(q_legs, dtype=float).reshape(self.n_feet, 3).copy()
        self._previous = None
        self._stance = None
        self._com_B0 = None
        if self.slip is not None:
            self.slip.reset()

    #: :meth:`compute` takes the model state's pending call (``state``)
    takes_state_call = True

    def compute(
        self,
        s: ModelState,
        ref: Reference,
        q_legs: np.ndarray,
        qd_legs: np.ndarray,
        state: tuple[Any, ...] | None = None,
    ):
        """The leg torques of the tick. ``state``: the call that writes ``s``'s arrays, not
        yet made (:meth:`StateBuffers.pending <quadarm.control.state.StateBuffers.pending>`):
        the fused tick makes it inside its own compiled call, any other path first."""
        cfg = self.config
        stance = ref.stance
        feet_ref = s.feet_W if ref.feet_W is None else ref.feet_W
        hand = ref.hand_contact
        fused = (
            self._tick is not None and self.fused_tick and cfg.leg_gravity and not hand
            and self.fast_grf and self.slip is None and self.fused_joint_pd
            and self.grf.direct_daqp
        )  # fmt: skip
        key = stance.tobytes()  # the stance set, compared as bytes (≈ 0.2 µs; array_equal ≈ 4)
        if self._stance is None or key != self._stance_key or hand != self._hand:
            self._previous = None  # a previous solution belongs to another set of contacts
            self._stance = stance.copy()
            self._stance_key = key
            self._hand = hand
            self._legs = np.flatnonzero(stance)
            self._names = tuple(self._leg_names[i] for i in self._legs)
        if fused:
            return self._fused(s, ref, stance, key, feet_ref, q_legs, qd_legs, state)
        if state is not None:
            run_state(state)
        if cfg.leg_gravity and self._gravity is not None:
            g_full, g_legs = np.empty(self.robot.nv), np.empty(self.n_leg_joints)
            self._gravity.run(s.q, g_full, g_legs)
        else:
            g_full = (
                pin.computeGeneralizedGravity(self.robot.model, self.robot.data, s.q)
                if cfg.leg_gravity or hand
                else np.zeros(self.robot.nv)
            )
            g_legs = g_full[self.leg_v] if cfg.leg_gravity else np.zeros(self.n_leg_joints)
        # the joint PD does not depend on the forces: computed first, so that the torque-limit
        # rows can bound the whole command (torque_limits_include_pd)
        tau_pd, q_des = self._joint_pd(s, ref, stance, key, feet_ref, q_legs, qd_legs)
        bias = g_legs + tau_pd if cfg.torque_limits_include_pd else g_legs
        if hand or not self.fast_grf or self.slip is not None:
            xdd_d, wd_d = desired_accelerations(
                cfg.gains, ref.com_W, s.com_W, ref.com_vel_W, s.com_vel_W, ref.R_base_W, s.R,
                ref.w_base_W, s.w_W,
            )  # fmt: skip
            if hand:  # its own torque-limit blocks (the legs' and the arm's, hand_contact.py)
                J_legs = None if cfg.torque_limit_ratio is None else self._leg_jacobians(s)
                g_arm = g_full[self.arm_v]
                return self._with_hand(
                    s, ref, stance, xdd_d, wd_d, g_legs, bias, g_arm, J_legs, tau_pd, q_des
                )
            J_legs, blocks = self._leg_blocks(s, bias)
            grf = cfg.grf if self.slip is None else self.slip.grf  # μ lowered after a slip
            feet = flat_ground_contacts(self._names, s.feet_W[self._legs], grf, J_legs)
            problem = build_grf_qp(feet, s.com_W, s.mass, s.I_G, xdd_d, wd_d, grf, blocks=blocks)
            sol = solve_grf(problem, self._previous)  # fallbacks are counted by the loop
        else:  # the same QP and solution, built in place with eqs. (3)–(4) (grf_fast.py)
            buf = self.grf.build_pd(
                stance, cfg.gains, ref, s.feet_W, s.com_W, s.com_vel_W, s.R, s.w_W, s.mass,
                s.I_G, s.Jc, bias,
            )  # fmt: skip
            sol = self.grf.solve(buf, self._previous)
        self._previous = sol
        # the stance legs' forces (ascending: as forces[stance]) and eq. (7) (+ leg weight)
        # plus the joint PD, −(Jcᵀ f)[legs] + g + τ_pd, in one compiled call; swing legs carry
        # no force, so their feed-forward is zero by construction (forces = 0)
        forces = np.zeros((self.n_feet, 3))
        tau = np.empty(self.n_leg_joints)
        grf_leg_torques(sol.forces, self._legs, s.Jc, self.leg_v, g_legs, tau_pd, forces, tau)
        if self.slip is not None:  # a loaded stance foot that moves: lower μ (control/slip.py)
            self.slip.update(stance, self.slip.feet_velocities(s.Jc, s.v), forces[:, 2])
        return PlatformOutput(tau, forces, sol, q_des.copy())

    def _fused(
        self,
        s: ModelState,
        ref: Reference,
        stance: np.ndarray,
        key: bytes,
        feet_ref: np.ndarray,
        q_legs: np.ndarray,
        qd_legs: np.ndarray,
        state: tuple[Any, ...] | None = None,
    ) -> PlatformOutput:
        """:meth:`compute`'s common path in one compiled call (control/platform_tick.py):
        the same kernels on the same arrays in the same order, so the same bits; where a step
        fails, the rest goes as on the call-by-call path."""
        cfg = self.config
        assert self._tick is not None
        gravity = self._tick[0]
        plan = self._plans.get(key) if cfg is self._plan_config else None
        if plan is None:
            plan = self._plan(stance, key, s.Jc.shape[1])
        ik = self.ik
        all_stance = plan.all_stance
        com_B0 = None if cfg.stance_ik_compensation else self._com_B0  # held: not recomputed
        com_B = self._com_B if com_B0 is None else com_B0
        use_rates = ref.feet_vel_W is not None and not all_stance
        use_ff = cfg.swing_feedforward and ref.feet_acc_W is not None and not all_stance
        q_des3 = self._q_des.copy()  # the IK's guess, stepped in place
        grf = self.grf
        buf = plan.buf
        grf.last = buf
        pack = self._state_pack
        if pack is None or s is not self._state_src:  # the controller's StateBuffers: once
            pack = self._state_pack = Pack(
                [s.q, s.com_W, s.com_vel_W, s.w_W, s.feet_W, s.I_G, s.Jc], platform_tick.STATE_PACK
            )
            self._state_src = s
        S = pack.slots
        args = (
            plan.front.slots, S, s.R, com_B, com_B0 is not None, ref.com_W, ref.R_base_W,
            feet_ref, stance, cfg.swing_in_measured_trunk and not all_stance, ik.damping,
            ik.iterations, q_des3, q_legs, qd_legs,
            ref.feet_vel_W if use_rates else self._no_feet, use_rates,
            ref.feet_acc_W if use_ff else self._no_feet, use_ff, cfg.torque_limits_include_pd,
            buf.jac_src.size > 0, ref.com_vel_W, ref.w_base_W, float(s.mass),
        )  # fmt: skip
        forces = np.zeros((self.n_feet, 3))
        tau = np.empty(self.n_leg_joints)
        wrench_error = np.empty(6)
        solved = False  # whether back ran in the one call
        if plan.back is not None and self.one_call and platform_tick.CLOCK:
            clock = (platform_tick.CLOCK, platform_tick.CLOCK_ID, self._ts)
            if state is None:
                code, status, residual, solve_s = platform_tick.tick(
                    *clock, *gravity, *args, plan.back.slots, wrench_error, forces, tau
                )
            else:  # the model state's call first, in the same call
                code, status, residual, solve_s = platform_tick.tick_state(  # type: ignore[call-arg]
                    *state, *clock, *gravity, *args, plan.back.slots, wrench_error, forces, tau
                )
                if code == platform_tick.STATE_FAILED:
                    raise SolverError("the model state's Pinocchio kernel failed")
            solved = code == BUILD_OK
        else:
            if state is not None:
                run_state(state)
            code = platform_tick.front(*gravity, *args)
            status, residual, solve_s = 0, 0.0, 0.0
        return self._after_call(
            code, status, residual, solve_s, solved, s, ref, stance, plan, com_B, q_des3,
            wrench_error, forces, tau,
        )  # fmt: skip

    def _after_call(
        self,
        code: int,
        status: int,
        residual: float,
        solve_s: float,
        solved: bool,
        s: ModelState,
        ref: Reference,
        stance: np.ndarray,
        plan: _TickPlan,
        com_B: np.ndarray,
        q_des3: np.ndarray,
        wrench_error: np.ndarray,
        forces: np.ndarray,
        tau: np.ndarray,
    ) -> PlatformOutput:
        """:meth:`_fused` after its compiled call (``code``, DAQP's ``status``, the
        ``residual`` and ``solve_s`` it returned; ``solved``: whether the QP's back half ran
        in it): the controller's bookkeeping, the back half where it did not run, the
        solution, and the workspace's fallback where there is none. Also the end of a tick
        whose call ran inside a larger compiled one
        (:mod:`~quadarm.experiments.compiled_tick`, where its QP found no solution)."""
        cfg = self.config
        grf = self.grf
        buf = plan.buf
        S = self._state_pack.slots if self._state_pack is not None else None
        if code == platform_tick.GRAVITY_FAILED:
            raise SolverError("the platform controller's gravity kernel failed (Pinocchio threw)")
        if not cfg.stance_ik_compensation and self._com_B0 is None:
            self._com_B0 = com_B.copy()  # the offset of the first tick after a reset
        self._q_des = q_des3
        grf._mass = float(s.mass)
        buf.finite = code == BUILD_OK
        if code == BUILD_BAD_SHAPES:  # a reference of other shapes: build_pd's own handling
            buf = grf.build_pd(
                stance, cfg.gains, ref, s.feet_W, s.com_W, s.com_vel_W, s.R, s.w_W, s.mass,
                s.I_G, s.Jc, self._bias,
            )  # fmt: skip
        call = buf.daqp_call
        if buf.finite and call is not None:
            t0 = 0.0
            if not solved:
                back = plan.back if buf is plan.buf and plan.back is not None else None
                if back is None:
                    back = self._back_pack(buf, plan.legs)
                t0 = time.perf_counter()
                status, residual = platform_tick.back(back.slots, S, wrench_error, forces, tau)
            if residual != -1.0:  # a finite solution, and eq. (7) with the joint PD done
                sol = solution(
                    buf, call.x.copy(), call.lam.copy(), status, residual, wrench_error, t0,
                    solve_s if solved else None,
                )  # fmt: skip
                self._previous = sol
                return PlatformOutput(tau, forces, sol, q_des3.ravel().copy())
        sol = grf.solve(buf, self._previous)  # no solution: the workspace's fallback
        self._previous = sol
        assert self._tick is not None
        grf_leg_torques(
            sol.forces, self._legs, s.Jc, self.leg_v, self._tick[2], self._tau_pd, forces, tau
        )
        return PlatformOutput(tau, forces, sol, q_des3.ravel().copy())

    def _plan(self, stance: np.ndarray, key: bytes, nv: int) -> _TickPlan:
        """The fused tick's arrays of a stance set (``key``: ``stance.tobytes()``) for a foot
        Jacobian of ``nv`` columns: the joint PD's gains (:meth:`_pd_gains`), the QP's buffers
        and the two packs of :mod:`~quadarm.control.platform_tick`; made at the set's first
        tick and again after the configuration was replaced."""
        cfg = self.config
        if cfg is not self._plan_config:
            self._plans.clear()
            self._plan_config = cfg
        stance3, kp, kd, all_stance = self._pd_gains(stance, key)
        buf = self.grf.buffers(stance, nv, key)
        assert self._tick is not None
        _, q_buf, g_legs = self._tick
        ik = self.ik
        assert ik.chain is not None  # _tick_buffers: four 3-joint legs
        front = Pack([
            q_buf, ik.chain, ik.lower, ik.upper, ik._kq, ik._kfeet, ik._J, ik._kJw, ik._kg,
            ik._kg0, self.swing_inertia, self._feet_B_des, self._tau_pd, g_legs, self._bias,
            cfg.gains._rows, buf.fa, buf.ia, buf.lay, kp, kd, stance3,
        ], platform_tick.FRONT_PACK)  # fmt: skip
        legs = np.flatnonzero(stance)
        back = None if buf.daqp_call is None else self._back_pack(buf, legs)
        plan = self._plans[key] = _TickPlan(all_stance, buf, legs, front, back)
        return plan

    def _back_pack(self, buf: _Buffers, legs: np.ndarray) -> Pack:
        """:func:`~quadarm.control.platform_tick.back`'s pack of ``buf`` (a direct DAQP
        call's) and the stance ``legs``."""
        call = buf.daqp_call
        assert call is not None and self._tick is not None
        return Pack([
            call.ptrs, call.words, call.sense, call.x, buf.fa, buf.ia, buf.lay, legs, self.leg_v,
            self._tick[2], self._tau_pd,
        ], platform_tick.BACK_PACK)  # fmt: skip

    def _leg_blocks(
        self, s: ModelState, bias: np.ndarray
    ) -> tuple[np.ndarray | None, tuple[ConstraintBlock, ...]]:
        """The stance legs' own 3×3 Jacobian blocks and their torque-limit block about the
        torque ``bias`` the forces add to (reference path; none without
        ``torque_limit_ratio``)."""
        cfg = self.config
        if cfg.torque_limit_ratio is None:
            return None, ()
        legs = self._legs
        J_legs = self._leg_jacobians(s)
        tau_max = cfg.torque_limit_ratio * self.effort_legs[legs]
        return J_legs, (LegTorqueLimits(bias.reshape(self.n_feet, 3)[legs], tau_max),)

    def _leg_jacobians(self, s: ModelState) -> np.ndarray:
        """The stance legs' own 3×3 blocks of the foot Jacobian, (n_stance, 3, 3)."""
        legs = self._legs
        n, nf = len(legs), self.n_feet
        J = s.Jc.reshape(nf, 3, -1)[legs][:, :, self.leg_v].reshape(n, 3, nf, 3)
        return J[np.arange(n), :, legs, :]  # each leg's own 3×3 block

    def _with_hand(
        self,
        s: ModelState,
        ref: Reference,
        stance: np.ndarray,
        xdd_d: np.ndarray,
        wd_d: np.ndarray,
        g_legs: np.ndarray,
        bias: np.ndarray,
        g_arm: np.ndarray,
        J_legs: np.ndarray | None,
        tau_pd: np.ndarray,
        q_des: np.ndarray,
    ) -> PlatformOutput:
        """:meth:`compute` with the hand as a contact after the stance feet (see
        :mod:`quadarm.control.hand_contact`): eqs. (5)–(6) over feet and hand, eq. (7) for the
        legs, ``τ_ff,arm = −J_handᵀ f_hand`` for the arm."""
        cfg = self.config
        hc = cfg.hand
        legs = self._legs
        n = len(legs)
        p_hand, J_hand_full = hand_jacobian(self.robot, hc)
        J_hand = J_hand_full[:, self.arm_v]
        f_max = hc.f_max if ref.hand_f_max_N is None else min(hc.f_max, ref.hand_f_max_N)
        f_max = max(f_max, hc.f_min + 1e-3)
        feet = flat_ground_contacts(self._names, s.feet_W[legs], cfg.grf)
        hand = Contact("hand", p_hand, mu=hc.mu, f_min=hc.f_min, f_max=f_max)
        frames = append_contact(feet, hand)
        blocks: list[ConstraintBlock] = []
        if cfg.torque_limit_ratio is not None and J_legs is not None:
            tau_max = cfg.torque_limit_ratio * self.effort_legs[legs]
            b3 = bias.reshape(self.n_feet, 3)[legs]
            blocks.append(LegTorqueLimits(b3, tau_max, J_legs, contacts=range(n)))
        tau_arm_max = hc.torque_limit_ratio * self.effort_arm
        blocks.append(ArmTorqueLimits(g_arm[None], tau_arm_max[None], J_hand[None], (n,)))
        problem = build_grf_qp(frames, s.com_W, s.mass, s.I_G, xdd_d, wd_d, cfg.grf, blocks=blocks)
        sol = solve_grf(problem, self._previous)
        self._previous = sol
        forces = np.zeros((self.n_feet, 3))
        forces[stance] = sol.forces[:n]
        f_hand = sol.forces[n].copy()
        tau_ff = -(s.Jc.T @ forces.ravel())[self.leg_v] + g_legs  # eq. (7) (+ leg weight)
        tau_arm_ff = -(J_hand.T @ f_hand)  # eq. (7)'s analogue for the arm
        return PlatformOutput(tau_ff + tau_pd, forces, sol, q_des.copy(), f_hand, tau_arm_ff)

    def _joint_pd(
        self,
        s: ModelState,
        ref: Reference,
        stance: np.ndarray,
        stance_key: bytes,
        feet_ref: np.ndarray,
        q_legs: np.ndarray,
        qd_legs: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The legs' low-gain joint PD (higher on swing legs) and its references
        (``stance_key``: ``stance.tobytes()``, the key of its gains)."""
        cfg = self.config

        # joint PD references: IK of the desired trunk pose with the feet at their targets;
        # with swing_in_measured_trunk a swing foot's target is a point in the world, seen
        # from the trunk as it is, so the trunk's own tracking error does not move the
        # foothold (one compiled call: control/platform_kernel.py)
        stance3, kp, kd, all_stance = self._pd_gains(stance, stance_key)
        com_B0 = None if cfg.stance_ik_compensation else self._com_B0  # held: not recomputed
        com_B = self._com_B if com_B0 is None else com_B0
        feet_B_des = np.empty((self.n_feet, 3))
        ik = self.ik
        if ik.chain is not None and self.fused_joint_pd:  # four 3-joint legs: one call
            use_rates = ref.feet_vel_W is not None and not all_stance
            use_ff = cfg.swing_feedforward and ref.feet_acc_W is not None and not all_stance
            q_des3 = self._q_des.copy()  # the IK's guess, stepped in place
            tau_pd = np.empty(self.n_leg_joints)
            joint_pd(
                s.R, s.com_W, s.q[:3], com_B, com_B0 is not None, ref.com_W, ref.R_base_W,
                feet_ref, stance, cfg.swing_in_measured_trunk and not all_stance, ik.chain,
                q_des3, ik.lower, ik.upper, ik.damping, ik.iterations, ik._kq, ik._kfeet, ik._J,
                ik._kJw, ik._kg, ik._kg0, q_legs, qd_legs, kp, kd, stance3,
                ref.feet_vel_W if use_rates else self._no_feet, use_rates,
                ref.feet_acc_W if use_ff else self._no_feet, use_ff, self.swing_inertia,
                feet_B_des, tau_pd,
            )  # fmt: skip
            if not cfg.stance_ik_compensation and self._com_B0 is None:
                self._com_B0 = com_B.copy()  # the offset of the first tick after a reset
            self._q_des = q_des3
            return tau_pd, q_des3.ravel()
        # the same, call by call (legs the compiled chain does not cover, or fused_joint_pd off:
        # the reference tests/test_platform_kernel.py holds the fused call to)
        trunk_frame_targets(
            s.R, s.com_W, s.q[:3], com_B, com_B0 is not None, ref.com_W, ref.R_base_W,
            feet_ref, stance, cfg.swing_in_measured_trunk and not all_stance, feet_B_des,
        )  # fmt: skip
        if not cfg.stance_ik_compensation and self._com_B0 is None:
            self._com_B0 = com_B.copy()  # the offset of the first tick after a reset
        self._q_des, _ = self.ik.solve(feet_B_des, self._q_des)
        q_des = self._q_des.ravel()
        tau_pd = np.empty(self.n_leg_joints)
        if ref.feet_vel_W is None or all_stance:
            joint_pd_torques(q_des, q_legs, _ZERO_RATES, qd_legs, kp, kd, stance3, False, tau_pd)
        else:  # swing feet: joint rates of their trajectory (trunk assumed still)
            if self.ik.chain is not None:  # four 3-joint legs: one compiled call
                qd_des = np.empty(self.n_leg_joints)
                swing_rates(self.ik._J, ref.feet_vel_W, ref.R_base_W, self.ik.damping, qd_des)
            else:
                qd_des = self.ik.joint_rates(ref.feet_vel_W @ ref.R_base_W).ravel()
            joint_pd_torques(q_des, q_legs, qd_des, qd_legs, kp, kd, stance3, True, tau_pd)
        if cfg.swing_feedforward and ref.feet_acc_W is not None and not all_stance:
            if self.ik.chain is not None:  # four 3-joint legs: one compiled call
                swing_feedforward(
                    self.ik._J, ref.feet_acc_W, ref.R_base_W, self.ik.damping,
                    self.swing_inertia, stance, tau_pd,
                )  # fmt: skip
            else:
                qdd_des = self.ik.joint_rates(ref.feet_acc_W @ ref.R_base_W)  # J⁻¹ a (no J̇ q̇)
                qdd_des[stance] = 0.0
                tau_pd += np.einsum("kij,kj->ki", self.swing_inertia, qdd_des).ravel()
        return tau_pd, q_des

    def _pd_gains(
        self, stance: np.ndarray, key: bytes
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """The joints' stance mask (``repeat(stance, 3)``), the joint PD's ``kp`` and ``kd``
        per leg joint (stance or swing gains) and whether every foot is in stance: made once
        per stance set (``key``: ``stance.tobytes()``) and configuration (a crawl has five
        sets), not every tick."""
        cfg = self.config
        if cfg is not self._pd_config:
            self._pd_cache.clear()
            self._pd_config = cfg
        hit = self._pd_cache.get(key)
        if hit is None:
            stance3 = np.repeat(stance, 3)
            kp_swing, kd_swing = cfg.swing_gains
            kp = np.where(stance3, cfg.kp_stance, kp_swing)
            kd = np.where(stance3, cfg.kd_stance, kd_swing)
            for a in (stance3, kp, kd):
                a.flags.writeable = False
            hit = self._pd_cache[key] = (stance3, kp, kd, bool(stance.all()))
        return hit


_ZERO_RATES = np.zeros(0)  # the all-stance PD's joint-rate reference (not read: zero)


def swing_leg_inertia(robot: RobotModel) -> np.ndarray:
    """Each leg's 3×3 joint-space mass block at the home pose plus the actuators' reflected
    rotor inertia on its diagonal (n_legs, 3, 3) [kg·m²]: the electric drives' N²·J_rotor and
    the hydraulic plant's armature (what the plant is built with, docs/actuators.md)."""
    import pinocchio as pin

    from quadarm.control.tuning import joint_armatures
    from quadarm.sim.config import PlantConfig

    desc = robot.desc
    data = robot.model.createData()  # not the tick's data: built once, at construction
    M = pin.crba(robot.model, data, robot.home_q())
    M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
    v = robot.v_idx[robot.leg_slice].reshape(desc.n_legs, 3)
    arm = joint_armatures(desc, PlantConfig().armature)[: desc.n_leg_joints]
    blocks = np.array([M[np.ix_(row, row)] for row in v])
    return blocks + np.array([np.diag(a) for a in arm.reshape(desc.n_legs, 3)])


@dataclass(frozen=True)
class JointPdConfig:
    """The baseline "without optimization": stance held by joint PD only [Nm/rad], [Nm·s/rad].

    Defaults are the joint PD gains typical of IIT's open simulation framework for HyQ.
    """

    kp: float = 400.0
    kd: float = 6.0

    def __post_init__(self) -> None:
        check_range("kp", self.kp, 0.0, 5000.0)
        check_range("kd", self.kd, 0.0, 500.0)


class JointPdStance:
    """Holds the initial leg joint angles with a PD: no GRF QP, no CoM/orientation feedback."""

    def __init__(self, robot: RobotModel, config: JointPdConfig | None = None) -> None:
        self.robot = robot
        self.config = config if config is not None else JointPdConfig()
        self._q_des = np.zeros(robot.n_legs)

    def reset(self, q_legs: np.ndarray) -> None:
        self._q_des = np.asarray(q_legs, dtype=float).copy()

    def compute(self, s: ModelState, ref: Reference, q_legs: np.ndarray, qd_legs: np.ndarray):
        c = self.config
        tau = c.kp * (self._q_des - q_legs) - c.kd * qd_legs
        return PlatformOutput(tau, np.zeros((self.robot.desc.n_legs, 3)), None, self._q_des.copy())
