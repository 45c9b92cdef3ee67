"""The controller's model of the robot: Pinocchio with a free-flyer base.

Conventions (Pinocchio's): ``q = [p_base_W (3), quat_base_xyzw (4), joints in Pinocchio order]``
and ``v = [v_base_B (3), ω_base_B (3), joint rates]`` (base velocities in the *trunk* frame).
:class:`RobotModel` exposes every joint-indexed quantity in the description's *actuated order*
(legs LF RF LH RH × HAA HFE KFE, then the arm SAA … WFE); the index arrays doing so are built
once from joint names, so nothing assumes Pinocchio's ordering (which is alphabetical here).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from quadarm.errors import check_range
from quadarm.model import native
from quadarm.model.frame_jacobian import support_columns
from quadarm.model.state_vectors import assemble_qv
from quadarm.robots.description import RobotDescription

if TYPE_CHECKING:
    from quadarm.interfaces import Measurement

#: The model accepts payloads up to this multiple of the arm's rating (HyArm: 10 kg → 20 kg):
#: a margin for estimator overshoot.
MODEL_PAYLOAD_FACTOR = 2.0
#: :attr:`RobotModel.max_payload_kg` of the HyQ + HyArm [kg].
MAX_MODEL_PAYLOAD_KG = 20.0

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def arm_model(desc: RobotDescription) -> pin.Model:
    """The arm alone: the URDF with a fixed root at the trunk (frames in the trunk frame B) and
    every leg joint locked at its home angle (``pinocchio.buildReducedModel``); built once, at
    setup, by the hand's IK and the impedance controller."""
    full = pin.buildModelFromXML(desc.urdf)
    q_full = pin.neutral(full)
    lock = []
    for leg in desc.legs:
        for j in desc.leg_joints[leg]:
            jid = full.getJointId(j)
            lock.append(jid)
            q_full[full.idx_qs[jid]] = desc.home[j]
    return pin.buildReducedModel(full, lock, q_full)


@dataclass(frozen=True)
class FloatingBaseDynamics:
    """Floating-base decomposition of eqs. (8)–(13), joints in actuated order.

    ``M_fl = M − Fᵀ (I₀ᶜ)⁻¹ F`` and ``h_fl = h − Fᵀ (I₀ᶜ)⁻¹ h₀ᶜ`` (eqs. 9–10); the partitions of
    eq. (11): ``M11`` legs×legs, ``M12`` legs×arm, ``M21`` arm×legs, ``M22`` arm×arm.
    """

    I0c: np.ndarray  # (6, 6) composite rigid-body inertia of the whole robot, base coordinates
    F: np.ndarray  # (6, n)
    M: np.ndarray  # (n, n) joint block of the CRBA matrix
    h0c: np.ndarray  # (6,)
    h: np.ndarray  # (n,)
    M_fl: np.ndarray  # (n, n)
    h_fl: np.ndarray  # (n,)
    n_legs: int

    @property
    def M11(self) -> np.ndarray:
        return self.M_fl[: self.n_legs, : self.n_legs]

    @property
    def M12(self) -> np.ndarray:
        return self.M_fl[: self.n_legs, self.n_legs :]

    @property
    def M21(self) -> np.ndarray:
        return self.M_fl[self.n_legs :, : self.n_legs]

    @property
    def M22(self) -> np.ndarray:
        return self.M_fl[self.n_legs :, self.n_legs :]

    @property
    def h_legs(self) -> np.ndarray:
        return self.h_fl[: self.n_legs]

    @property
    def h_arm(self) -> np.ndarray:
        return self.h_fl[self.n_legs :]


