"""Compose a quadruped base and an arm into one prepared URDF tree.

HyQ and the HyArm keep their own preparation (:mod:`quadarm.robots.hyq`,
:mod:`quadarm.robots.hyarm`); every other part goes through the generic steps of
:mod:`quadarm.robots.urdf_prep`. Arm links and joints of composed robots are prefixed
``arm_``; the arm base is fixed to the trunk by the ``arm_mount`` joint; ``arm_ee`` is the
end-effector frame (where a payload is held).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from quadarm.errors import DescriptionError
from quadarm.robots import hyarm, hyq
from quadarm.robots import urdf_prep as up
from quadarm.robots.erd import erd_file
from quadarm.robots.mounts import Mount
from quadarm.robots.parts import LEGS, ArmSpec, BaseSpec
from quadarm.robots.urdf_xml import origin

ARM_PREFIX = "arm_"
EE_FRAME = "arm_ee"


@dataclass(frozen=True)
class Composed:
    """A prepared tree and the names that give it meaning."""

    tree: ET.Element
    trunk_link: str
    imu_link: str
    leg_joints: dict[str, tuple[str, ...]]
    feet: dict[str, str]
    foot_radius: float
    trunk_box: tuple[float, float, float]
    arm_joints: tuple[str, ...]
    arm_base_link: str
    ee_frame: str
    arm_links: tuple[str, ...]


BaseParts = tuple[ET.Element, float, tuple[float, float, float], dict[str, str]]


def base_tree(spec: BaseSpec) -> BaseParts:
    """The base's prepared tree, its foot radius, trunk box and foot frames."""
    if spec.name == "hyq":
        return hyq.load_hyq_tree(), hyq.FOOT_RADIUS, hyq.TRUNK_BOX, dict(spec.feet)
    return prepare_base(up.parse(erd_file(spec.urdf)), spec)


def prepare_base(robot: ET.Element, spec: BaseSpec) -> BaseParts:
    """Generic preparation of a base; a foot sphere off its link's origin gets a frame at its
    centre (``<foot>_centre``), which becomes the foot frame (point contacts at the centre)."""
    up.strip(robot)
    up.remove_visuals(robot)
    up.continuous_to_revolute(robot)
    root = up.reroot(robot)
    if root != spec.trunk_link:
        raise DescriptionError(
            f"base {spec.name!r}: the root link is {root!r}, expected {spec.trunk_link!r}"
        )
    up.merge_fixed_inertials(robot, root)
    links = up.links(robot)
    radius = spec.foot_radius
    feet = dict(spec.feet)
    for leg in LEGS:
        foot = links.get(spec.feet[leg])
        if foot is None:
            raise DescriptionError(f"base {spec.name!r}: foot link {spec.feet[leg]!r} is missing")
        found = up.sphere(foot)
        if found is None:
            up.remove_collisions(foot)
            up.add_sphere(foot, spec.foot_radius, foot.get("name", "") + "_sphere")
        else:
            radius, centre = found
            if float(abs(centre).max()) > 1e-9:
                feet[leg] = spec.feet[leg] + "_centre"
                up.add_frame(robot, spec.feet[leg], feet[leg], centre)
    trunk = links[root]
    box = up.box_size(trunk)
    if box is None:
        up.remove_collisions(trunk)
        up.add_box(trunk, spec.trunk_box, "trunk_box")
        box = spec.trunk_box
    return robot, radius, box, feet


def attach_arm(robot: ET.Element, trunk: str, arm: ArmSpec, mount: Mount) -> tuple[str, ...]:
    """Append the arm to the base tree; returns the arm's link names."""
    before = set(up.links(robot))
    if arm.name == "hyarm":
        hyarm.add_arm(robot, trunk, mount.xyz, mount.rpy)
    else:
        tree = up.parse(erd_file(arm.urdf))
        up.strip(tree)
        up.remove_visuals(tree)
        up.continuous_to_revolute(tree)
        _cut_above(tree, arm.base_link)
        up.lock_all_but(tree, arm.joints)
        up.prefix(tree, ARM_PREFIX)
        for el in list(tree):
            if el.tag in ("link", "joint"):
                robot.append(el)
        j = ET.SubElement(robot, "joint", name=ARM_PREFIX + "mount", type="fixed")
        origin(j, mount.xyz, mount.rpy)
        ET.SubElement(j, "parent", link=trunk)
        ET.SubElement(j, "child", link=ARM_PREFIX + arm.base_link)
        up.add_frame(robot, ARM_PREFIX + arm.tool_link, EE_FRAME, arm.tool_xyz)
    return tuple(n for n in up.links(robot) if n not in before)


