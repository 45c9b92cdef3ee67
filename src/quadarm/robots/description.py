"""The composite description: HyQ + HyArm + mount → one URDF with the metadata controllers need.

Both the controller model (:mod:`quadarm.model`) and the plant (:mod:`quadarm.sim`) are built
from :attr:`RobotDescription.urdf`, so they describe the same robot by construction; the tests
check that they also compute the same dynamics.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadarm.robots import hyarm, hyq
from quadarm.robots.mounts import DEFAULT_MOUNT, Mount, get_mount


@dataclass(frozen=True)
class JointLimit:
    """Limits of one actuated joint: position range [rad] and torque [Nm]."""

    name: str
    lower: float
    upper: float
    effort: float
    velocity: float


#: Standing pose of each leg, (HAA, HFE, KFE) [rad]; front legs (+HFE, −KFE), hind (−HFE, +KFE).
HOME_LEG = {"front": (-0.2, 0.75, -1.5), "hind": (-0.2, -0.75, 1.5)}
#: Arm pose of the ``home`` keyframe [rad], within Table I: pointing forward (SAA = −π/2 is
#: forward in the elbow-up mount; −1.55 keeps 0.02 rad off the limit), upper arm raised, elbow
#: up, forearm bent down in the sagittal plane, wrist rolled so that the 6×6 end-effector
#: Jacobian is well conditioned (σ_min 0.136; with WR = 0 the wrist is singular, σ_min 0.003,
#: and eq. (20)'s inverse loses the payload's weight).
HOME_ARM = {"saa": -1.55, "sfe": -0.5, "hr": 0.0, "efe": 1.5, "wr": 1.0, "wfe": 0.6}


@dataclass(frozen=True)
class RobotDescription:
    """One robot: URDF text plus the names that give it meaning.

    Attributes:
        urdf: the composite URDF (trunk is the root link; no floating joint in the file).
        mount: the arm attachment used.
        legs: leg names in the paper's order, LF RF LH RH.
        leg_joints: per leg, its (HAA, HFE, KFE) joint names.
        arm_joints: the six arm joint names, chain order (``arm_saa`` … ``arm_wfe``).
        foot_frames: per leg, its foot frame name.
        ee_frame: end-effector frame name.
        trunk_link, imu_link: link names.
        limits: per actuated joint name, its :class:`JointLimit`.
        home: joint name → angle of the ``home`` standing pose [rad].
        foot_radius: radius of the foot spheres [m].
        trunk_box: trunk collision box full extents [m].
    """

    urdf: str
    mount: Mount
    legs: tuple[str, ...]
    leg_joints: dict[str, tuple[str, ...]]
    arm_joints: tuple[str, ...]
    foot_frames: dict[str, str]
    ee_frame: str
    trunk_link: str
    imu_link: str
    limits: dict[str, JointLimit]
    home: dict[str, float]
    foot_radius: float = hyq.FOOT_RADIUS
    trunk_box: tuple[float, float, float] = hyq.TRUNK_BOX
    arm_links: tuple[str, ...] = field(
        default=tuple(hyarm.ARM_PREFIX + li.name for li in hyarm.LINKS)
    )

    @property
    def actuated_joints(self) -> tuple[str, ...]:
        """Legs (LF RF LH RH × HAA HFE KFE) then arm (SAA … WFE): the order of torque vectors."""
        legs = tuple(j for leg in self.legs for j in self.leg_joints[leg])
        return legs + self.arm_joints

    def write_urdf(self, path: Path) -> Path:
        """Write the composite URDF to ``path``."""
        path.write_text(self.urdf)
        return path


def _limits_from_tree(robot: ET.Element) -> dict[str, JointLimit]:
    out = {}
    for joint in robot.findall("joint"):
        if joint.get("type") not in ("revolute", "continuous", "prismatic"):
            continue
        lim = joint.find("limit")
        if lim is None:
            continue
        name = joint.get("name", "")
        out[name] = JointLimit(
            name,
            float(lim.get("lower", "-inf")),
            float(lim.get("upper", "inf")),
            float(lim.get("effort", "inf")),
            float(lim.get("velocity", "inf")),
        )
    return out


@functools.cache
def _build(mount: Mount) -> RobotDescription:
    robot = hyq.load_hyq_tree()
    robot.set("name", "hyq_hyarm")
    hyarm.add_arm(robot, hyq.TRUNK_LINK, mount.xyz, mount.rpy)
    ET.indent(robot)
    urdf = '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode")

    leg_joints = {
        leg: tuple(hyq.leg_joint_name(leg, j) for j in hyq.LEG_JOINTS) for leg in hyq.LEGS
    }
    arm_joints = tuple(hyarm.ARM_PREFIX + j for j in hyarm.ARM_JOINTS)
    home: dict[str, float] = {}
    for leg, names in leg_joints.items():
        values = HOME_LEG["front" if leg.endswith("F") else "hind"]
        home.update(dict(zip(names, values, strict=True)))
    home.update({hyarm.ARM_PREFIX + k: v for k, v in HOME_ARM.items()})
    return RobotDescription(
        urdf=urdf,
        mount=mount,
        legs=hyq.LEGS,
        leg_joints=leg_joints,
        arm_joints=arm_joints,
        foot_frames={leg: hyq.foot_frame_name(leg) for leg in hyq.LEGS},
        ee_frame=hyarm.EE_LINK,
        trunk_link=hyq.TRUNK_LINK,
        imu_link=hyq.IMU_LINK,
        limits=_limits_from_tree(robot),
        home=home,
    )


def build_description(mount: str | Mount = DEFAULT_MOUNT) -> RobotDescription:
    """HyQ with the HyArm on ``mount`` (a paper mount name, a file, or a :class:`Mount`)."""
    m = mount if isinstance(mount, Mount) else get_mount(mount)
    return _build(m)


def home_vector(desc: RobotDescription, names: tuple[str, ...]) -> np.ndarray:
    """Home angles for ``names`` in that order."""
    return np.array([desc.home[n] for n in names])
