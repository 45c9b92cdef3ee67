"""HyArm, the 6-DoF hydraulic arm: the project's own description, written from its public data.

Every joint rotates about its local z axis. The numbers are those of ``hyarm-parameters.md``
(joint frames; the paper's Table I for ranges and torques; link masses, CoMs and inertias).

Two conversions are made, both here so that they can be read and tested:

* For links 1–4 the published CoM (and inertia) is expressed in the frame of the *next* joint
  (SFE, HR, EFE, WR). It is mapped into the link's own frame with that joint's fixed origin:
  ``c_link = R_next · c_next + p_next`` and ``I_link = R_next · I_next · R_nextᵀ``.
* An inertia tensor that is not physically valid (not positive definite, or principal moments
  violating the triangle inequality) gets the smallest correction that makes it valid: the two
  smaller principal moments are raised equally until the triangle inequality holds with a margin
  of 1e-6 kg·m². :data:`INERTIA_CORRECTIONS` records which links were corrected.

URDF has no capsule primitive: each link carries a collision *cylinder* along its segment; the
MuJoCo plant turns them into capsules of the same radius and length (see :mod:`quadarm.sim.scene`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from quadarm.robots.urdf_xml import fmt, inertial, origin, rpy_to_matrix

PI = np.pi

#: Joint short names in chain order, as in the paper's Fig. 2.
ARM_JOINTS: tuple[str, ...] = ("saa", "sfe", "hr", "efe", "wr", "wfe")
#: Prefix of every arm element name in the composite description (joints are ``arm_saa`` …).
ARM_PREFIX = "arm_"


@dataclass(frozen=True)
class ArmJoint:
    """One HyArm joint: its fixed origin in the parent link and its Table I limits."""

    name: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    lower: float  # [rad]
    upper: float  # [rad]
    effort: float  # [Nm]
    velocity: float = 6.0  # [rad/s], not given by the paper; a hydraulic-arm typical value


@dataclass(frozen=True)
class ArmLink:
    """Published inertial data of the link after a joint (CoM and inertia in ``frame``)."""

    name: str
    mass: float  # [kg]
    com: tuple[float, float, float]  # [m]
    inertia: tuple[float, float, float, float, float, float]  # Ixx Iyy Izz Ixy Ixz Iyz [kg·m²]
    frame: str  # "next" (frame of the following joint) or "own"
    capsule_radius: float  # [m]


JOINTS: tuple[ArmJoint, ...] = (
    ArmJoint("saa", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), -1.57, 0.52, 126.0),
    ArmJoint("sfe", (0.0, 0.0, 0.178), (PI / 2, 0.0, 0.0), -0.74, 0.83, 120.0),
    ArmJoint("hr", (0.112, 0.0, 0.0), (0.0, PI / 2, 0.0), -1.598, 0.068, 120.0),
    ArmJoint("efe", (0.0, 0.0, 0.304), (0.0, -PI / 2, 0.0), 0.0, 2.21, 225.0),
    ArmJoint("wr", (0.112, 0.0, 0.0), (0.0, PI / 2, 0.0), -2.08, 1.57, 60.0),
    ArmJoint("wfe", (0.02075, 0.0, 0.184), (3 * PI / 4, -PI / 2, 3 * PI / 4), -0.52, 1.57, 100.0),
)

LINKS: tuple[ArmLink, ...] = (
    ArmLink(
        "shoulder_aa",
        2.688,
        (-0.000196, -0.000361, 0.003091),
        (0.004985, 0.007629, 0.004716, 0.000585, -0.000613, -0.000894),
        "next",
        0.055,
    ),
    ArmLink(
        "shoulder_fe",
        2.592,
        (-0.003832, -0.023382, 0.001166),
        (0.018197, 0.052659, 0.039003, -0.002752, -0.021739, 0.001261),
        "next",
        0.05,
    ),
    ArmLink(
        "humerus_r",
        2.327,
        (-0.025544, 0.006180, 0.002390),
        (0.010330, 0.030957, 0.023452, -0.000572, -0.013406, 0.000054),
        "next",
        0.045,
    ),
    ArmLink(
        "elbow_fe",
        1.742,
        (0.0, -0.005, -0.02),
        (0.081658, 0.004234, 0.081661, -0.002292, -0.000212, -0.002710),
        "next",
        0.04,
    ),
    ArmLink(
        "wrist_r",
        2.103,
        (0.0, 0.0, 0.0275),
        (0.019432, 0.029115, 0.011046, 0.001387, 0.012652, 0.001243),
        "own",
        0.035,
    ),
    ArmLink(
        "wrist_fe",
        1.547,
        (0.025, 0.0, 0.0),
        (0.010737, 0.003227, 0.009277, -0.000198, -0.000015, 0.000829),
        "own",
        0.03,
    ),
)

#: Fixed end-effector frame in the WFE link.
EE_XYZ = (0.03, 0.0, 0.0)
#: Name of the end-effector link (and Pinocchio frame).
EE_LINK = ARM_PREFIX + "ee"
#: Name of the arm's base link (the mount attaches it to the trunk).
BASE_LINK = ARM_PREFIX + "base"


def _tensor(i6: tuple[float, float, float, float, float, float]) -> np.ndarray:
    ixx, iyy, izz, ixy, ixz, iyz = i6
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def make_physical(inertia: np.ndarray, margin: float = 1e-6) -> tuple[np.ndarray, bool]:
    """Smallest correction making ``inertia`` a valid rigid-body inertia.

    Valid means: symmetric, principal moments λ > 0 and λ_i + λ_j ≥ λ_k + margin for all
    permutations (triangle inequality). The principal axes are kept; the two smaller moments
    are raised by the same amount, which is the least change of the trace that restores the
    inequality. Returns the tensor and whether it was changed.
    """
    sym = 0.5 * (inertia + inertia.T)
    lam, vec = np.linalg.eigh(sym)  # ascending
    lam = lam.copy()
    changed = False
    if lam[0] < margin:
        lam[0] = margin
        changed = True
    deficit = lam[2] + margin - (lam[0] + lam[1])
    if deficit > 0:
        lam[0] += deficit / 2
        lam[1] += deficit / 2
        changed = True
    if not changed:
        return sym, False
    return vec @ np.diag(lam) @ vec.T, True


@dataclass(frozen=True)
class LinkInertial:
    """Inertial data of one arm link in its own frame, ready for URDF."""

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    corrected: bool


def link_inertials() -> tuple[LinkInertial, ...]:
    """The six links' inertial data converted into their own frames (see module docstring)."""
    out = []
    for k, link in enumerate(LINKS):
        com = np.array(link.com)
        inertia = _tensor(link.inertia)
        if link.frame == "next":
            nxt = JOINTS[k + 1]
            rot = rpy_to_matrix(nxt.rpy)
            com = rot @ com + np.array(nxt.xyz)
            inertia = rot @ inertia @ rot.T
        inertia, corrected = make_physical(inertia)
        out.append(LinkInertial(link.name, link.mass, com, inertia, corrected))
    return tuple(out)


