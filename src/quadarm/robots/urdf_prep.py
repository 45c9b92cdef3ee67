"""Tree transformations that prepare any URDF for both engines (never text edits).

Every description quadarm builds goes through the same steps, so that Pinocchio and MuJoCo read
the same bytes and agree on the dynamics:

* fixed joints named like a link are renamed (``<name>_fixed_joint``), links named like a
  moving joint too (``<name>_link``);
* meshes are removed (``package://`` paths MuJoCo cannot open; visual meshes are added to the
  plant separately), as are ``gazebo`` and ``transmission`` blocks;
* a massless root link with a single fixed child is dropped, so that the free joint sits at the
  trunk (:func:`reroot`); inertials of massless fixed children of the trunk are merged into it
  (:func:`merge_fixed_inertials`) so that the body carrying the free joint has the mass;
* ``continuous`` joints become ``revolute`` with a ±2π range (one configuration variable per
  joint in both engines);
* joints that are held (grippers, fingers) become ``fixed`` (:func:`lock_joints`);
* an inertia no rigid body has (principal moments with ``a + b < c``) on a link fixed to its
  parent is moved into the body that moves it (:func:`fuse_impossible_inertials`), which
  MuJoCo would otherwise refuse;
* an arm's links and joints get a prefix so that two descriptions never clash.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable

import numpy as np

from quadarm.errors import DescriptionError
from quadarm.robots.urdf_xml import fmt, origin, rpy_to_matrix

#: A link lighter than this counts as massless [kg].
MASSLESS_KG = 1e-3
#: Range given to ``continuous`` joints when they become ``revolute`` [rad].
CONTINUOUS_RANGE = 2 * np.pi


def parse(path: str | object) -> ET.Element:
    try:
        return ET.parse(str(path)).getroot()
    except (ET.ParseError, OSError) as exc:
        raise DescriptionError(f"{path} does not parse as URDF: {exc}") from exc


def strip(robot: ET.Element) -> None:
    """Remove mesh geometry, ``gazebo``/``transmission`` blocks and contact tags; rename fixed
    joints that share a link's name (``gripperStator`` in the Z1 files: Pinocchio then holds
    two frames of one name and cannot reduce the model)."""
    link_names = {link.get("name", "") for link in robot.findall("link")}
    for j in robot.findall("joint"):
        if j.get("type") == "fixed" and j.get("name", "") in link_names:
            j.set("name", j.get("name", "") + "_fixed_joint")
    _rename_links(robot, link_renames(robot))
    for tag in ("gazebo", "transmission"):
        for el in robot.findall(tag):
            robot.remove(el)
    for link in robot.findall("link"):
        for el in list(link):
            if el.tag in ("visual", "collision") and el.find("geometry/mesh") is not None:
                link.remove(el)
            elif el.tag == "contact":
                link.remove(el)


def link_renames(robot: ET.Element) -> dict[str, str]:
    """The links :func:`strip` renames: a link named like a moving joint (ANYmal C's ``LF_HAA``
    link and joint) → ``<name>_link``. The joint's name is the one robots and users address;
    Pinocchio, holding a joint frame and a body frame of one name, cannot reduce such a model
    (its lookup by name is ambiguous). Visual meshes follow the same map
    (:func:`quadarm.robots.visuals.robot_visuals`)."""
    link_names = [link.get("name", "") for link in robot.findall("link")]
    moving = {j.get("name", "") for j in robot.findall("joint") if j.get("type") != "fixed"}
    taken = set(link_names) | {j.get("name", "") for j in robot.findall("joint")}
    renames: dict[str, str] = {}
    for name in link_names:
        if name not in moving:
            continue
        new = name + "_link"
        while new in taken:
            new += "_"
        taken.add(new)
        renames[name] = new
    return renames


def _rename_links(robot: ET.Element, renames: dict[str, str]) -> None:
    for link in robot.findall("link"):
        name = link.get("name", "")
        if name in renames:
            link.set("name", renames[name])
    for j in robot.findall("joint"):
        for tag in ("parent", "child"):
            el = j.find(tag)
            if el is not None and el.get("link", "") in renames:
                el.set("link", renames[el.get("link", "")])


def links(robot: ET.Element) -> dict[str, ET.Element]:
    return {link.get("name", ""): link for link in robot.findall("link")}


def joints(robot: ET.Element) -> dict[str, ET.Element]:
    return {j.get("name", ""): j for j in robot.findall("joint")}


def _parent(j: ET.Element) -> str:
    el = j.find("parent")
    return "" if el is None else el.get("link", "")


def _child(j: ET.Element) -> str:
    el = j.find("child")
    return "" if el is None else el.get("link", "")


def root_link(robot: ET.Element) -> str:
    children = {_child(j) for j in robot.findall("joint")}
    roots = [n for n in links(robot) if n not in children]
    if len(roots) != 1:
        raise DescriptionError(f"URDF {robot.get('name')!r} has {len(roots)} root links: {roots}")
    return roots[0]


def mass_of(link: ET.Element) -> float:
    el = link.find("inertial/mass")
    return 0.0 if el is None else float(el.get("value", "0"))


def _origin_of(el: ET.Element) -> tuple[np.ndarray, np.ndarray]:
    org = el.find("origin")
    if org is None:
        return np.zeros(3), np.zeros(3)
    xyz = np.array([float(v) for v in org.get("xyz", "0 0 0").split()])
    rpy = np.array([float(v) for v in org.get("rpy", "0 0 0").split()])
    return xyz, rpy


def reroot(robot: ET.Element) -> str:
    """Drop massless roots with one fixed child, until the root has mass or joints; returns it."""
    while True:
        root = root_link(robot)
        link = links(robot)[root]
        out = [j for j in robot.findall("joint") if _parent(j) == root]
        if (
            mass_of(link) < MASSLESS_KG
            and link.find("collision") is None
            and len(out) == 1
            and out[0].get("type") == "fixed"
        ):
            xyz, rpy = _origin_of(out[0])
            if np.abs(xyz).max() > 1e-12 or np.abs(rpy).max() > 1e-12:
                return root  # an offset root frame: keep it (the trunk frame is the file's)
            robot.remove(out[0])
            robot.remove(link)
            continue
        return root


def merge_fixed_inertials(robot: ET.Element, link_name: str) -> None:
    """Give a massless ``link_name`` the inertia of its fixed children that are leaves with mass.

    The children stay as (now massless) frames. Parallel-axis theorem with the child's origin.
    """
    link = links(robot)[link_name]
    if mass_of(link) >= MASSLESS_KG:
        return
    parts: list[tuple[float, np.ndarray, np.ndarray]] = []
    if link.find("inertial") is not None:
        parts.append(_inertial_in_parent(link, np.zeros(3), np.zeros(3)))
    has_children = {_parent(j) for j in robot.findall("joint")}
    for j in robot.findall("joint"):
        if _parent(j) != link_name or j.get("type") != "fixed":
            continue
        child = links(robot)[_child(j)]
        if _child(j) in has_children or mass_of(child) < MASSLESS_KG:
            continue
        xyz, rpy = _origin_of(j)
        parts.append(_inertial_in_parent(child, xyz, rpy))
        child.remove(child.find("inertial"))  # type: ignore[arg-type]
    if not parts:
        return
    _set_inertial(link, parts)


def impossible_inertia(link: ET.Element) -> bool:
    """Whether ``link`` has mass and an inertia no rigid body has: principal moments
    ``a ≤ b ≤ c`` with ``a + b < c`` (MuJoCo refuses such a body: "inertia must satisfy
    A + B >= C")."""
    if link.find("inertial") is None or mass_of(link) < MASSLESS_KG:
        return False
    _, _, inertia = _inertial_in_parent(link, np.zeros(3), np.zeros(3))
    a, b, c = np.linalg.eigvalsh(inertia)
    return bool(a + b < c)


def fuse_impossible_inertials(robot: ET.Element) -> tuple[str, ...]:
    """Move each inertial no rigid body has (:func:`impossible_inertia`) of a link fixed to
    its parent into the body that moves it: the nearest link up the fixed joints that has
    a joint of its own (or is the root), with the parallel-axis theorem; returns those links.

    The assembly's mass, CoM and inertia are unchanged: Pinocchio merges fixed links into
    their moving body anyway, and MuJoCo, which keeps a fixed link as a welded body of its
    own and checks each body's inertia, now gets that link massless and the sum on the
    moving body (e.g. ANYmal C's depth cameras, whose published inertia has principal moments
    8.7e-6, 6.7e-4, 1.4e-3 kg·m²). A link on a joint of its own cannot be helped so: one line
    names it."""
    by_child = {_child(j): j for j in robot.findall("joint")}
    all_links = links(robot)
    fused: list[str] = []
    for name, link in all_links.items():
        if not impossible_inertia(link):
            continue
        R, p, body = np.eye(3), np.zeros(3), name  # the link's axes and origin in ``body``'s
        while body in by_child and by_child[body].get("type") == "fixed":
            j = by_child[body]
            xyz, rpy = _origin_of(j)
            R_j = rpy_to_matrix(tuple(rpy))
            R, p, body = R_j @ R, R_j @ p + xyz, _parent(j)
        if body == name:
            raise DescriptionError(
                f"link {name!r}: its inertia has principal moments whose two smaller ones sum "
                "to less than the largest, which no rigid body has; valid: a + b ≥ c (fix "
                "the robot file)"
            )
        target = all_links[body]
        parts = [] if target.find("inertial") is None else [
            _inertial_in_parent(target, np.zeros(3), np.zeros(3))
        ]  # fmt: skip
        m, c_l, I_c = _inertial_in_parent(link, np.zeros(3), np.zeros(3))
        parts.append((m, p + R @ c_l, R @ I_c @ R.T))
        link.remove(link.find("inertial"))  # type: ignore[arg-type]
        _set_inertial(target, parts)
        if impossible_inertia(target):
            raise DescriptionError(
                f"link {name!r}: its inertia violates a + b ≥ c and so does {body!r}'s with it"
                "; valid: a rigid body's inertia (fix the robot file)"
            )
        fused.append(name)
    return tuple(fused)


def _set_inertial(link: ET.Element, parts: list[tuple[float, np.ndarray, np.ndarray]]) -> None:
    """Replace ``link``'s inertial by the sum of ``parts`` (mass, CoM, inertia about that CoM,
    all in ``link``'s axes)."""
    m = sum(p[0] for p in parts)
    c = sum(p[0] * p[1] for p in parts) / m
    inertia = np.zeros((3, 3))
    for mi, ci, Ii in parts:
        d = ci - c
        inertia += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
    for el in link.findall("inertial"):
        link.remove(el)
    from quadarm.robots.urdf_xml import inertial

    inertial(link, m, c, inertia)


def _inertial_in_parent(
    link: ET.Element, xyz: np.ndarray, rpy: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray]:
    el = link.find("inertial")
    assert el is not None
    m = mass_of(link)
    c_l, r_l = _origin_of(el)
    i = el.find("inertia")
    assert i is not None
    g = {k: float(i.get(k, "0")) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    I_c = np.array(
        [
            [g["ixx"], g["ixy"], g["ixz"]],
            [g["ixy"], g["iyy"], g["iyz"]],
            [g["ixz"], g["iyz"], g["izz"]],
        ]
    )
    R_j = rpy_to_matrix(tuple(rpy))
    R = R_j @ rpy_to_matrix(tuple(r_l))
    return m, xyz + R_j @ c_l, R @ I_c @ R.T


def continuous_to_revolute(robot: ET.Element) -> None:
    for j in robot.findall("joint"):
        if j.get("type") != "continuous":
            continue
        j.set("type", "revolute")
        lim = j.find("limit")
        if lim is None:
            lim = ET.SubElement(j, "limit", effort="0", velocity="0")
        lim.set("lower", repr(-CONTINUOUS_RANGE))
        lim.set("upper", repr(CONTINUOUS_RANGE))


def lock_joints(robot: ET.Element, names: Iterable[str]) -> None:
    """Make the named joints fixed at zero (a held gripper moves with its link)."""
    js = joints(robot)
    for name in names:
        if name not in js:
            raise DescriptionError(f"joint {name!r} to hold is not in the URDF")
        j = js[name]
        j.set("type", "fixed")
        for tag in ("limit", "axis", "dynamics", "mimic", "safety_controller", "calibration"):
            for el in j.findall(tag):
                j.remove(el)


def lock_all_but(robot: ET.Element, keep: Iterable[str]) -> None:
    """Make every movable joint not in ``keep`` fixed (fingers and other unused joints)."""
    keep = set(keep)
    movable = [
        n for n, j in joints(robot).items() if j.get("type") not in ("fixed", "floating", None)
    ]
    lock_joints(robot, [n for n in movable if n not in keep])


def prefix(robot: ET.Element, pre: str) -> None:
    """Prefix every link and joint name (and the references to them)."""
    for link in robot.findall("link"):
        link.set("name", pre + link.get("name", ""))
    for j in robot.findall("joint"):
        j.set("name", pre + j.get("name", ""))
        for tag in ("parent", "child"):
            el = j.find(tag)
            if el is not None:
                el.set("link", pre + el.get("link", ""))
        mimic = j.find("mimic")
        if mimic is not None:
            mimic.set("joint", pre + mimic.get("joint", ""))


def add_frame(
    robot: ET.Element,
    parent: str,
    name: str,
    xyz: Iterable[float] = (0.0, 0.0, 0.0),
    rpy: Iterable[float] = (0.0, 0.0, 0.0),
) -> None:
    """A massless link fixed to ``parent`` (an end-effector or tool frame)."""
    ET.SubElement(robot, "link", name=name)
    j = ET.SubElement(robot, "joint", name=name + "_joint", type="fixed")
    origin(j, list(xyz), list(rpy))
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=name)


def add_sphere(link: ET.Element, radius: float, name: str) -> None:
    col = ET.SubElement(link, "collision", name=name)
    origin(col, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    geom = ET.SubElement(col, "geometry")
    ET.SubElement(geom, "sphere", radius=repr(float(radius)))


def add_box(link: ET.Element, size: Iterable[float], name: str, xyz=(0.0, 0.0, 0.0)) -> None:  # type: ignore[no-untyped-def]
    col = ET.SubElement(link, "collision", name=name)
    origin(col, xyz, (0.0, 0.0, 0.0))
    geom = ET.SubElement(col, "geometry")
    ET.SubElement(geom, "box", size=fmt(list(size)))


def sphere_radius(link: ET.Element) -> float | None:
    found = sphere(link)
    return None if found is None else found[0]


def sphere(link: ET.Element) -> tuple[float, np.ndarray] | None:
    """Radius and centre (link frame) of the link's first collision sphere."""
    for col in link.findall("collision"):
        s = col.find("geometry/sphere")
        if s is not None:
            xyz, _ = _origin_of(col)
            return float(s.get("radius", "0")), xyz
    return None


def box_size(link: ET.Element) -> tuple[float, float, float] | None:
    for col in link.findall("collision"):
        b = col.find("geometry/box")
        if b is not None:
            v = [float(x) for x in b.get("size", "0 0 0").split()]
            return (v[0], v[1], v[2])
    return None


def remove_collisions(link: ET.Element) -> None:
    for el in link.findall("collision"):
        link.remove(el)


def remove_visuals(robot: ET.Element) -> None:
    for link in robot.findall("link"):
        for el in link.findall("visual"):
            link.remove(el)
