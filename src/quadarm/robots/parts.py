"""The parts quadarm composes: quadruped bases and arms, as data.

Each base and arm is one :class:`BaseSpec` / :class:`ArmSpec` entry: which file of
``example-robot-data`` it comes from, which of its names play which role (legs LF RF LH RH with
HAA HFE KFE joints, feet, trunk; arm joints in chain order, the tool point), its actuators and
its published payload. Everything else (standing pose, arm home, gains, gait, thresholds) is
derived from the model (:mod:`quadarm.robots.derive`). Adding a part is adding an entry here or
writing a robot file (:mod:`quadarm.robots.robot_file`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

LEGS: tuple[str, ...] = ("LF", "RF", "LH", "RH")
#: Unitree's leg names in quadarm's order LF RF LH RH.
_UNITREE = {"LF": "FL", "RF": "FR", "LH": "RL", "RH": "RR"}


@dataclass(frozen=True)
class BaseSpec:
    """A quadruped base.

    Attributes:
        name: registry name (``b1``, ``go2`` …).
        title: the robot's product name.
        urdf: path below example-robot-data's ``robots/``.
        srdf, standing_state: the SRDF and its ``group_state`` whose leg angles seed the
            standing pose (the standing pose itself comes from leg IK, see ``derive``).
        trunk_link: the link carrying the free joint (after a massless root is dropped).
        leg_joints: per leg (LF RF LH RH), its (HAA, HFE, KFE) joint names in the file.
        feet: per leg, the foot link.
        foot_radius: foot sphere radius [m], used where the file's foot has no sphere.
        trunk_box: trunk collision box (full extents, m), used where the file has none.
        imu_link: the IMU's link ("" = the trunk).
        actuator: ``hydraulic`` or ``electric``; actuator_key: the entry of the actuator data.
        mount_xyz: default arm mount (front of the trunk, on top) in the trunk frame [m].
        source: where the description comes from.
    """

    name: str
    title: str
    urdf: str
    srdf: str
    standing_state: str
    trunk_link: str
    leg_joints: dict[str, tuple[str, str, str]]
    feet: dict[str, str]
    foot_radius: float
    trunk_box: tuple[float, float, float]
    mount_xyz: tuple[float, float, float]
    actuator: str = "electric"
    actuator_key: str = ""
    imu_link: str = ""
    source: str = "example-robot-data"


def _unitree(
    name: str,
    title: str,
    folder: str,
    foot_radius: float,
    trunk_box: tuple[float, float, float],
    mount_xyz: tuple[float, float, float],
    srdf: str | None = None,
    trunk: str = "trunk",
) -> BaseSpec:
    return BaseSpec(
        name=name,
        title=title,
        urdf=f"{folder}/urdf/{name}.urdf",
        srdf=srdf or f"{folder}/srdf/{name}.srdf",
        standing_state="standing",
        trunk_link=trunk,
        leg_joints={
            leg: (f"{u}_hip_joint", f"{u}_thigh_joint", f"{u}_calf_joint")
            for leg, u in _UNITREE.items()
        },
        feet={leg: f"{u}_foot" for leg, u in _UNITREE.items()},
        foot_radius=foot_radius,
        trunk_box=trunk_box,
        mount_xyz=mount_xyz,
        actuator_key=name,
    )


def _anymal(name: str, folder: str, urdf: str, srdf: str, box, mount) -> BaseSpec:  # type: ignore[no-untyped-def]
    return BaseSpec(
        name=name,
        title="ANYmal B" if name == "anymal" else "ANYmal C",
        urdf=f"{folder}/{urdf}",
        srdf=f"{folder}/{srdf}",
        standing_state="standing",
        trunk_link="base",
        leg_joints={leg: (f"{leg}_HAA", f"{leg}_HFE", f"{leg}_KFE") for leg in LEGS},
        feet={leg: f"{leg}_FOOT" for leg in LEGS},
        foot_radius=0.031,
        trunk_box=box,
        mount_xyz=mount,
        actuator_key=name,
    )


BASES: dict[str, BaseSpec] = {
    b.name: b
    for b in (
        BaseSpec(
            name="hyq",
            title="IIT HyQ",
            urdf="hyq_description/robots/hyq_no_sensors.urdf",
            srdf="hyq_description/srdf/hyq.srdf",
            standing_state="standing",
            trunk_link="trunk",
            leg_joints={
                leg: tuple(f"{leg.lower()}_{j}_joint" for j in ("haa", "hfe", "kfe"))  # type: ignore[misc]
                for leg in LEGS
            },
            feet={leg: f"{leg.lower()}_foot" for leg in LEGS},
            foot_radius=0.02175,
            trunk_box=(0.93, 0.36, 0.20),
            mount_xyz=(0.55, 0.0, 0.0),
            actuator="hydraulic",
            actuator_key="hyq",
            imu_link="trunk_imu",
        ),
        # Unitree: trunk boxes of the files (B1) or of Unitree's published descriptions (Go2,
        # Go1, A1: their files' trunk collision is a mesh or a box of these extents); arm
        # mount on the top plate, 60 % of the way to the front edge.
        _unitree(
            "b1", "Unitree B1", "b1_description", 0.04, (0.647, 0.3, 0.15), (0.2, 0.0, 0.075)
        ),
        _unitree(
            "go2", "Unitree Go2", "go2_description", 0.022, (0.3762, 0.0935, 0.114),
            (0.12, 0.0, 0.057), trunk="base",
        ),
        _unitree(
            "go1", "Unitree Go1", "go1_description", 0.02, (0.3762, 0.0935, 0.114),
            (0.12, 0.0, 0.057),
        ),
        _unitree(
            "a1", "Unitree A1", "a1_description", 0.02, (0.267, 0.194, 0.114),
            (0.09, 0.0, 0.057), srdf="a1_description/srdf/a1.srdf",
        ),
        _anymal(
            "anymal", "anymal_b_simple_description", "robots/anymal.urdf", "srdf/anymal.srdf",
            (0.531, 0.27, 0.24), (0.2, 0.0, 0.12),
        ),
        _anymal(
            "anymal_c", "anymal_c_simple_description", "urdf/anymal.urdf", "srdf/anymal.srdf",
            (0.58, 0.27, 0.22), (0.2, 0.0, 0.11),
        ),
    )
}  # fmt: skip


@dataclass(frozen=True)
class ArmSpec:
    """An arm.

    Attributes:
        name: registry name (``z1``, ``kinova`` …).
        title: the arm's product name.
        urdf: path below example-robot-data's ``robots/`` ("" for the HyArm, written by quadarm).
        base_link: the arm's first link (fixed to the trunk by the mount).
        joints: arm joint names in chain order (the joints quadarm controls); every other
            movable joint of the file (gripper, fingers) is held fixed.
        tool_link, tool_xyz: the end-effector frame quadarm adds, offset from ``tool_link`` [m]
            (where a payload is held).
        rated_payload_kg: the maker's published payload [kg]; payload_source: where from.
        mount_rpy: orientation of the arm base on the trunk [rad] (upright by default).
        actuator, actuator_key: as for bases.
    """

    name: str
    title: str
    urdf: str
    base_link: str
    joints: tuple[str, ...]
    tool_link: str
    tool_xyz: tuple[float, float, float]
    rated_payload_kg: float
    payload_source: str
    mount_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    actuator: str = "electric"
    actuator_key: str = ""
    home_state: tuple[str, str] | None = None  # (srdf, group_state) seeding the arm home
    m_bar: tuple[float, ...] | None = None  # a documented M̄ (eq. 17); None: derived
    extra: dict[str, str] = field(default_factory=dict)


#: The "arm" of a base alone (``--robot go2``): no joints, the trunk as the hand frame.
NO_ARM = ArmSpec(
    name="none",
    title="no arm",
    urdf="",
    base_link="",
    joints=(),
    tool_link="",
    tool_xyz=(0.0, 0.0, 0.0),
    rated_payload_kg=0.0,
    payload_source="no arm",
)

ARMS: dict[str, ArmSpec] = {
    a.name: a
    for a in (
        ArmSpec(
            name="hyarm",
            title="IIT HyArm",
            urdf="",
            base_link="arm_base",
            joints=tuple("arm_" + j for j in ("saa", "sfe", "hr", "efe", "wr", "wfe")),
            tool_link="arm_wrist_fe",
            tool_xyz=(0.03, 0.0, 0.0),
            rated_payload_kg=10.0,
            payload_source="the paper, Section III-B (10 kg rated payload)",
            # M̄ derived like every arm's (control/tuning.derived_m_bar); hyarm.M_BAR is the
            # fixed-base arm's value over its whole range, TdeConfig's default
            actuator="hydraulic",
            actuator_key="hyarm",
        ),
        ArmSpec(
            name="z1",
            title="Unitree Z1",
            urdf="z1_description/urdf/z1.urdf",
            base_link="link00",
            joints=tuple(f"joint{k}" for k in range(1, 7)),
            tool_link="gripperStator",
            tool_xyz=(0.1, 0.0, 0.0),
            rated_payload_kg=2.0,
            payload_source="Unitree Z1 Air specification (rated payload 2 kg)",
            actuator_key="z1",
            home_state=("z1_description/srdf/z1.srdf", "arm_up"),
        ),
        ArmSpec(
            name="kinova",
            title="Kinova Jaco² (6-DoF, 2 fingers)",
            urdf="kinova_description/robots/kinova.urdf",
            base_link="j2s6s200_link_base",
            joints=tuple(f"j2s6s200_joint_{k}" for k in range(1, 7)),
            tool_link="j2s6s200_end_effector",
            tool_xyz=(0.0, 0.0, 0.0),
            rated_payload_kg=1.6,
            payload_source="Kinova Jaco² 6-DoF specification (1.6 kg at full reach)",
            actuator_key="kinova",
            home_state=("kinova_description/srdf/kinova.srdf", "arm_up"),
        ),
        ArmSpec(
            name="panda",
            title="Franka Emika Panda",
            urdf="panda_description/urdf/panda.urdf",
            base_link="panda_link0",
            joints=tuple(f"panda_joint{k}" for k in range(1, 8)),
            tool_link="panda_link8",
            tool_xyz=(0.0, 0.0, 0.1034),
            rated_payload_kg=3.0,
            payload_source="Franka Emika Panda datasheet (payload 3 kg)",
            actuator_key="panda",
            home_state=("panda_description/srdf/panda.srdf", "default"),
        ),
        ArmSpec(
            name="ur5",
            title="Universal Robots UR5",
            urdf="ur_description/urdf/ur5_robot.urdf",
            base_link="base_link",
            joints=(
                "shoulder_pan_joint",
                "shoulder_lift_joint",
                "elbow_joint",
                "wrist_1_joint",
                "wrist_2_joint",
                "wrist_3_joint",
            ),
            tool_link="wrist_3_link",
            tool_xyz=(0.0, 0.0823, 0.0),
            rated_payload_kg=5.0,
            payload_source="Universal Robots UR5 specification (payload 5 kg)",
            actuator_key="ur5",
        ),
    )
}