#: Links whose published inertia needed a correction (filled at import; see make_physical).
INERTIA_CORRECTIONS: tuple[str, ...] = tuple(li.name for li in link_inertials() if li.corrected)

#: The fixed-base HyArm's ``M̄`` of the time-delay controller [kg·m²] (SAA … WFE, eq. 17),
#: chosen without payload: see :data:`quadarm.control.tde.DEFAULT_M_BAR`, which is this value.
#: On HyQ the arm's M̄ is derived with payloads (:func:`quadarm.control.tuning.derived_m_bar`).
M_BAR: tuple[float, ...] = (0.47, 0.49, 0.047, 0.09, 0.014, 0.0056)
ARM_MASS_KG: float = float(sum(link.mass for link in LINKS))


def link_segment(k: int) -> tuple[np.ndarray, float]:
    """Vector from link k's origin to the next joint (or the end effector) and its length."""
    vec = np.array(JOINTS[k + 1].xyz) if k + 1 < len(JOINTS) else np.add(EE_XYZ, (0.03, 0, 0))
    return vec, float(np.linalg.norm(vec))


def _cylinder(link: ET.Element, vec: np.ndarray, radius: float) -> None:
    length = float(np.linalg.norm(vec))
    axis = vec / length
    # rotate local z onto the segment axis
    pitch = float(np.arccos(np.clip(axis[2], -1.0, 1.0)))
    yaw = float(np.arctan2(axis[1], axis[0]))
    col = ET.SubElement(link, "collision", name=link.get("name", "") + "_capsule")
    origin(col, vec / 2, (0.0, pitch, yaw))
    geom = ET.SubElement(col, "geometry")
    ET.SubElement(geom, "cylinder", radius=repr(radius), length=repr(length))


def add_arm(
    robot: ET.Element,
    parent_link: str,
    mount_xyz: tuple[float, float, float],
    mount_rpy: tuple[float, float, float],
) -> None:
    """Append the HyArm links and joints to a URDF ``<robot>``, base fixed to ``parent_link``."""
    base = ET.SubElement(robot, "link", name=BASE_LINK)
    del base  # massless frame: the arm's first moving link is shoulder_aa
    mount = ET.SubElement(robot, "joint", name=ARM_PREFIX + "mount", type="fixed")
    origin(mount, mount_xyz, mount_rpy)
    ET.SubElement(mount, "parent", link=parent_link)
    ET.SubElement(mount, "child", link=BASE_LINK)

    parent = BASE_LINK
    for k, (joint, li) in enumerate(zip(JOINTS, link_inertials(), strict=True)):
        child = ARM_PREFIX + li.name
        link = ET.SubElement(robot, "link", name=child)
        inertial(link, li.mass, li.com, li.inertia)
        vec, _ = link_segment(k)
        _cylinder(link, vec, LINKS[k].capsule_radius)
        j = ET.SubElement(robot, "joint", name=ARM_PREFIX + joint.name, type="revolute")
        origin(j, joint.xyz, joint.rpy)
        ET.SubElement(j, "parent", link=parent)
        ET.SubElement(j, "child", link=child)
        ET.SubElement(j, "axis", xyz=fmt((0, 0, 1)))
        ET.SubElement(
            j,
            "limit",
            lower=repr(joint.lower),
            upper=repr(joint.upper),
            effort=repr(joint.effort),
            velocity=repr(joint.velocity),
        )
        parent = child

    ee = ET.SubElement(robot, "link", name=EE_LINK)
    del ee
    fixed = ET.SubElement(robot, "joint", name=ARM_PREFIX + "ee_joint", type="fixed")
    origin(fixed, EE_XYZ, (0.0, 0.0, 0.0))
    ET.SubElement(fixed, "parent", link=parent)
    ET.SubElement(fixed, "child", link=EE_LINK)


def arm_urdf(name: str = "hyarm") -> str:
    """The arm alone as a fixed-base URDF (its base link is the root)."""
    robot = ET.Element("robot", name=name)
    ET.SubElement(robot, "link", name="world_mount")
    add_arm(robot, "world_mount", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    ET.indent(robot)
    return ET.tostring(robot, encoding="unicode")