class RobotModel:
    """Pinocchio model of one :class:`RobotDescription`, with a settable payload at the EE.

    Args:
        desc: the robot description (its URDF is the one the plant is built from).
        free_flyer: add a free-flyer root joint (default) or keep the trunk fixed.
    """

    def __init__(self, desc: RobotDescription, free_flyer: bool = True) -> None:
        self.desc = desc
        self.free_flyer = free_flyer
        if free_flyer:
            self.model = pin.buildModelFromXML(desc.urdf, pin.JointModelFreeFlyer())
        else:
            self.model = pin.buildModelFromXML(desc.urdf)
        self.data = self.model.createData()
        m = self.model
        self.nq, self.nv = m.nq, m.nv
        self.n_base_q = 7 if free_flyer else 0
        self.n_base_v = 6 if free_flyer else 0
        names = desc.actuated_joints
        ids = [m.getJointId(n) for n in names]
        #: Pinocchio q / v indices of the actuated joints, in actuated order.
        self.q_idx = np.array([m.idx_qs[i] for i in ids])
        self._q_neutral = pin.neutral(m)
        self.v_idx = np.array([m.idx_vs[i] for i in ids])
        self.n_joints = len(names)
        self.n_legs = sum(len(desc.leg_joints[leg]) for leg in desc.legs)
        self.leg_slice = slice(0, self.n_legs)
        self.arm_slice = slice(self.n_legs, self.n_joints)
        self.foot_frame_ids = [int(m.getFrameId(desc.foot_frames[leg])) for leg in desc.legs]
        #: the feet's support columns (model/frame_jacobian.py), for the tick's foot Jacobians
        self.foot_columns = support_columns(m, self.foot_frame_ids)
        #: model_state's compiled kernel on this model and data (None: the Python path;
        #: model/native.py)
        self.state_kernel = native.state_kernel(m, self.data, self.foot_frame_ids)
        self.ee_frame_id = m.getFrameId(desc.ee_frame)
        self.trunk_frame_id = m.getFrameId(desc.trunk_link)
        self.arm_base_frame_id = m.getFrameId(desc.arm_base_link)
        # the joint carrying the hand frame (a base alone: the trunk's, where a payload sits)
        self._wfe_joint_id = (
            m.getJointId(desc.arm_joints[-1])
            if desc.arm_joints
            else int(m.frames[self.ee_frame_id].parentJoint)
        )
        self._wfe_inertia0 = m.inertias[self._wfe_joint_id].copy()
        frame = m.frames[self.ee_frame_id]
        #: End-effector placement in the WFE joint frame (where the payload point mass sits).
        self.ee_in_wfe = frame.placement.copy()
        # the payload's point inertia, made once; set_payload changes its mass
        self._payload_point = pin.Inertia(0.0, self.ee_in_wfe.translation, np.zeros((3, 3)))
        #: set_payload's compiled path (None: the Python path; model/native.py): the same sum
        #: in one C++ call, without the bindings' Inertia objects (alone ≈ 1.2 → 0.2 µs)
        self.payload_point = native.payload_point(m, self._wfe_joint_id, self.ee_in_wfe.translation)
        self.base_mass = float(sum(inertia.mass for inertia in m.inertias))
        #: Largest payload the model accepts [kg].
        self.max_payload_kg = MODEL_PAYLOAD_FACTOR * desc.rated_payload_kg
        self.payload_kg = 0.0
        self.lower = np.array([desc.limits[n].lower for n in names])
        self.upper = np.array([desc.limits[n].upper for n in names])
        self.effort = np.array([desc.limits[n].effort for n in names])

    # ------------------------------------------------------------------ configuration
    def set_payload(self, mass_kg: float) -> None:
        """Put a point mass [kg] at the end effector (0 removes it). Changes CoM and dynamics."""
        mass = float(mass_kg)
        if not 0.0 <= mass <= self.max_payload_kg:  # NaN too: check_range's message
            check_range("payload mass", mass, 0.0, self.max_payload_kg, "kg")
        if self.payload_point is not None:
            self.payload_point.set(mass)
        else:
            point = self._payload_point  # Inertia(mass, the end effector's position, 0)
            point.mass = mass
            self.model.inertias[self._wfe_joint_id] = self._wfe_inertia0 + point
        self.payload_kg = mass

    @property
    def total_mass(self) -> float:
        """Whole-robot mass including the payload [kg]."""
        return self.base_mass + self.payload_kg

    def q_from(
        self,
        joints: np.ndarray,
        p_base_W: np.ndarray | None = None,
        quat_base_xyzw: np.ndarray | None = None,
    ) -> np.ndarray:
        """Assemble Pinocchio's ``q`` from joint angles in actuated order and a base pose."""
        q = self._q_neutral.copy()  # pin.neutral(model), made once (joint types only)
        if self.free_flyer:
            q[:3] = 0.0 if p_base_W is None else p_base_W
            q[3:7] = (0.0, 0.0, 0.0, 1.0) if quat_base_xyzw is None else quat_base_xyzw
        q[self.q_idx] = joints
        return q

    def v_from(
        self,
        joint_rates: np.ndarray,
        v_base_B: np.ndarray | None = None,
        w_base_B: np.ndarray | None = None,
    ) -> np.ndarray:
        """Assemble ``v`` from joint rates in actuated order and base velocities (trunk frame)."""
        v = np.zeros(self.nv)
        if self.free_flyer:
            if v_base_B is not None:
                v[:3] = v_base_B
            if w_base_B is not None:
                v[3:6] = w_base_B
        v[self.v_idx] = joint_rates
        return v

    def qv_from(self, meas: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """``q`` and ``v`` of a measurement: ``q_from(meas.q, meas.p_base_W,
        meas.quat_base_xyzw)`` and ``v_from(meas.qd, Rᵀ meas.v_base_W, meas.w_base_B)``
        (the trunk's velocity in its own frame), one compiled call for a free-flyer model."""
        R = meas.R_base_to_world
        if not self.free_flyer:
            return self.q_from(meas.q), self.v_from(meas.qd)
        q, v = np.empty(self.nq), np.empty(self.nv)
        assemble_qv(
            self._q_neutral, self.q_idx, self.v_idx, meas.q, meas.p_base_W,
            meas.quat_base_xyzw, meas.qd, R, meas.v_base_W, meas.w_base_B, q, v,
        )  # fmt: skip
        return q, v

    def joints_of(self, q: np.ndarray) -> np.ndarray:
        """Joint angles in actuated order from a Pinocchio ``q``."""
        return q[self.q_idx]

    def home_q(self, base_height: float | None = None) -> np.ndarray:
        """The ``home`` standing pose; the base height puts the feet on z = 0 unless given."""
        joints = np.array([self.desc.home[n] for n in self.desc.actuated_joints])
        q = self.q_from(joints)
        if self.free_flyer:
            q[2] = self.standing_height(joints) if base_height is None else base_height
        return q

    def standing_height(self, joints: np.ndarray) -> float:
        """Trunk height [m] at which the lowest foot sphere touches z = 0 (trunk level)."""
        q = self.q_from(joints)
        pin.framesForwardKinematics(self.model, self.data, q)
        z = min(self.data.oMf[i].translation[2] for i in self.foot_frame_ids)
        return float(-z + self.desc.foot_radius)

    # ------------------------------------------------------------------ kinematics
    def forward(self, q: np.ndarray) -> None:
        """Update joint and frame placements for ``q`` (call before the *_cached queries)."""
        pin.framesForwardKinematics(self.model, self.data, q)

    def com(self, q: np.ndarray, v: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Whole-body CoM position [m] and velocity [m/s] in the world frame."""
        if v is None:
            v = np.zeros(self.nv)
        pin.centerOfMass(self.model, self.data, q, v)
        return self.data.com[0].copy(), self.data.vcom[0].copy()

    def centroidal_inertia(self, q: np.ndarray) -> np.ndarray:
        """I_G: rotational inertia about the CoM, world-aligned axes [kg·m²] (eq. 2)."""
        pin.ccrba(self.model, self.data, q, np.zeros(self.nv))
        return self.data.Ig.inertia.copy()

    def foot_positions(self, q: np.ndarray) -> np.ndarray:
        """Foot positions (n_legs, 3) in the world frame, legs LF RF LH RH."""
        self.forward(q)
        return np.array([self.data.oMf[i].translation for i in self.foot_frame_ids])

    def ee_pose(self, q: np.ndarray) -> pin.SE3:
        """End-effector placement in the world frame."""
        self.forward(q)
        return self.data.oMf[self.ee_frame_id].copy()

    def frame_jacobian(
        self, q: np.ndarray, frame_id: int, ref: pin.ReferenceFrame = LWA
    ) -> np.ndarray:
        """6×nv frame Jacobian (linear rows first) in ``ref`` (default local-world-aligned)."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, frame_id, ref).copy()

    def foot_jacobians(self, q: np.ndarray) -> np.ndarray:
        """Stacked linear foot Jacobians J_c (3·n_legs × nv), world-aligned, LF RF LH RH (eq. 7)."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        rows = [
            pin.getFrameJacobian(self.model, self.data, i, LWA)[:3] for i in self.foot_frame_ids
        ]
        return np.vstack(rows)

    def ee_jacobian(self, q: np.ndarray, ref: pin.ReferenceFrame = LWA) -> np.ndarray:
        """End-effector Jacobian (6 × nv)."""
        return self.frame_jacobian(q, self.ee_frame_id, ref)

    # ------------------------------------------------------------------ dynamics
    def crba(self, q: np.ndarray) -> np.ndarray:
        """Joint-space mass matrix (nv × nv), symmetric."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def rnea(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Inverse dynamics τ = M a + h (nv,), gravity included."""
        return pin.rnea(self.model, self.data, q, v, a).copy()

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Bias forces h(q, v): Coriolis, centrifugal and gravity (nv,)."""
        return pin.nonLinearEffects(self.model, self.data, q, v).copy()

    def gravity_torques(self, q: np.ndarray) -> np.ndarray:
        """Generalised gravity g(q) (nv,)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def floating_base_dynamics(self, q: np.ndarray, v: np.ndarray) -> FloatingBaseDynamics:
        """Eqs. (8)–(11): the Schur complement of the CRBA matrix on the base block."""
        if not self.free_flyer:
            raise ValueError("floating_base_dynamics needs a free-flyer model")
        M_full = self.crba(q)
        h_full = self.bias(q, v)
        j = self.v_idx
        I0c = M_full[:6, :6]
        F = M_full[:6][:, j]
        M = M_full[np.ix_(j, j)]
        h0c = h_full[:6]
        h = h_full[j]
        X = np.linalg.solve(I0c, np.column_stack([F, h0c]))  # (I₀ᶜ)⁻¹ [F h₀ᶜ]
        M_fl = M - F.T @ X[:, :-1]  # eq. (9)
        h_fl = h - F.T @ X[:, -1]
        M_fl = 0.5 * (M_fl + M_fl.T)
        return FloatingBaseDynamics(I0c, F, M, h0c, h, M_fl, h_fl, self.n_legs)

    def arm_inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Arm joint torques (n_arm,) predicted by the model (τ_ID of eq. 20)."""
        return self.rnea(q, v, a)[self.v_idx[self.arm_slice]]
