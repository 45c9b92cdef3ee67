"""What a robot looks like: the visual meshes of its URDF, and shaped primitives for the HyArm.

Visuals never take part in physics: the collision primitives, the inertias and the Pinocchio ↔
MuJoCo cross-check stay those of :mod:`quadarm.robots.description`. The plant adds these values
as visual-only geoms (:func:`quadarm.sim.visuals.add_visuals`).

:func:`load_visuals` reads the *original* URDF (before any preparation strips its meshes): each
``<visual>`` with a ``<mesh>`` is resolved (:func:`resolve_mesh_uri`), converted once into cached
STL parts (:mod:`quadarm.robots.mesh_cache`, one part per colour) and returned as
:class:`VisualMesh` values in the frame of its link, renamed with ``rename`` to the composite's
link names. A part's colour is the mesh file's diffuse colour, else the URDF ``<material>``
colour, else ``default_rgba``. A mesh that cannot be found is left out and logged (the test
suite reports which).

:func:`robot_visuals` gathers them for a registry robot (its base file, its arm file with the
``arm_`` prefix, or the HyArm's primitives).

The HyArm has no published mesh; :func:`hyarm_visuals` dresses its links with primitives: an
aluminium tube along each link segment (the collision capsule's axis), a dark housing on each
rotary joint (SAA, SFE, HR, WR; the paper's Sec. II-B), a clevis pin and a hydraulic cylinder
for the two cylinder-driven joints (EFE, WFE), a mounting flange and an end-effector flange.
"""

from __future__ import annotations

import functools
import logging
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from scipy.spatial.transform import Rotation

from quadarm.errors import DescriptionError
from quadarm.robots import hyarm
from quadarm.robots.mesh_cache import MAX_FACES, converted_parts
from quadarm.robots.urdf_xml import rpy_to_matrix

if TYPE_CHECKING:
    from quadarm.robots.description import RobotDescription

log = logging.getLogger(__name__)

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Rgba = tuple[float, float, float, float]

#: Colour of a mesh part when neither the mesh file nor the URDF gives one.
DEFAULT_RGBA: Rgba = (0.7, 0.7, 0.72, 1.0)
IDENTITY_QUAT: Quat = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class VisualMesh:
    """One converted mesh part on a link.

    Attributes:
        link: the link (MuJoCo body) it is drawn on, as named in the composite description.
        mesh_path: the cached binary STL file MuJoCo reads (metres, the URDF mesh's frame).
        xyz: position of the mesh frame in the link frame [m] (the URDF ``<visual><origin>``).
        quat: orientation of the mesh frame in the link frame, (w, x, y, z).
        scale: per-axis scale of the URDF ``<mesh scale>`` (negative entries mirror).
        rgba: colour in [0, 1].
    """

    link: str
    mesh_path: Path
    xyz: Vec3
    quat: Quat
    scale: Vec3
    rgba: Rgba


@dataclass(frozen=True)
class VisualPrimitive:
    """One visual-only primitive on a link, with MuJoCo's size convention.

    Attributes:
        link: the link (MuJoCo body) it is drawn on.
        kind: ``box`` (half extents), ``sphere`` (radius), ``capsule`` / ``cylinder`` (radius,
            half-length of the straight part along the local z axis) [m].
        size: the three size numbers (unused entries 0) [m].
        xyz: centre in the link frame [m].
        quat: orientation in the link frame, (w, x, y, z).
        rgba: colour in [0, 1].
    """

    link: str
    kind: Literal["box", "sphere", "capsule", "cylinder"]
    size: Vec3
    xyz: Vec3
    quat: Quat
    rgba: Rgba


Visual = VisualMesh | VisualPrimitive


@dataclass(frozen=True)
class MeshRef:
    """One ``<visual><mesh>`` of a URDF, before conversion.

    Attributes:
        link: the URDF link name.
        uri: the ``filename`` attribute as written.
        path: the file it resolves to, or ``None`` when no such file exists.
        xyz, quat, scale: the visual's origin [m], orientation (w, x, y, z) and mesh scale.
        rgba: the visual's URDF material colour, if any.
    """

    link: str
    uri: str
    path: Path | None
    xyz: Vec3
    quat: Quat
    scale: Vec3
    rgba: Rgba | None


def _identity(name: str) -> str | None:
    return name


