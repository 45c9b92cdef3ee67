"""Leg kinematics in the trunk frame, foot forces from joint torques, and contact detection.

:class:`LegKinematics` is a fixed-trunk Pinocchio model of the legs alone (the arm joints
locked: they do not move the feet nor load the leg joints of a fixed-trunk model), so a call
costs one pass over 12 joints. It gives

* the feet ``s_i = FK_i(q)`` in the trunk frame — the measurement of the base-state EKF;
* the 3×3 leg Jacobians ``J_i = ∂s_i/∂q_i`` (trunk frame);
* the legs' gravity torques ``g_leg(q, g_B)`` for gravity ``g_B = Rᵀ g`` in the trunk frame.

Foot force (quasi-static leg, the leg's own inertia and Coriolis terms neglected): a stance leg
balances ``τ = g_leg − J_iᵀ f_i`` (eq. 7's mapping with the measured torques), so the ground
reaction on foot i is ``f_i = −J_i⁻ᵀ (τ_i − g_leg,i)`` (trunk frame), and its normal component
``f_n = (R f_i)_z``. :func:`contact_mask` combines it with the gait schedule: a foot is in
contact when the schedule says stance *and* ``f_n`` reaches the threshold (a late touchdown is
not trusted before the foot carries load; an early one is not used before its stance starts).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from quadarm.errors import check_range
from quadarm.robots.description import RobotDescription

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
GRAVITY_W = np.array([0.0, 0.0, -9.81])


class LegKinematics:
    """Feet, leg Jacobians and leg gravity torques of a fixed trunk (legs only).

    Args:
        desc: robot description (its legs, foot frames and URDF).
    """

    def __init__(self, desc: RobotDescription) -> None:
        full = pin.buildModelFromXML(desc.urdf)
        lock = [full.getJointId(j) for j in desc.arm_joints if full.existJointName(j)]
        q_ref = pin.neutral(full)
        for j in desc.arm_joints:
            if full.existJointName(j):
                q_ref[full.idx_qs[full.getJointId(j)]] = desc.home.get(j, 0.0)
        self.model = pin.buildReducedModel(full, lock, q_ref) if lock else full
        self.data = self.model.createData()
        m = self.model
        self.n_legs = len(desc.legs)
        names = [j for leg in desc.legs for j in desc.leg_joints[leg]]
        #: Reduced-model q / v indices of the leg joints, in actuated order.
        self.q_idx = np.array([m.idx_qs[m.getJointId(j)] for j in names])
        self.v_idx = np.array([m.idx_vs[m.getJointId(j)] for j in names])
        self.frame_ids = [int(m.getFrameId(desc.foot_frames[leg])) for leg in desc.legs]
        self._q = pin.neutral(m)
        self._gravity = m.gravity  # a reference: its linear part is set per call
        self.feet_B = np.zeros((self.n_legs, 3))
        self.J = np.zeros((self.n_legs, 3, 3))
        self.Jw = np.zeros((self.n_legs, 3, 3))  # angular Jacobians of the feet (lower legs)
        self.g_leg = np.zeros(3 * self.n_legs)
        self._cols = self.v_idx.reshape(self.n_legs, 3)

    def feet(self, q_legs: np.ndarray) -> np.ndarray:
        """Foot positions (n_legs, 3) in the trunk frame [m] for leg angles (3·n_legs,) [rad]."""
        self._q[self.q_idx] = q_legs
        pin.framesForwardKinematics(self.model, self.data, self._q)
        oMf = self.data.oMf
        self.feet_B = np.array([oMf[f].translation for f in self.frame_ids])
        return self.feet_B

    def update(self, q_legs: np.ndarray, g_B: np.ndarray) -> np.ndarray:
        """Feet, leg Jacobians (:attr:`J`) and gravity torques (:attr:`g_leg`) at ``q_legs``.

        Args:
            q_legs: leg angles (3·n_legs,) [rad], actuated order.
            g_B: gravity in the trunk frame (3,) [m/s²].

        Returns:
            the feet (n_legs, 3) in the trunk frame [m].
        """
        m, d = self.model, self.data
        self._q[self.q_idx] = q_legs
        pin.computeJointJacobians(m, d, self._q)
        pin.updateFramePlacements(m, d)
        for k, f in enumerate(self.frame_ids):  # one row block per foot (4 feet)
            Jk = pin.getFrameJacobian(m, d, f, LWA)[:, self._cols[k]]
            self.J[k] = Jk[:3]
            self.Jw[k] = Jk[3:]
        self._gravity.linear = g_B
        self.g_leg = pin.computeGeneralizedGravity(m, d, self._q)[self.v_idx]
        self.feet_B = np.array([d.oMf[f].translation for f in self.frame_ids])
        return self.feet_B

    def foot_velocities_B(
        self, qd_legs: np.ndarray, w_B: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each foot's velocity relative to the trunk origin, ``ω × s_i + J_i q̇_i`` [m/s], and
        its angular velocity, ``ω + J_ω,i q̇_i`` [rad/s] (both (n_legs, 3), trunk frame), for
        the trunk rate ``w_B`` [rad/s] and leg rates (3·n_legs,) [rad/s], with the last
        :meth:`update`. A foot fixed on the ground has ``−Rᵀ v``: the trunk's velocity over it."""
        qd = np.asarray(qd_legs).reshape(self.n_legs, 3, 1)
        v = np.cross(w_B, self.feet_B) + np.matmul(self.J, qd)[:, :, 0]
        return v, w_B + np.matmul(self.Jw, qd)[:, :, 0]

    def foot_forces_B(self, tau_legs: np.ndarray) -> np.ndarray:
        """Ground reaction on each foot (n_legs, 3) in the trunk frame [N] from the leg torques
        (3·n_legs,) [Nm]: ``f_i = −J_i⁻ᵀ (τ_i − g_leg,i)`` with the last :meth:`update`."""
        r = (np.asarray(tau_legs) - self.g_leg).reshape(self.n_legs, 3, 1)
        return -np.linalg.solve(np.transpose(self.J, (0, 2, 1)), r)[:, :, 0]


