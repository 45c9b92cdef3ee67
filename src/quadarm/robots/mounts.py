"""Where and how the arm's base is attached to the trunk: the paper's three configurations.

A :class:`Mount` is the fixed transform trunk → arm base (URDF ``xyz`` and ``rpy``; rpy means
R = Rz(yaw)·Ry(pitch)·Rx(roll)). All three paper mounts share the front-middle position
(0.55, 0, 0) m in the trunk frame and differ in orientation:

``elbow-up`` (default, the paper's choice, Fig. 4)
    rpy (−π, 0, −π/2): the arm base rotated 180° about the trunk X axis (SAA axis pointing down),
    plus the −90° yaw that makes SAA = −π/2 point the arm forward. Position and orientation are
    those of IIT's public description of HyQ with one arm.
``elbow-down-aligned`` (Fig. 3b)
    rpy (0, 0, −π/2): the same base without the roll, the SAA axis aligned with (pointing along)
    trunk +Z, the elbow hanging below the upper arm.
``elbow-down-rotated`` (Fig. 3a)
    rpy (−π/2, 0, −π/2): the aligned base rolled by −90° about its own x axis, so the SAA axis
    (and the 0.178 m shoulder segment along it) points along trunk +X, the shoulder in front of
    the trunk. The paper only says "rotated 90 deg"; this is our reading of its sketch; the
    workspace analysis measures what it implies.

Users may define their own mount (``Mount(name, xyz, rpy)`` or a TOML/JSON file, see
:func:`load_mount`). Every mount is checked against the trunk it goes on
(:func:`check_placement`): the arm base must lie outside the trunk's collision box (on its
surface is fine: flush mounts) and within :data:`MAX_MOUNT_DISTANCE_M` of it.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadarm.errors import ConfigError, UnknownNameError
from quadarm.robots.urdf_xml import rpy_to_matrix

PI = float(np.pi)

#: Farthest an arm base may be from the trunk's collision box [m]. The arm is bolted to the
#: trunk and the models treat the joint as rigid; the shipped mounts sit 0 (flush on top, the
#: compositions' ``front-top``) to 0.085 m (HyQ's front-middle, ahead of the trunk's front face)
#: from it. A bracket three times that is still a plausible rigid adapter; a base farther off
#: would be a link of its own (with a mass and compliance nobody models), and mostly a typing
#: error (a base 2 m away, below the ground).
MAX_MOUNT_DISTANCE_M = 0.25
#: A base more than this inside the trunk box counts as inside it [m] (a flush mount on the
#: surface is not, whatever the rounding of its coordinates).
INSIDE_TOLERANCE_M = 1e-3


@dataclass(frozen=True)
class Mount:
    """Fixed transform from the trunk frame B to the arm base frame.

    Attributes:
        name: identifier used on the command line.
        xyz: arm base origin in the trunk frame [m].
        rpy: URDF roll-pitch-yaw of the arm base in the trunk frame [rad].
        description: one line for summaries.
    """

    name: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    description: str = ""

    def __post_init__(self) -> None:
        for field, vec in (("xyz", self.xyz), ("rpy", self.rpy)):
            arr = np.asarray(vec, dtype=float)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise ConfigError(f"mount {self.name!r}: {field}={vec!r} must be 3 finite numbers")
        if abs(self.xyz[0]) > 2 or abs(self.xyz[1]) > 2 or abs(self.xyz[2]) > 2:
            raise ConfigError(
                f"mount {self.name!r}: xyz={self.xyz!r} m is outside the robot; "
                "valid: |x|, |y|, |z| ≤ 2"
            )

    @property
    def rotation(self) -> np.ndarray:
        """R_arm_base_to_trunk (3×3)."""
        return rpy_to_matrix(self.rpy)

    @property
    def saa_axis_B(self) -> np.ndarray:
        """Direction of the SAA axis in the trunk frame."""
        return self.rotation[:, 2].copy()


MOUNTS: dict[str, Mount] = {
    m.name: m
    for m in (
        Mount(
            "elbow-up",
            (0.55, 0.0, 0.0),
            (-PI, 0.0, -PI / 2),
            "front-middle, base rotated 180° about trunk X (paper's choice, Fig. 4)",
        ),
        Mount(
            "elbow-down-rotated",
            (0.55, 0.0, 0.0),
            (-PI / 2, 0.0, -PI / 2),
            "front-middle, base rotated 90°: SAA axis along trunk X (Fig. 3a)",
        ),
        Mount(
            "elbow-down-aligned",
            (0.55, 0.0, 0.0),
            (0.0, 0.0, -PI / 2),
            "front-middle, base aligned with trunk Z (Fig. 3b)",
        ),
    )
}

DEFAULT_MOUNT = "elbow-up"


def check_placement(mount: Mount, trunk_box: tuple[float, float, float], robot: str) -> None:
    """Refuse, in one line, a mount whose arm base lies inside the trunk's collision box (full
    extents ``trunk_box`` [m], centred at the trunk origin) or farther than
    :data:`MAX_MOUNT_DISTANCE_M` from it."""
    half = 0.5 * np.asarray(trunk_box, dtype=float)
    p = np.abs(np.asarray(mount.xyz, dtype=float))
    depth = float(np.min(half - p))  # > 0: inside, by this much
    if depth > INSIDE_TOLERANCE_M:
        raise ConfigError(
            f"mount {mount.name!r}: the arm base at xyz={mount.xyz!r} m is {depth:.3f} m inside "
            f"{robot}'s trunk (collision box {tuple(round(float(x), 4) for x in trunk_box)} m "
            "centred at the trunk origin); valid: on or outside its surface"
        )
    distance = float(np.linalg.norm(np.maximum(p - half, 0.0)))
    if distance > MAX_MOUNT_DISTANCE_M:
        raise ConfigError(
            f"mount {mount.name!r}: the arm base at xyz={mount.xyz!r} m is {distance:.3f} m from "
            f"{robot}'s trunk (collision box {tuple(round(float(x), 4) for x in trunk_box)} m); "
            f"valid: within {MAX_MOUNT_DISTANCE_M} m of it"
        )


def get_mount(name: str) -> Mount:
    """The named paper mount, or a mount read from a file if ``name`` is a .toml/.json path
    (one that does not exist is refused as missing)."""
    if name in MOUNTS:
        return MOUNTS[name]
    path = Path(name)
    if path.suffix in (".toml", ".json"):
        if not path.exists():
            raise ConfigError(f"mount file {name!r} is missing")
        return load_mount(path)
    raise UnknownNameError(
        f"unknown mount {name!r}; valid: {', '.join(MOUNTS)} "
        "(or a .toml/.json file with xyz and rpy)"
    )


_MOUNT_KEYS = ("name", "xyz", "rpy", "description")
#: Largest mount angle [rad], as a robot file's ``[mount]`` takes: a turn and a little more.
MAX_MOUNT_RPY_RAD = 7.0


def _vector(path: Path, key: str, value: object) -> tuple[float, float, float]:
    """Three finite numbers (a boolean or a string is not a number; angles within
    ±:data:`MAX_MOUNT_RPY_RAD`), or a one-line refusal."""
    where = f"mount file {str(path)!r}"
    if not isinstance(value, list) or len(value) != 3:
        unit = "m" if key == "xyz" else "rad"
        raise ConfigError(f"{where}: {key}={value!r} must be 3 numbers [{unit}]")
    for i, v in enumerate(value):
        if isinstance(v, bool):
            raise ConfigError(f"{where}: {key}[{i}]={v!r} is a boolean; valid: a number")
        if not isinstance(v, int | float) or not np.isfinite(v):
            raise ConfigError(f"{where}: {key}[{i}]={v!r} is not a finite number")
        if key == "rpy" and abs(v) > MAX_MOUNT_RPY_RAD:
            raise ConfigError(
                f"{where}: rpy[{i}]={v!r} rad is out of range; valid: "
                f"-{MAX_MOUNT_RPY_RAD:g} … {MAX_MOUNT_RPY_RAD:g} rad"
            )
    x, y, z = (float(v) for v in value)
    return (x, y, z)


def load_mount(path: Path) -> Mount:
    """Read a mount from TOML or JSON with keys ``xyz`` (m), ``rpy`` (rad) and optional ``name``
    and ``description``; strict types (a boolean is not a number), unknown keys refused."""
    where = f"mount file {str(path)!r}"
    if not path.exists():
        raise ConfigError(f"{where} is missing")
    try:
        text = path.read_text()
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{where} does not parse: {' '.join(str(exc).split())}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{where} must hold a table with xyz and rpy")
    unknown = sorted(set(data) - set(_MOUNT_KEYS))
    if unknown:
        raise ConfigError(f"{where}: unknown key {unknown[0]!r}; valid: {', '.join(_MOUNT_KEYS)}")
    for key in ("xyz", "rpy"):
        if key not in data:
            raise ConfigError(
                f"{where} needs xyz = [x, y, z] (m) and rpy = [r, p, y] (rad); {key} is missing"
            )
    for key in ("name", "description"):
        if key in data and (not isinstance(data[key], str) or not data[key]):
            raise ConfigError(f"{where}: {key}={data[key]!r} must be a non-empty string")
    name = str(data.get("name", path.stem))
    description = str(data.get("description", f"user mount from {path.name}"))
    return Mount(
        name, _vector(path, "xyz", data["xyz"]), _vector(path, "rpy", data["rpy"]), description
    )
