"""Hand targets in task space → arm joint references (issue: the arm as a fifth limb, item 1).

Differential inverse kinematics with pink (a maintained IK library made for Pinocchio models),
solved with DAQP through qpsolvers, on a model of the arm alone: the robot's description with
every leg joint locked at home (``pinocchio.buildReducedModel``), root fixed at the trunk, so a
target is given in the trunk frame B (a world target is converted with the base pose, see
:meth:`HandIK.target_in_trunk`). Tasks:

* a frame task on the end effector (position; orientation too where the arm has the DoF,
  ≥ 6 joints), cost 1 per metre and ``orientation_cost`` per radian;
* a posture task towards the arm's home pose, cost ``posture_cost`` (resolves redundancy);
* the joint position limits (pink's configuration limit) and velocity limits.

The joint references it produces are tracked by the paper's time-delay controller like any
other arm reference. A target out of reach or a singular pose is reported
(:class:`IkResult`: ``reachable``, ``sigma_min``, the remaining error), never crashed through:
the IK then converges to the closest pose within the limits.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any

import daqp
import numpy as np
import pinocchio as pin

from quadarm.errors import ConfigError, check_range
from quadarm.model.robot_model import arm_model
from quadarm.robots.description import RobotDescription


@dataclass(frozen=True)
class HandIKConfig:
    """Settings of :class:`HandIK`.

    Attributes:
        orientation_cost: weight of the orientation error [per rad] against position [per m];
            0 tracks position only (used automatically for arms with fewer than 6 joints).
        posture_cost: weight of the posture task (towards home) [-]. 1e-4: with 1e-3 the
            posture's pull left a Jaco² target 0.14 mm short near a singular pose (measured).
        damping: Levenberg–Marquardt damping of the IK QP [-].
        dt: integration step of one IK iteration [s].
        tolerance_m, tolerance_rad: a target counts as reached within these errors.
        sigma_singular: smallest singular value of the 6×n Jacobian (m/rad, rad/rad) under which
            the pose is reported singular.
        restarts: a target not reached from the given pose is tried again from this many seeded
            poses within the limits (the IK is local: a far target can stall at a joint limit).
    """

    orientation_cost: float = 0.5
    posture_cost: float = 1e-4
    damping: float = 1e-8
    dt: float = 0.05
    tolerance_m: float = 1e-4
    tolerance_rad: float = 1e-3
    sigma_singular: float = 0.02
    restarts: int = 4

    def __post_init__(self) -> None:
        check_range("orientation_cost", self.orientation_cost, 0.0, 100.0)
        check_range("posture_cost", self.posture_cost, 0.0, 10.0)
        check_range("damping", self.damping, 0.0, 1.0)
        check_range("dt", self.dt, 1e-4, 1.0, "s")


@dataclass(frozen=True)
class IkResult:
    """One IK solve.

    Attributes:
        q: arm joint angles [rad] (n_arm,), within the limits.
        position_error_m, rotation_error_rad: what remains of the target.
        reachable: both errors within the tolerances.
        sigma_min: smallest singular value of the end-effector Jacobian at ``q``.
        singular: ``sigma_min`` below the threshold.
        iterations: IK iterations used.
    """

    q: np.ndarray
    position_error_m: float
    rotation_error_rad: float
    reachable: bool
    sigma_min: float
    singular: bool
    iterations: int


class HandIK:
    """Differential IK of a robot's arm to hand targets in the trunk frame (see module doc)."""

    def __init__(self, desc: RobotDescription, config: HandIKConfig | None = None) -> None:
        import pink
        from pink.limits import ConfigurationLimit, VelocityLimit
        from pink.tasks import FrameTask, PostureTask

        if desc.n_arm == 0:
            raise ConfigError(f"robot {desc.name!r} has no arm; hand targets need one")
        self.config = config if config is not None else HandIKConfig()
        self.model = arm_model(desc)  # fixed trunk: frames in B
        self.data = self.model.createData()
        m = self.model
        self._q_idx = np.array([m.idx_qs[m.getJointId(j)] for j in desc.arm_joints])
        self._v_idx = np.array([m.idx_vs[m.getJointId(j)] for j in desc.arm_joints])
        self.ee = desc.ee_frame
        self.ee_id = m.getFrameId(desc.ee_frame)
        self.n = desc.n_arm
        self.lower = m.lowerPositionLimit[self._q_idx].copy()
        self.upper = m.upperPositionLimit[self._q_idx].copy()
        home = np.array([desc.home[j] for j in desc.arm_joints])
        self.q_home = home
        orient = self.config.orientation_cost if self.n >= 6 else 0.0
        self.position_only = orient == 0.0
        self._task = FrameTask(self.ee, position_cost=1.0, orientation_cost=orient)
        self._posture = PostureTask(cost=self.config.posture_cost)
        self._posture.set_target(self._full_q(home))
        self._limits = [ConfigurationLimit(m), VelocityLimit(m)]
        self._pink = pink
        self._step_conf: Any = None
        #: the QP goes to DAQP directly (:meth:`_velocity`); False: through pink.solve_ik
        self.direct_qp = True
        self._lower_bounds = np.empty(0)  # DAQP's lower bounds and senses, per row count
        self._senses = np.empty(0, dtype=ctypes.c_int)

    # ------------------------------------------------------------------ helpers
    def _velocity(self, conf: Any, dt: float) -> np.ndarray:
        """``pink.solve_ik``'s velocity [rad/s] for the hand and posture tasks under the joint
        limits, its QP built by pink (``build_ik``) and handed to DAQP directly.

        ``solve_ik`` passes that QP (``G Δq ≤ h`` only: no bounds, no equalities) through
        qpsolvers, whose DAQP call takes ``G`` as DAQP's constraint matrix, ``h`` as its upper
        and −1e30 as its lower bounds, every row an inequality; this call makes the same one,
        so ``Δq`` is the same to the bit (tests/test_hand_ik.py) without qpsolvers' ≈ 45 µs
        a tick. Any other QP, or one DAQP does not solve, goes through ``solve_ik`` (its
        checks and its ``NoSolutionFound``). ``direct_qp = False`` always does."""
        tasks = [self._task, self._posture]
        damping = self.config.damping
        if self.direct_qp:
            conf.check_limits(safety_break=False)  # as solve_ik does first
            qp = self._pink.build_ik(conf, tasks, dt, damping=damping, limits=self._limits)
            if qp.G is not None and qp.A is None and qp.lb is None and qp.ub is None:
                m = len(qp.h)
                if self._lower_bounds.shape != (m,):
                    self._lower_bounds = np.full(m, -1e30)
                    self._senses = np.zeros(m, dtype=ctypes.c_int)
                x, _, exitflag, _ = daqp.solve(
                    qp.P, qp.q, qp.G, qp.h, self._lower_bounds, self._senses
                )
                if exitflag > 0:
                    velocity: np.ndarray = x / dt
                    return velocity
        return self._pink.solve_ik(
            conf, tasks, dt, solver="daqp", damping=damping, limits=self._limits,
            safety_break=False,
        )  # fmt: skip

    def _full_q(self, q_arm: np.ndarray) -> np.ndarray:
        q = pin.neutral(self.model)
        q[self._q_idx] = q_arm
        return q

    def forward(self, q_arm: np.ndarray) -> pin.SE3:
        """End-effector placement in the trunk frame for arm angles ``q_arm``."""
        pin.framesForwardKinematics(self.model, self.data, self._full_q(np.asarray(q_arm)))
        return self.data.oMf[self.ee_id].copy()

    def sigma_min(self, q_arm: np.ndarray) -> float:
        """Smallest singular value of the 6×n (3×n position-only) end-effector Jacobian."""
        q = self._full_q(np.asarray(q_arm))
        J = pin.computeFrameJacobian(
            self.model, self.data, q, self.ee_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:, self._v_idx]
        if self.position_only:
            J = J[:3]
        return float(np.linalg.svd(J, compute_uv=False)[-1])

    @staticmethod
    def target_in_trunk(
        target_W: pin.SE3, p_base_W: np.ndarray, R_base_to_world: np.ndarray
    ) -> pin.SE3:
        """A world-frame hand target in the trunk frame, given the base pose."""
        base = pin.SE3(np.asarray(R_base_to_world), np.asarray(p_base_W))
        return base.actInv(target_W)

    # ------------------------------------------------------------------ solve
    def solve(self, target_B: pin.SE3, q_arm: np.ndarray, max_iterations: int = 200) -> IkResult:
        """Arm angles putting the hand at ``target_B`` (trunk frame), from ``q_arm`` (then from
        ``config.restarts`` seeded poses if it is not reached): the best result."""
        best = self._solve_from(target_B, q_arm, max_iterations)
        rng = np.random.default_rng(0)
        mid, half = (self.lower + self.upper) / 2, np.minimum(0.45 * (self.upper - self.lower), 1.5)
        for _ in range(self.config.restarts):
            if best.reachable:
                break
            res = self._solve_from(
                target_B, mid + half * rng.uniform(-1, 1, self.n), max_iterations
            )
            if res.position_error_m + 0.1 * res.rotation_error_rad < (
                best.position_error_m + 0.1 * best.rotation_error_rad
            ):
                best = res
        return best

    def _solve_from(self, target_B: pin.SE3, q_arm: np.ndarray, max_iterations: int) -> IkResult:
        c = self.config
        configuration = self._pink.Configuration(
            self.model, self.data, self._full_q(np.clip(q_arm, self.lower, self.upper))
        )
        self._task.set_target(target_B)
        pos_err = rot_err = np.inf
        k = 0
        while k < max_iterations:
            k += 1
            velocity = self._velocity(configuration, c.dt)
            configuration.integrate_inplace(velocity, c.dt)
            pos_err, rot_err = self._errors(configuration.q, target_B)
            if pos_err < c.tolerance_m and (self.position_only or rot_err < c.tolerance_rad):
                break
            if float(np.abs(velocity).max()) < 1e-10:  # converged short of the target
                break
        q = np.clip(configuration.q[self._q_idx], self.lower, self.upper)
        sigma = self.sigma_min(q)
        reached = pos_err < c.tolerance_m and (self.position_only or rot_err < c.tolerance_rad)
        return IkResult(q, pos_err, rot_err, bool(reached), sigma, sigma < c.sigma_singular, k)

    def free_axis(
        self, R_target_B: np.ndarray, up_B: np.ndarray, min_alignment: float = 0.7
    ) -> int | None:
        """Leave the hand free to turn about the vertical (a level cup): zero the orientation
        cost on the end-effector axis most aligned with ``up_B`` (world z in the trunk frame)
        at the target, if it is aligned within ``min_alignment``; returns that axis or None.
        A 6-joint arm then has one spare DoF for the trunk's sway."""
        align = np.abs(np.asarray(R_target_B).T @ np.asarray(up_B))
        k = int(np.argmax(align))
        if self.position_only or align[k] < min_alignment:
            return None
        cost = np.full(3, self.config.orientation_cost)
        cost[k] = 0.0
        self._task.set_orientation_cost(cost)
        return k

    def step(
        self, target_B: pin.SE3, q_arm: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """One differential-IK step of ``dt`` [s] from ``q_arm`` towards ``target_B``: the next
        joint reference and its velocity [rad/s] (one QP per control tick)."""
        if self._step_conf is None:
            self._step_conf = self._pink.Configuration(self.model, self.data, self._full_q(q_arm))
        conf = self._step_conf
        conf.update(self._full_q(q_arm))
        self._task.set_target(target_B)
        velocity = self._velocity(conf, dt)
        v = velocity[self._v_idx]
        q_next = np.clip(q_arm + v * dt, self.lower, self.upper)
        return q_next, v

    def _errors(self, q: np.ndarray, target: pin.SE3) -> tuple[float, float]:
        pin.framesForwardKinematics(self.model, self.data, q)
        T = self.data.oMf[self.ee_id]
        pos = float(np.linalg.norm(T.translation - target.translation))
        rot = float(np.linalg.norm(pin.log3(T.rotation.T @ target.rotation)))
        return pos, rot