def contact_mask(stance: np.ndarray, normal_force_N: np.ndarray, threshold_N: float) -> np.ndarray:
    """Feet in contact: scheduled in stance and pressing with at least ``threshold_N`` [N]."""
    return np.asarray(stance, dtype=bool) & (np.asarray(normal_force_N) >= threshold_N)


class ContactEstimator:
    """Contact of each foot from the gait schedule and the foot force of the joint torques.

    Args:
        desc: robot description.
        threshold_N: normal force a foot must carry to count as in contact [N]; default
            ``fraction`` of the robot's weight shared by its feet.
        fraction: see ``threshold_N`` (0.1: 10 % of a foot's share of the weight).
        mass_kg: robot mass [kg] for the default threshold (``None``: from the URDF).
    """

    def __init__(
        self,
        desc: RobotDescription,
        threshold_N: float | None = None,
        fraction: float = 0.1,
        mass_kg: float | None = None,
    ) -> None:
        self.kin = LegKinematics(desc)
        if threshold_N is None:
            check_range("contact fraction", fraction, 0.0, 1.0)
            full = pin.buildModelFromXML(desc.urdf)
            mass = mass_kg if mass_kg is not None else sum(i.mass for i in full.inertias)
            threshold_N = fraction * mass * 9.81 / len(desc.legs)
        self.threshold_N = float(check_range("contact threshold_N", threshold_N, 0.0, 1e5, "N"))
        n = len(desc.legs)
        self.forces_W = np.zeros((n, 3))
        self.contact = np.ones(n, dtype=bool)
        self.foot_radius = float(desc.foot_radius)

    def update(
        self,
        q_legs: np.ndarray,
        tau_legs: np.ndarray,
        R_base_to_world: np.ndarray,
        stance: np.ndarray,
    ) -> np.ndarray:
        """Contact mask (n_legs,) and :attr:`forces_W` (world frame [N]) for one tick.

        Args:
            q_legs, tau_legs: measured leg angles [rad] and torques [Nm], actuated order.
            R_base_to_world: the trunk orientation (the estimator's).
            stance: the gait schedule's stance flags.
        """
        R = np.asarray(R_base_to_world)
        self.kin.update(q_legs, R.T @ GRAVITY_W)
        self.forces_W = self.kin.foot_forces_B(tau_legs) @ R.T
        self.contact = contact_mask(stance, self.forces_W[:, 2], self.threshold_N)
        return self.contact

    def foot_motion(
        self, qd_legs: np.ndarray, w_B: np.ndarray, R_base_to_world: np.ndarray, radius_m: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The stance feet's motion from the leg kinematics, with the last :meth:`update`.

        Args:
            qd_legs: leg joint rates (3·n_legs,) [rad/s], actuated order.
            w_B: trunk rate (3,) [rad/s], trunk frame.
            R_base_to_world: the trunk orientation (the estimator's).
            radius_m: foot sphere radius [m] (0: no rolling).

        Returns:
            each foot's velocity relative to the trunk, ``R (ω × s_i + J_i q̇_i)`` (n_legs, 3)
            [m/s] (plus the trunk's velocity: the foot's velocity over the ground), and the
            velocity of a rolling foot's centre, ``r ω_W × ẑ`` (n_legs, 3) [m/s]: a sphere of
            radius r that rolls on level ground with its lower leg's rate
            ``ω_W = R (ω + J_ω,i q̇_i)`` keeps its contact point, not its centre (the point the
            kinematics give), at rest. Both in the world frame.
        """
        R = np.asarray(R_base_to_world)
        v_rel, w_foot = self.kin.foot_velocities_B(qd_legs, w_B)
        w_W = w_foot @ R.T
        roll = np.zeros_like(w_W)
        roll[:, 0] = radius_m * w_W[:, 1]
        roll[:, 1] = -radius_m * w_W[:, 0]
        return v_rel @ R.T, roll


__all__ = ["ContactEstimator", "LegKinematics", "contact_mask"]