def _cut_above(tree: ET.Element, base_link: str) -> None:
    """Remove the links and joints above ``base_link`` (a ``world`` root and its joint)."""
    links = up.links(tree)
    if base_link not in links:
        raise DescriptionError(f"arm base link {base_link!r} is not in {tree.get('name')!r}")
    for j in list(tree.findall("joint")):
        child = j.find("child")
        if child is not None and child.get("link") == base_link:
            parent = j.find("parent")
            tree.remove(j)
            if parent is not None:
                name = parent.get("link", "")
                rest = [x for x in tree.findall("joint") if x.find("parent").get("link") == name]  # type: ignore[union-attr]
                if not rest and name in links:
                    tree.remove(links[name])
    up.root_link(tree)  # exactly one root now


def compose(base: BaseSpec, arm: ArmSpec | None, mount: Mount | None) -> Composed:
    """Base + arm on ``mount`` → one tree with its names."""
    robot, radius, box, feet = base_tree(base)
    trunk = base.trunk_link
    arm_links: tuple[str, ...] = ()
    arm_joints: tuple[str, ...] = ()
    arm_base = ""
    ee = trunk  # a base alone: the trunk is the frame a payload would sit at
    arm_base = trunk
    if arm is not None and arm.joints:
        if mount is None:
            raise DescriptionError("an arm needs a mount")
        arm_links = attach_arm(robot, trunk, arm, mount)
        if arm.name == "hyarm":
            arm_joints, arm_base, ee = arm.joints, hyarm.BASE_LINK, hyarm.EE_LINK
        else:
            arm_joints = tuple(ARM_PREFIX + j for j in arm.joints)
            arm_base, ee = ARM_PREFIX + arm.base_link, EE_FRAME
    keep = [j for leg in LEGS for j in base.leg_joints[leg]] + list(arm_joints)
    up.lock_all_but(robot, keep)
    up.fuse_impossible_inertials(robot)
    return Composed(
        tree=robot,
        trunk_link=trunk,
        imu_link=base.imu_link or trunk,
        leg_joints={leg: base.leg_joints[leg] for leg in LEGS},
        feet=feet,
        foot_radius=radius,
        trunk_box=box,
        arm_joints=arm_joints,
        arm_base_link=arm_base,
        ee_frame=ee,
        arm_links=arm_links,
    )


def from_file(urdf: str, base: BaseSpec, arm: ArmSpec, name: str) -> Composed:
    """A composite URDF shipped by example-robot-data (the arm's names unprefixed)."""
    robot = up.parse(erd_file(urdf))
    robot, radius, box, feet = prepare_base(robot, base)
    before_arm = _links_below(robot, arm.base_link)
    up.lock_all_but(robot, [j for leg in LEGS for j in base.leg_joints[leg]] + list(arm.joints))
    up.fuse_impossible_inertials(robot)
    up.add_frame(robot, arm.tool_link, EE_FRAME, arm.tool_xyz)
    return Composed(
        tree=robot,
        trunk_link=base.trunk_link,
        imu_link=base.imu_link or base.trunk_link,
        leg_joints={leg: base.leg_joints[leg] for leg in LEGS},
        feet=feet,
        foot_radius=radius,
        trunk_box=box,
        arm_joints=arm.joints,
        arm_base_link=arm.base_link,
        ee_frame=EE_FRAME,
        arm_links=(*before_arm, EE_FRAME),
    )


def _links_below(robot: ET.Element, link: str) -> tuple[str, ...]:
    children: dict[str, list[str]] = {}
    for j in robot.findall("joint"):
        p, c = j.find("parent"), j.find("child")
        if p is not None and c is not None:
            children.setdefault(p.get("link", ""), []).append(c.get("link", ""))
    if link not in up.links(robot):
        raise DescriptionError(f"arm base link {link!r} is not in the file")
    out, todo = [], [link]
    while todo:
        n = todo.pop()
        out.append(n)
        todo.extend(children.get(n, []))
    return tuple(out)
