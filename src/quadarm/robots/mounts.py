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
:func:`load_mount`).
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


def get_mount(name: str) -> Mount:
    """The named paper mount, or a mount read from a file if ``name`` is a path that exists."""
    if name in MOUNTS:
        return MOUNTS[name]
    path = Path(name)
    if path.suffix in (".toml", ".json") and path.exists():
        return load_mount(path)
    raise UnknownNameError(
        f"unknown mount {name!r}; valid: {', '.join(MOUNTS)} "
        "(or a .toml/.json file with xyz and rpy)"
    )


def load_mount(path: Path) -> Mount:
    """Read a mount from TOML or JSON with keys ``xyz`` (m), ``rpy`` (rad) and optional ``name``."""
    try:
        text = path.read_text()
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"mount file {str(path)!r} does not parse: {exc}") from exc
    try:
        xyz = tuple(float(v) for v in data["xyz"])
        rpy = tuple(float(v) for v in data["rpy"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(
            f"mount file {str(path)!r} needs xyz = [x, y, z] (m) and rpy = [r, p, y] (rad)"
        ) from exc
    if len(xyz) != 3 or len(rpy) != 3:
        raise ConfigError(f"mount file {str(path)!r}: xyz and rpy must have 3 numbers each")
    return Mount(str(data.get("name", path.stem)), xyz, rpy, f"user mount from {path.name}")  # type: ignore[arg-type]
