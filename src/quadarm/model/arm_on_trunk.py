"""The payload estimator's model: the trunk (free-flying) and the arm of a robot, without legs.

Eq. (20) needs the arm's ``τ_ID`` (the torques that hold the current state without payload, at
zero acceleration) and the end effector's Jacobian at the arm's columns. Neither depends on
the legs: the arm's torques are the recursive Newton–Euler backward pass over the arm's own
subtree, fed by the trunk's motion, and the Jacobian is the chain trunk → arm → hand. The legs
are therefore removed from the URDF (each leg's subtree: its joints, their links and the
transmissions that name them), and Pinocchio parses the rest as it parses the whole robot: the
trunk and arm bodies, their placements and inertias are the same numbers, so the same
operations give the same bits (tests/test_payload_model.py compares torques and Jacobians with
the whole robot's, bit for bit, on random states of every registered robot). The pass costs
half: 12 velocities instead of 24 on a quadruped with a 6-joint arm.

Removing the legs with ``pinocchio.buildReducedModel`` (locking them) does not give these bits:
it merges the locked bodies and recomposes placements (docs/architecture.md).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from quadarm.interfaces import Measurement
from quadarm.model.state_vectors import assemble_qv
from quadarm.robots.description import RobotDescription


def urdf_without_legs(desc: RobotDescription) -> str:
    """``desc.urdf`` with every leg's subtree removed (from the leg's first joint down)."""
    root = ET.fromstring(desc.urdf)
    joints = {j.get("name"): j for j in root.findall("joint")}
    below: dict[str | None, list[ET.Element]] = {}
    for j in root.findall("joint"):
        parent = j.find("parent")
        below.setdefault(None if parent is None else parent.get("link"), []).append(j)
    drop_joints: set[str | None] = set()
    drop_links: set[str | None] = set()

    def drop(joint: ET.Element) -> None:
        drop_joints.add(joint.get("name"))
        child = joint.find("child")
        link = None if child is None else child.get("link")
        drop_links.add(link)
        for j in below.get(link, []):
            drop(j)

    for leg in desc.legs:
        drop(joints[desc.leg_joints[leg][0]])
    for el in list(root):
        if el.tag == "joint" and el.get("name") in drop_joints:
            root.remove(el)
        elif el.tag == "link" and el.get("name") in drop_links:
            root.remove(el)
        elif el.tag == "transmission" and any(
            j.get("name") in drop_joints for j in el.iter("joint")
        ):
            root.remove(el)
    return ET.tostring(root, encoding="unicode")


class ArmOnTrunk:
    """Pinocchio's model and data of a robot's trunk (free flyer) and arm (module docstring).

    Attributes:
        model, data: Pinocchio's.
        nq, nv: its configuration and velocity sizes.
        q_idx, v_idx: ``q`` and ``v`` indices of the arm's joints, in the arm's order.
        arm_slice: the arm's joints in a measurement (actuated order: the legs' come first).
        ee_frame_id: the end effector's frame.
    """

    free_flyer = True

    def __init__(self, desc: RobotDescription) -> None:
        self.desc = desc
        self.model = pin.buildModelFromXML(urdf_without_legs(desc), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        m = self.model
        self.nq, self.nv = m.nq, m.nv
        ids = [m.getJointId(n) for n in desc.arm_joints]
        self.q_idx = np.array([m.idx_qs[i] for i in ids], dtype=np.int64)
        self.v_idx = np.array([m.idx_vs[i] for i in ids], dtype=np.int64)
        self._q_neutral = pin.neutral(m)
        self.arm_slice = slice(desc.n_leg_joints, desc.n_leg_joints + desc.n_arm)
        self.ee_frame_id = m.getFrameId(desc.ee_frame)

    def qv_from(self, meas: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """``q`` and ``v`` of a measurement: the trunk's pose, its velocity in its own frame
        (``Rᵀ v_W``) and rate, and the arm's angles and rates (the legs' are not read)."""
        q, v = np.empty(self.nq), np.empty(self.nv)
        a = self.arm_slice
        assemble_qv(
            self._q_neutral, self.q_idx, self.v_idx, meas.q[a], meas.p_base_W,
            meas.quat_base_xyzw, meas.qd[a], meas.R_base_to_world, meas.v_base_W,
            meas.w_base_B, q, v,
        )  # fmt: skip
        return q, v


__all__ = ["ArmOnTrunk", "urdf_without_legs"]