# ------------------------------------------------------------------------------ URDF meshes
@functools.cache
def share_dir() -> Path | None:
    """The ``share`` folder of the installed example-robot-data (ROS packages live there)."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    path = Path(str(dist.locate_file("cmeel.prefix/share")))
    return path if path.is_dir() else None


def resolve_mesh_uri(uri: str, urdf_dir: Path) -> Path | None:
    """The file a URDF mesh ``filename`` names, or ``None`` if no such file exists.

    ``package://PKG/rest`` is looked up as ``<share>/PKG/rest`` and
    ``<share>/example-robot-data/robots/PKG/rest`` (example-robot-data's URDFs use both
    ``package://example-robot-data/robots/hyq_description/…`` and ``package://b1_description/…``)
    and in a folder named ``PKG`` above the URDF; ``file://`` paths are absolute; other paths are
    relative to the URDF's folder. Unexpanded xacro (``$(find …)``) resolves to nothing.
    """
    if "$(" in uri or "${" in uri:
        return None
    if uri.startswith("package://"):
        pkg, _, rest = uri[len("package://") :].lstrip("/").partition("/")
        roots = [p for p in urdf_dir.resolve().parents if p.name == pkg]
        share = share_dir()
        if share is not None:
            roots = [share / pkg, share / "example-robot-data" / "robots" / pkg, *roots]
        candidates = [root / rest for root in roots]
    elif uri.startswith("file://"):
        candidates = [Path(uri[len("file://") :])]
    else:
        candidates = [urdf_dir / uri]
    return next((c for c in candidates if c.is_file()), None)


def _floats(text: str | None, n: int, default: float, what: str) -> tuple[float, ...]:
    if text is None:
        return (default,) * n
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        values = ()
    if len(values) != n:
        raise DescriptionError(f"{what}={text!r} is not {n} numbers")
    return values


def _quat_from_rpy(rpy: tuple[float, ...]) -> Quat:
    q = Rotation.from_matrix(rpy_to_matrix(rpy)).as_quat()  # x, y, z, w
    return (float(q[3]), float(q[0]), float(q[1]), float(q[2]))


def _material_rgba(el: ET.Element | None, named: dict[str, Rgba], what: str) -> Rgba | None:
    if el is None:
        return None
    colour = el.find("color")
    if colour is not None and colour.get("rgba") is not None:
        r, g, b, a = _floats(colour.get("rgba"), 4, 1.0, what)
        return (r, g, b, a)
    return named.get(el.get("name", ""))


def mesh_references(urdf_path: Path) -> tuple[MeshRef, ...]:
    """Every ``<visual>`` mesh of the URDF at ``urdf_path``, resolved but not converted.

    Raises:
        DescriptionError: the file does not parse, or an origin / scale is not numbers.
    """
    urdf_path = Path(urdf_path)
    try:
        robot = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise DescriptionError(f"{urdf_path} does not parse: {exc}") from exc
    named: dict[str, Rgba] = {}
    for mat in robot.findall("material"):
        rgba = _material_rgba(mat, {}, f"{urdf_path.name}: material rgba")
        if rgba is not None:
            named[mat.get("name", "")] = rgba
    refs = []
    for link in robot.findall("link"):
        name = link.get("name", "")
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            what = f"{urdf_path.name}: link {name!r} visual"
            org = visual.find("origin")
            xyz = _floats(None if org is None else org.get("xyz"), 3, 0.0, what + " xyz")
            rpy = _floats(None if org is None else org.get("rpy"), 3, 0.0, what + " rpy")
            scale = _floats(mesh.get("scale"), 3, 1.0, what + " mesh scale")
            uri = mesh.get("filename", "")
            refs.append(
                MeshRef(
                    link=name,
                    uri=uri,
                    path=resolve_mesh_uri(uri, urdf_path.parent),
                    xyz=(xyz[0], xyz[1], xyz[2]),
                    quat=_quat_from_rpy(rpy),
                    scale=(scale[0], scale[1], scale[2]),
                    rgba=_material_rgba(visual.find("material"), named, what + " rgba"),
                )
            )
    return tuple(refs)


def load_visuals(
    urdf_path: Path,
    rename: Callable[[str], str | None] = _identity,
    default_rgba: Rgba = DEFAULT_RGBA,
    cache: Path | None = None,
    max_faces: int = MAX_FACES,
) -> tuple[VisualMesh, ...]:
    """The visual meshes of a URDF, converted (once) into cached STL parts.

    Args:
        urdf_path: the robot's original URDF (with its ``<visual>`` meshes).
        rename: URDF link name → the composite's link name, or ``None`` to leave the link out.
        default_rgba: colour of parts that neither the mesh nor the URDF colours.
        cache: cache folder (default :func:`quadarm.robots.mesh_cache.cache_dir`).
        max_faces: triangle budget of one mesh file (see :mod:`quadarm.robots.mesh_cache`).

    Raises:
        DescriptionError: the URDF does not parse, or a mesh file exists but cannot be read.
    """
    out: list[VisualMesh] = []
    missing: list[str] = []
    for ref in mesh_references(urdf_path):
        link = rename(ref.link)
        if link is None:
            continue
        if ref.path is None:
            missing.append(ref.uri)
            continue
        for part in converted_parts(ref.path, cache, max_faces):
            rgba = part.rgba or ref.rgba or default_rgba
            out.append(VisualMesh(link, part.path, ref.xyz, ref.quat, ref.scale, rgba))
    if missing:
        log.warning("%s: %d mesh file(s) not found, left out: %s", urdf_path, len(missing), missing)
    return tuple(out)


def robot_visuals(
    desc: RobotDescription, cache: Path | None = None, max_faces: int = MAX_FACES
) -> tuple[Visual, ...]:
    """Everything a registry robot looks like, named as in its composite description.

    A robot shipped as one file (``b1-z1``, ``anymal-kinova``) takes that file's meshes; a
    composition takes its base file's meshes (link names unchanged) and its arm file's meshes
    renamed ``arm_<link>`` (:mod:`quadarm.robots.compose`), or :func:`hyarm_visuals`. Links the
    composition dropped (a massless root, an arm's ``world``) find no body and are skipped by
    :func:`quadarm.sim.visuals.add_visuals`. Parts a robot file defines from its own URDF are
    not known here and get no meshes (their collision shapes stay in sight).
    """
    from quadarm.robots.compose import ARM_PREFIX
    from quadarm.robots.erd import erd_file
    from quadarm.robots.parts import ARMS, BASES
    from quadarm.robots.registry import BUILTIN

    entry = BUILTIN.get(desc.name)
    if entry is not None and entry.urdf:
        path = erd_file(entry.urdf)
        rename = functools.partial(_renamed, "", _link_renames(path))
        return load_visuals(path, rename, cache=cache, max_faces=max_faces)
    out: list[Visual] = []
    base = BASES.get(desc.base)
    if base is not None and base.title == desc.base_title:
        path = erd_file(base.urdf)
        rename = functools.partial(_renamed, "", _link_renames(path))
        out += load_visuals(path, rename, cache=cache, max_faces=max_faces)
    arm = ARMS.get(desc.arm)
    if desc.arm == "hyarm":
        out += hyarm_visuals()
    elif arm is not None and arm.title == desc.arm_title:
        path = erd_file(arm.urdf)
        rename = functools.partial(_renamed, ARM_PREFIX, _link_renames(path))
        out += load_visuals(path, rename, cache=cache, max_faces=max_faces)
    return tuple(out)


def _link_renames(path: Path) -> dict[str, str]:
    """The links the composition renames in that file (:func:`urdf_prep.link_renames`)."""
    from quadarm.robots import urdf_prep

    return urdf_prep.link_renames(urdf_prep.parse(path))


def _renamed(prefix: str, renames: dict[str, str], name: str) -> str:
    return prefix + renames.get(name, name)


# ------------------------------------------------------------------------------ the HyArm
#: HyArm colours: anodised-aluminium links, dark actuator housings, steel cylinders.
ARM_LINK_RGBA: Rgba = (0.72, 0.74, 0.78, 1.0)
ARM_HOUSING_RGBA: Rgba = (0.16, 0.16, 0.18, 1.0)
ARM_CYLINDER_RGBA: Rgba = (0.85, 0.86, 0.88, 1.0)
#: Joints driven by a rotary actuator (a housing on the axis); EFE and WFE use cylinders.
ROTARY_JOINTS = ("saa", "sfe", "hr", "wr")


def _quat_z_to(direction: np.ndarray) -> Quat:
    """Quaternion (w, x, y, z) turning the local z axis onto ``direction``."""
    d = direction / np.linalg.norm(direction)
    rot, _ = Rotation.align_vectors([d], [[0.0, 0.0, 1.0]])
    q = rot.as_quat()
    return (float(q[3]), float(q[0]), float(q[1]), float(q[2]))


def _vec(v: np.ndarray) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def hyarm_visuals(prefix: str = hyarm.ARM_PREFIX) -> tuple[VisualPrimitive, ...]:
    """Shaped primitives for the HyArm's links (named ``prefix + link``), from its geometry.

    Each link k's frame sits on joint k with z on the joint axis; :func:`hyarm.link_segment`
    gives the vector to the next joint. Sizes follow each link's capsule radius r: tube radius
    0.8 r, rotary housing radius 1.3 r and length 2 r, clevis pin radius 0.6 r and length 2.4 r,
    hydraulic cylinder radius 0.35 r (barrel) and 0.15 r (rod), offset 1.4 r from the link axis
    on the side that gives the next joint a lever arm.
    """
    out: list[VisualPrimitive] = []
    z = np.array([0.0, 0.0, 1.0])
    for k, (joint, link) in enumerate(zip(hyarm.JOINTS, hyarm.LINKS, strict=True)):
        name = prefix + link.name
        r = link.capsule_radius
        vec, length = hyarm.link_segment(k)
        axis = vec / length
        out.append(
            VisualPrimitive(
                name, "capsule", (0.8 * r, length / 2, 0.0), _vec(vec / 2), _quat_z_to(axis),
                ARM_LINK_RGBA,
            )
        )  # fmt: skip
        size = (1.3 * r, r, 0.0) if joint.name in ROTARY_JOINTS else (0.6 * r, 1.2 * r, 0.0)
        origin = (0.0, 0.0, 0.0)
        out.append(VisualPrimitive(name, "cylinder", size, origin, IDENTITY_QUAT, ARM_HOUSING_RGBA))
        nxt = hyarm.JOINTS[k + 1] if k + 1 < len(hyarm.JOINTS) else None
        if nxt is not None and nxt.name not in ROTARY_JOINTS:
            out.extend(_hydraulic_cylinder(name, vec, rpy_to_matrix(nxt.rpy) @ z, r))
    base_r = 1.4 * hyarm.LINKS[0].capsule_radius
    out.append(
        VisualPrimitive(
            prefix + hyarm.BASE_LINK.removeprefix(hyarm.ARM_PREFIX), "cylinder",
            (base_r, 0.012, 0.0), (0.0, 0.0, -0.03), IDENTITY_QUAT, ARM_HOUSING_RGBA,
        )
    )  # fmt: skip
    ee_r = 0.8 * hyarm.LINKS[-1].capsule_radius
    out.append(
        VisualPrimitive(
            prefix + hyarm.EE_LINK.removeprefix(hyarm.ARM_PREFIX), "cylinder", (ee_r, 0.008, 0.0),
            (0.0, 0.0, 0.0), _quat_z_to(np.array([1.0, 0.0, 0.0])), ARM_HOUSING_RGBA,
        )
    )  # fmt: skip
    return tuple(out)


def _hydraulic_cylinder(
    link: str, vec: np.ndarray, next_axis: np.ndarray, r: float
) -> tuple[VisualPrimitive, ...]:
    """Barrel and rod beside a link segment, pushing on the joint at its end."""
    length = float(np.linalg.norm(vec))
    axis = vec / length
    side = np.cross(next_axis, axis)
    side = side / np.linalg.norm(side) * 1.4 * r
    q = _quat_z_to(axis)
    barrel = (0.15 * length, 0.60 * length)
    rod = (0.60 * length, 0.92 * length)
    return (
        VisualPrimitive(
            link, "cylinder", (0.35 * r, (barrel[1] - barrel[0]) / 2, 0.0),
            _vec(side + axis * sum(barrel) / 2), q, ARM_CYLINDER_RGBA,
        ),
        VisualPrimitive(
            link, "cylinder", (0.15 * r, (rod[1] - rod[0]) / 2, 0.0),
            _vec(side + axis * sum(rod) / 2), q, ARM_CYLINDER_RGBA,
        ),
    )  # fmt: skip
