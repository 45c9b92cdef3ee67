"""Small helpers to write URDF elements with :mod:`xml.etree.ElementTree`.

URDF is edited as a tree, never as text, so every description quadarm builds is well formed and
both Pinocchio and MuJoCo read the very same bytes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike


def fmt(values: ArrayLike) -> str:
    """Space-separated numbers with full double precision (``repr`` round-trips)."""
    return " ".join(repr(float(v)) for v in np.ravel(values))


def origin(parent: ET.Element, xyz: ArrayLike, rpy: ArrayLike) -> ET.Element:
    """Add ``<origin xyz rpy>`` under ``parent``."""
    return ET.SubElement(parent, "origin", xyz=fmt(xyz), rpy=fmt(rpy))


def inertial(link: ET.Element, mass: float, com: ArrayLike, inertia: np.ndarray) -> ET.Element:
    """Add an ``<inertial>`` block; ``inertia`` is the 3×3 tensor about the CoM in link axes."""
    el = ET.SubElement(link, "inertial")
    origin(el, np.asarray(com, dtype=float), (0.0, 0.0, 0.0))
    ET.SubElement(el, "mass", value=repr(float(mass)))
    inertia = np.asarray(inertia, dtype=float)
    ET.SubElement(
        el,
        "inertia",
        ixx=repr(float(inertia[0, 0])),
        iyy=repr(float(inertia[1, 1])),
        izz=repr(float(inertia[2, 2])),
        ixy=repr(float(inertia[0, 1])),
        ixz=repr(float(inertia[0, 2])),
        iyz=repr(float(inertia[1, 2])),
    )
    return el


def rpy_to_matrix(rpy: Sequence[float]) -> np.ndarray:
    """URDF convention: R = Rz(yaw) · Ry(pitch) · Rx(roll)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def matrix_to_rpy(rot: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rpy_to_matrix` (ZYX Euler angles; pitch in [−π/2, π/2])."""
    rot = np.asarray(rot, dtype=float)
    pitch = float(np.arctan2(-rot[2, 0], np.hypot(rot[0, 0], rot[1, 0])))
    if abs(abs(pitch) - np.pi / 2) < 1e-9:  # gimbal lock: put everything in yaw
        yaw = float(np.arctan2(-rot[0, 1], rot[1, 1]))
        return np.array([0.0, pitch, yaw])
    roll = float(np.arctan2(rot[2, 1], rot[2, 2]))
    yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
    return np.array([roll, pitch, yaw])
