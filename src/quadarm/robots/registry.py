"""Robots by name: the registry behind ``--robot``.

Names:

* ``hyq-hyarm`` (default): IIT's HyQ with the HyArm, the paper's robot (its numbers unchanged);
* ``b1-z1``: Unitree B1 with the Z1 arm (``b1-z1.urdf`` of example-robot-data);
* ``anymal-kinova``: ANYmal B with a Kinova Jaco² (``anymal-kinova.urdf`` of example-robot-data);
* ``BASE+ARM``: any base of :data:`~quadarm.robots.parts.BASES` with any arm of
  :data:`~quadarm.robots.parts.ARMS` (e.g. ``go2+z1``, ``b1+panda``), on the base's default
  mount (front of the trunk, on top) or ``--mount``;
* a base alone (``go2``, ``b1`` …): no arm; it stands and walks (the arm experiments refuse);
* a robot file (``.toml``, :mod:`quadarm.robots.robot_file`).

A robot whose legs cannot hold it up with the arm's rated payload is refused, naming the joint
and the fraction of its torque limit it would need.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError, DescriptionError, UnknownNameError
from quadarm.robots import derive, hyarm
from quadarm.robots.compose import Composed, compose, from_file
from quadarm.robots.description import (
    BRACE_POINT_M,
    HOME_ARM,
    HOME_LEG,
    STATIC_ARM_POSE,
    RobotDescription,
    limits_from_tree,
)
from quadarm.robots.mounts import MOUNTS, Mount, check_placement, get_mount, load_mount
from quadarm.robots.parts import ARMS, BASES, LEGS, NO_ARM, ArmSpec, BaseSpec

DEFAULT_ROBOT = "hyq-hyarm"
#: The robot of the paper: its values and goals apply to it only.
PAPER_ROBOT = DEFAULT_ROBOT
#: Largest fraction of a leg joint's torque limit that standing with the rated payload may
#: need; above it the robot is refused (it could not balance or walk).
STAND_TORQUE_LIMIT = 0.9
#: Least distance [m] of the CoM inside the feet's support polygon, standing at home with the
#: rated payload: the stability margin experiment D's goals ask of the crawl. Below it the
#: robot is refused: the Panda (17.5 kg) puts the CoM of a Go1, an A1 or a Go2 0.025–0.049 m
#: outside its feet, and those robots fell in every experiment that moves the arm (the Go1
#: and the A1 standing still too).
STAND_MARGIN_M = 0.02


@dataclass(frozen=True)
class RobotEntry:
    """A built-in robot: its parts and, for robots shipped as one file, that file."""

    name: str
    base: str
    arm: str | None
    description: str
    urdf: str = ""  # a composite file of example-robot-data; "" = composed by quadarm
    default_mount: str = ""  # "" = the base's front-top mount
    home: dict[str, float] = field(default_factory=dict)
    static_arm_pose: dict[str, float] = field(default_factory=dict)  # experiment A's, if any
    brace_point_m: tuple[float, float] | None = None  # the brace experiment's, if documented


def _hyq_home() -> dict[str, float]:
    home: dict[str, float] = {}
    for leg in LEGS:
        values = HOME_LEG["front" if leg.endswith("F") else "hind"]
        home.update(dict(zip(BASES["hyq"].leg_joints[leg], values, strict=True)))
    home.update({hyarm.ARM_PREFIX + k: v for k, v in HOME_ARM.items()})
    return home


BUILTIN: dict[str, RobotEntry] = {
    e.name: e
    for e in (
        RobotEntry(
            "hyq-hyarm",
            "hyq",
            "hyarm",
            "the paper's robot: IIT HyQ with the 6-DoF hydraulic HyArm (elbow-up)",
            default_mount="elbow-up",
            home=_hyq_home(),
            static_arm_pose={hyarm.ARM_PREFIX + k: v for k, v in STATIC_ARM_POSE.items()},
            brace_point_m=BRACE_POINT_M,
        ),
        RobotEntry(
            "b1-z1",
            "b1",
            "z1",
            "Unitree B1 with the Z1 arm (example-robot-data's b1-z1.urdf)",
            urdf="b1_description/urdf/b1-z1.urdf",
        ),
        RobotEntry(
            "anymal-kinova",
            "anymal",
            "kinova",
            "ANYmal B with a Kinova Jaco² (example-robot-data's anymal-kinova.urdf)",
            urdf="anymal_b_simple_description/robots/anymal-kinova.urdf",
        ),
    )
}


#: Compositions that are tested like the built-ins (see :func:`registry_robots`).
TESTED_COMPOSITIONS: tuple[str, ...] = ("go2+z1",)
#: Bases alone (no arm) that are tested like the built-ins: they stand and walk.
TESTED_BASES: tuple[str, ...] = ("go2",)


def registry_robots() -> list[str]:
    """The robots every registry-wide check runs on: built-ins, tested compositions and
    tested bases alone."""
    return list(BUILTIN) + list(TESTED_COMPOSITIONS) + list(TESTED_BASES)


def robot_names() -> list[str]:
    """Every robot name: the built-ins, every BASE+ARM composition, then the bases alone."""
    comps = [f"{b}+{a}" for b in BASES for a in ARMS]
    return list(BUILTIN) + [c for c in comps if c != "hyq+hyarm"] + list(BASES)


def _valid_names() -> str:
    return (
        f"{', '.join(BUILTIN)}, BASE+ARM with BASE in {', '.join(BASES)} and ARM in "
        f"{', '.join(ARMS)}, a BASE alone, or a robot .toml file"
    )


def resolve(name: str) -> RobotEntry:
    """The entry of a robot name (a built-in, a composition or a base alone)."""
    if name in BUILTIN:
        return BUILTIN[name]
    if name in BASES:
        return RobotEntry(name, name, None, f"{BASES[name].title} without an arm")
    if "+" in name:
        base, _, arm = name.partition("+")
        if base in BASES and arm in ARMS:
            if (base, arm) == ("hyq", "hyarm"):
                return BUILTIN["hyq-hyarm"]
            return RobotEntry(name, base, arm, f"{BASES[base].title} + {ARMS[arm].title}")
        bad = base if base not in BASES else arm
        kind = "base" if base not in BASES else "arm"
        valid = BASES if kind == "base" else ARMS
        raise UnknownNameError(
            f"unknown {kind} {bad!r} in robot {name!r}; valid {kind}s: {', '.join(valid)}"
        )
    raise UnknownNameError(f"unknown robot {name!r}; valid: {_valid_names()}")


def _mount_for(entry: RobotEntry, base: BaseSpec, arm: ArmSpec, mount: str | Mount | None) -> Mount:
    if isinstance(mount, Mount):
        return mount
    if mount is None or mount == "":
        mount = entry.default_mount or "front-top"
    if mount == "front-top":
        rpy = MOUNTS["elbow-up"].rpy if arm.name == "hyarm" else arm.mount_rpy
        return Mount("front-top", base.mount_xyz, rpy, "front of the trunk, on top")
    if arm.name == "hyarm" and base.name == "hyq":
        return get_mount(mount)
    path = Path(mount)
    if path.suffix in (".toml", ".json"):
        if not path.exists():
            raise ConfigError(f"mount file {mount!r} is missing")
        return load_mount(path)
    valid = "front-top" + (", " + ", ".join(MOUNTS) if arm.name == "hyarm" else "")
    raise UnknownNameError(f"unknown mount {mount!r} for {entry.name}; valid: {valid} or a file")


def load_robot(name: str = DEFAULT_ROBOT, mount: str | Mount | None = None) -> RobotDescription:
    """The description of a robot by name or robot file, on ``mount``."""
    if name.endswith(".toml"):
        from quadarm.robots.robot_file import load_robot_file

        return load_robot_file(Path(name), mount)
    entry = resolve(name)
    base = BASES[entry.base]
    arm = NO_ARM if entry.arm is None else ARMS[entry.arm]
    if entry.arm is None:
        if mount not in (None, ""):
            raise ConfigError(f"robot {name!r} has no arm to mount; --mount applies to arms")
        return _build(entry, Mount("none", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), "no arm"))
    if entry.urdf:
        if mount not in (None, ""):
            raise ConfigError(
                f"robot {name!r} comes as one file with its arm mounted; --mount applies to "
                f"compositions (e.g. {entry.base}+{entry.arm})"
            )
        return _build_file(entry)
    return _build(entry, _mount_for(entry, base, arm, mount))


_CACHE: dict[tuple[str, Mount | None], RobotDescription] = {}


def _build_file(entry: RobotEntry) -> RobotDescription:
    key = (entry.name, None)
    if key in _CACHE:
        return _CACHE[key]
    base, arm = BASES[entry.base], ARMS[entry.arm or ""]
    comp = from_file(entry.urdf, base, arm, entry.name)
    mount = _file_mount(comp)
    _CACHE[key] = finish(
        entry.name, comp, base, arm, mount, dict(entry.home), {},
        static_arm_pose=entry.static_arm_pose, brace_point_m=entry.brace_point_m,
    )  # fmt: skip
    return _CACHE[key]


def _build(entry: RobotEntry, mount: Mount) -> RobotDescription:
    key = (entry.name, mount)
    if key not in _CACHE:
        base = BASES[entry.base]
        arm = NO_ARM if entry.arm is None else ARMS[entry.arm]
        comp = compose(base, arm, mount)
        _CACHE[key] = finish(
            entry.name, comp, base, arm, mount, dict(entry.home), {},
            static_arm_pose=entry.static_arm_pose, brace_point_m=entry.brace_point_m,
        )  # fmt: skip
    return _CACHE[key]


def _file_mount(comp: Composed) -> Mount:
    import pinocchio as pin

    from quadarm.robots.urdf_xml import matrix_to_rpy

    urdf = _to_text(comp)
    m = pin.buildModelFromXML(urdf)
    d = m.createData()
    pin.framesForwardKinematics(m, d, pin.neutral(m))
    T = d.oMf[m.getFrameId(comp.arm_base_link)]
    xyz = tuple(float(v) for v in T.translation)
    rpy = tuple(float(v) for v in matrix_to_rpy(T.rotation))
    return Mount("file", xyz, rpy, "as mounted in the robot's file")  # type: ignore[arg-type]


def _to_text(comp: Composed) -> str:
    import xml.etree.ElementTree as ET

    ET.indent(comp.tree)
    return '<?xml version="1.0"?>\n' + ET.tostring(comp.tree, encoding="unicode")


def finish(
    name: str,
    comp: Composed,
    base: BaseSpec,
    arm: ArmSpec,
    mount: Mount,
    home: dict[str, float],
    overrides: dict[str, Any],
    seed_legs: dict[str, float] | None = None,
    static_arm_pose: dict[str, float] | None = None,
    brace_point_m: tuple[float, float] | None = None,
) -> RobotDescription:
    """Derive what the entry does not give (home pose, rating) and validate the robot;
    ``static_arm_pose``: the robot's documented experiment-A arm pose (none: home);
    ``brace_point_m``: its documented brace point (none: the brace derives one)."""
    if arm.joints:
        check_placement(mount, comp.trunk_box, name)  # the arm base on the trunk, not in it
    comp.tree.set("name", name.replace("+", "_").replace("-", "_"))
    urdf = _to_text(comp)
    legs = LEGS
    leg_joint_names = [j for leg in legs for j in comp.leg_joints[leg]]
    if not all(j in home for j in leg_joint_names):
        seed = derive.srdf_state(base.srdf, base.standing_state) if base.srdf else {}
        seed.update(seed_legs or {})
        home.update(derive.standing_legs(urdf, legs, comp.leg_joints, comp.feet, seed))
    if arm.name == "hyarm" and not all(j in home for j in comp.arm_joints):
        home.update({hyarm.ARM_PREFIX + k: v for k, v in HOME_ARM.items()})
    if not all(j in home for j in comp.arm_joints):
        seed_arm = None
        if arm.home_state is not None:
            raw = derive.srdf_state(*arm.home_state)
            names = {j.removeprefix("arm_"): j for j in comp.arm_joints}
            seed_arm = {names.get(k, k): v for k, v in raw.items()}
        home.update(
            derive.arm_home(
                urdf,
                home,
                comp.arm_joints,
                comp.arm_base_link,
                comp.ee_frame,
                seed_arm,
                payload_kg=float(overrides.get("rated_payload_kg", arm.rated_payload_kg)),
            )
        )
    rated = float(overrides.get("rated_payload_kg", arm.rated_payload_kg))
    desc = RobotDescription(
        urdf=urdf,
        mount=mount,
        legs=legs,
        leg_joints=dict(comp.leg_joints),
        arm_joints=comp.arm_joints,
        foot_frames=dict(comp.feet),
        ee_frame=comp.ee_frame,
        trunk_link=comp.trunk_link,
        imu_link=comp.imu_link,
        limits=limits_from_tree(comp.tree),
        home=home,
        foot_radius=comp.foot_radius,
        trunk_box=comp.trunk_box,
        arm_links=comp.arm_links,
        name=name,
        base=base.name,
        arm=arm.name,
        base_title=base.title,
        arm_title=arm.title,
        arm_base_link=comp.arm_base_link,
        rated_payload_kg=rated,
        m_bar=arm.m_bar,
        static_arm_pose=dict(static_arm_pose or {}),
        brace_point_m=brace_point_m,
        actuators={"legs": base.actuator, "arm": arm.actuator if arm.joints else "none"},
        actuator_keys={
            "legs": base.actuator_key,
            "arm": arm.actuator_key if arm.joints else base.actuator_key,
        },
        source=f"{base.title}: {base.source}; {arm.title}: "
        + ("quadarm (hyarm-parameters.md)" if arm.name == "hyarm" else "example-robot-data"),
    )
    check_can_stand(desc)
    return desc


def check_can_stand(desc: RobotDescription) -> None:
    """Refuse a robot whose legs cannot hold it with the rated payload at home, or whose CoM
    then lies less than :data:`STAND_MARGIN_M` inside its feet's support polygon (one line;
    the torques are checked first)."""
    from quadarm.robots.statics import standing_com_margin, standing_torque_ratios

    ratios = standing_torque_ratios(desc, desc.rated_payload_kg)
    worst = max(ratios, key=lambda k: ratios[k])
    if ratios[worst] > STAND_TORQUE_LIMIT:
        raise DescriptionError(
            f"robot {desc.name!r}: the {desc.arm_title} with its {desc.rated_payload_kg:g} kg "
            f"rated payload is too heavy for the {desc.base_title}: joint {worst} would need "
            f"{ratios[worst]:.0%} of its torque limit to stand; valid: ≤ "
            f"{STAND_TORQUE_LIMIT:.0%} (a lighter arm, or rated_payload_kg in a robot file)"
        )
    margin = standing_com_margin(desc, desc.rated_payload_kg)
    if margin < STAND_MARGIN_M:
        where = f"{-margin:.3f} m outside" if margin < 0 else f"only {margin:.3f} m inside"
        raise DescriptionError(
            f"robot {desc.name!r}: with the {desc.arm_title} at home and its "
            f"{desc.rated_payload_kg:g} kg rated payload the CoM lies {where} the "
            f"{desc.base_title}'s feet; valid: ≥ {STAND_MARGIN_M:g} m inside (a lighter arm, "
            "or rated_payload_kg in a robot file)"
        )


def robot_info(name: str) -> dict[str, Any]:
    """The registry row of a robot (``quadarm robots``): parts, mass, joints, rating."""
    desc = load_robot(name)
    from quadarm.model.robot_model import RobotModel

    robot = RobotModel(desc)
    return {
        "name": name,
        "base": desc.base,
        "arm": desc.arm,
        "total_mass_kg": robot.total_mass,
        "n_legs": desc.n_legs,
        "arm_dof": desc.n_arm,
        "rated_payload_kg": desc.rated_payload_kg,
        "actuator": desc.actuators["legs"],
        "arm_actuator": desc.actuators["arm"],
        "source": desc.source,
    }
