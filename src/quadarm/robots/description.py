"""The composite description: HyQ + HyArm + mount → one URDF with the metadata controllers need.

Both the controller model (:mod:`quadarm.model`) and the plant (:mod:`quadarm.sim`) are built
from :attr:`RobotDescription.urdf`, so they describe the same robot by construction; the tests
check that they also compute the same dynamics.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadarm.robots import hyarm, hyq
from quadarm.robots.mounts import Mount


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
#: Arm pose of experiment A on the paper's robot (Section VI-A, Table II) [rad]: SAA is the
#: centre of its ±A swing, the other joints are held there. Every choice and its source is in
#: docs/experiment-a.md: the paper gives the joint (SAA) and the amplitude (0.5 rad), Table I's
#: SAA range −1.57 … 0.52 bounds the centre of a ±0.5 rad sinusoid to −1.05 … 0.0 (0.02 rad off
#: the limits) and says nothing else about the pose, so the held joints stay at
#: :data:`HOME_ARM`; the centre is the plain reading of "a sinusoidal trajectory … with an
#: amplitude of 0.5rad" (l. 236): about SAA's zero (the arm to the right side of the trunk,
#: swinging ±29° about it), the end of the range that Table I's upper limit just admits. No
#: value is fitted: on the default plant no centre in the range gives the paper's 0.7 Hz
#: *without* cell (``quadarm analyze table2-sensitivity --calibrate``: 15.7 mm at 0.0, the
#: range's smallest, against 14.4 mm).
STATIC_ARM_POSE = {**HOME_ARM, "saa": 0.0}

#: hyq-hyarm's brace point (docs/brace.md): the hand's ground point for ``quadarm experiment
#: brace``, ahead of the trunk origin and to its side, in the trunk's heading frame [m]. The
#: HyArm reaches the ground in front on the right side only (its SAA range ends at −1.57 rad,
#: straight ahead); chosen inside that reach when the brace was built. A robot without one
#: gets a derived point (:meth:`quadarm.experiments.brace.BraceReference.derive_point`).
BRACE_POINT_M = (0.85, -0.15)


@dataclass(frozen=True)
class RobotDescription:
    """One robot: URDF text plus the names that give it meaning.

    Attributes:
        urdf: the composite URDF (trunk is the root link; no floating joint in the file).
        mount: the arm attachment used (for robots shipped as one file: the file's transform).
        legs: leg names in the paper's order, LF RF LH RH.
        leg_joints: per leg, its (HAA, HFE, KFE) joint names.
        arm_joints: the arm joint names, chain order (``arm_saa`` … ``arm_wfe`` for the HyArm).
        foot_frames: per leg, its foot frame name.
        ee_frame: end-effector frame name (where a payload is held).
        trunk_link, imu_link: link names.
        limits: per actuated joint name, its :class:`JointLimit`.
        home: joint name → angle of the ``home`` standing pose [rad].
        foot_radius: radius of the foot spheres [m].
        trunk_box: trunk collision box full extents [m].
        arm_links: the arm's link names.
        name: registry name of the robot (``hyq-hyarm``, ``b1-z1`` …).
        base, arm: registry names of the parts; base_title, arm_title: product names.
        arm_base_link: the link the mount fixes to the trunk.
        rated_payload_kg: the arm's rated payload [kg] (plant and estimator refuse more).
        actuators: ``{"legs": kind, "arm": kind}``, kind ``hydraulic`` or ``electric``.
        actuator_keys: the entries of the actuator data per group.
        source: where the description comes from.
        m_bar: the arm's documented M̄ of the time-delay controller [kg·m²] (eq. 17), or
            ``None``: derived from the model (:mod:`quadarm.control.tuning`).
        static_arm_pose: arm joint → angle [rad] of the robot's documented experiment-A pose
            (SAA: the centre of the swing; the others held), or empty: the experiment swings
            SAA from the home pose (hyq-hyarm: :data:`STATIC_ARM_POSE`).
        brace_point_m: the robot's documented brace point (x, y) [m] (hyq-hyarm:
            :data:`BRACE_POINT_M`), or ``None``: the brace experiment derives one.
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
    name: str = "hyq-hyarm"
    base: str = "hyq"
    arm: str = "hyarm"
    base_title: str = "IIT HyQ"
    arm_title: str = "IIT HyArm"
    arm_base_link: str = hyarm.BASE_LINK
    rated_payload_kg: float = 10.0
    actuators: dict[str, str] = field(
        default_factory=lambda: {"legs": "hydraulic", "arm": "hydraulic"}
    )
    actuator_keys: dict[str, str] = field(default_factory=lambda: {"legs": "hyq", "arm": "hyarm"})
    source: str = "HyQ: example-robot-data; HyArm: quadarm (hyarm-parameters.md)"
    m_bar: tuple[float, ...] | None = None
    static_arm_pose: dict[str, float] = field(default_factory=dict)
    brace_point_m: tuple[float, float] | None = None

    def __hash__(self) -> int:  # dict fields: hash by identity of the content that matters
        return hash((self.name, self.mount, self.urdf))

    def arm_range(self) -> tuple[np.ndarray, np.ndarray]:
        """The arm joints' lower and upper limits [rad], in :attr:`arm_joints` order."""
        lower = np.array([self.limits[j].lower for j in self.arm_joints])
        upper = np.array([self.limits[j].upper for j in self.arm_joints])
        return lower, upper

    @property
    def actuated_joints(self) -> tuple[str, ...]:
        """Legs (LF RF LH RH × HAA HFE KFE) then arm (chain order): the order of torque vectors."""
        legs = tuple(j for leg in self.legs for j in self.leg_joints[leg])
        return legs + self.arm_joints

    @property
    def n_legs(self) -> int:
        """Number of legs (4)."""
        return len(self.legs)

    @property
    def n_leg_joints(self) -> int:
        """Number of leg joints (12)."""
        return sum(len(self.leg_joints[leg]) for leg in self.legs)

    @property
    def n_arm(self) -> int:
        """Number of arm joints."""
        return len(self.arm_joints)

    @property
    def n_joints(self) -> int:
        return self.n_leg_joints + self.n_arm

    def write_urdf(self, path: Path) -> Path:
        """Write the composite URDF to ``path``."""
        path.write_text(self.urdf)
        return path


def limits_from_tree(robot: ET.Element) -> dict[str, JointLimit]:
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


def build_description(
    mount: str | Mount | None = None, robot: str = "hyq-hyarm"
) -> RobotDescription:
    """A robot by registry name (default HyQ + HyArm) on ``mount`` (a mount name, a file, a
    :class:`Mount`, or ``None`` for the robot's default)."""
    from quadarm.robots.registry import load_robot

    return load_robot(robot, mount)


def home_vector(desc: RobotDescription, names: tuple[str, ...]) -> np.ndarray:
    """Home angles for ``names`` in that order."""
    return np.array([desc.home[n] for n in names])
