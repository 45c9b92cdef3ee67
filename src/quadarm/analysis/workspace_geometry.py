"""Workspace analysis, part 1: batched kinematics of serial chains and the collision checks of
an arm against the trunk, the standing legs and the ground (rules in
:mod:`quadarm.analysis.workspace`). Nothing here knows a robot: the chains, radii and obstacles
come from :mod:`quadarm.analysis.workspace_robot`, which reads them from a description."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc

from quadarm.errors import ConfigError

#: Probability that a sampled joint sits at its lower (and, separately, its upper) limit.
LIMIT_FRACTION = 0.1
#: Part of the second arm link next to its joint (the shoulder housing, fixed by the mount) not
#: checked against the trunk [m].
SHOULDER_CLEARANCE = 0.05
#: How far below a whole number the quotient link length / (radius / 2) may fall and still count
#: as that number (:func:`sphere_count`): far above the rounding of a link's length (≈ 1e-15
#: relative), far below any design's tolerance.
SPHERE_TOLERANCE = 1e-9
#: Samples per FK/collision batch (≈ 60 MB of temporaries each).
_BATCH = 2**16
Placement = tuple[np.ndarray, np.ndarray]  # (R 3×3, p 3): a fixed transform
_Z = (0.0, 0.0, 1.0)


# ---------------------------------------------------------------------------------------------
# Batched kinematics


def _turn(rot: np.ndarray, axis: Sequence[float], q: np.ndarray) -> np.ndarray:
    """``rot · R(axis, q)`` for a batch of rotations (N, 3, 3) and angles (N,) [rad]."""
    c, s = np.cos(q)[:, None], np.sin(q)[:, None]
    x, y, z = rot[:, :, 0], rot[:, :, 1], rot[:, :, 2]
    a = tuple(float(v) for v in axis)
    if a == _Z:
        return np.stack((c * x + s * y, c * y - s * x, z), axis=2)
    if a == (1.0, 0.0, 0.0):
        return np.stack((x, c * y + s * z, c * z - s * y), axis=2)
    if a == (0.0, 1.0, 0.0):
        return np.stack((c * x - s * z, y, s * x + c * z), axis=2)
    u = np.asarray(a) / np.linalg.norm(a)  # Rodrigues: R = c I + s [u]× + (1 − c) u uᵀ
    cross = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    turn = c[:, :, None] * np.eye(3) + s[:, :, None] * cross + (1 - c)[:, :, None] * np.outer(u, u)
    return rot @ turn


def chain_fk(
    placements: Sequence[Placement],
    axes: Sequence[Sequence[float]],
    q: np.ndarray,
    base: Placement | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics of a serial chain of revolute joints, batched.

    ``placements[k] = (R_k, p_k)`` is joint k's fixed origin in the frame of joint k−1 (in the
    chain's root frame for k = 0), as in URDF; ``axes[k]`` its axis in its own frame; ``base``
    maps the root frame into the output frame. With T_k = base · Π_{i≤k} [R_i, p_i] · R(a_i, q_i),
    returns the joint origins (N, n, 3) and the rotation of the last joint frame (N, 3, 3).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n_samples, n_joints = q.shape
    if n_joints != len(placements) or len(axes) != len(placements):
        raise ConfigError(f"q has {n_joints} columns; the chain has {len(placements)} joints")
    rot_base, p_base = base if base is not None else (np.eye(3), np.zeros(3))
    rot = np.broadcast_to(np.asarray(rot_base, dtype=float), (n_samples, 3, 3))
    pos = np.broadcast_to(np.asarray(p_base, dtype=float), (n_samples, 3))
    origins = np.empty((n_samples, n_joints, 3))
    for k, (rot_k, p_k) in enumerate(placements):
        pos = pos + rot @ np.asarray(p_k, dtype=float)
        rot = rot @ np.asarray(rot_k, dtype=float)
        origins[:, k] = pos
        rot = _turn(rot, axes[k], q[:, k])
    return origins, rot


def chain_fk_z(
    placements: Sequence[Placement], q: np.ndarray, base: Placement | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`chain_fk` of a chain whose joints all turn about their local z."""
    return chain_fk(placements, (_Z,) * len(placements), q, base)


@dataclass(frozen=True)
class ArmChain:
    """An arm as the workspace analysis sees it: a serial chain in the trunk frame B.

    Link k is a capsule from joint k's origin to joint k+1's (the last link: to ``tip_xyz``).

    Attributes:
        joints: the arm joint names, chain order.
        placements: each joint's origin in the previous joint's frame; the first in B (the
            mount included).
        axes: each joint's axis in its own frame.
        lower, upper: joint ranges [rad].
        ee_xyz: the end effector in the last joint's frame [m].
        tip_xyz: the far end of the last link's capsule in the last joint's frame [m].
        radii: capsule radius per link [m].
        base_xyz: where the arm is attached (the mount's position), B [m].
        base: the fixed transform from B to the first joint's parent frame (the mount), or
            None when ``placements[0]`` is already in B.
    """

    joints: tuple[str, ...]
    placements: tuple[Placement, ...]
    axes: tuple[tuple[float, float, float], ...]
    lower: np.ndarray
    upper: np.ndarray
    ee_xyz: np.ndarray
    tip_xyz: np.ndarray
    radii: np.ndarray
    base_xyz: np.ndarray
    base: Placement | None = None

    @property
    def n(self) -> int:
        """Number of joints (= links)."""
        return len(self.joints)

    def reach(self) -> float:
        """Upper bound of the distance from the first joint to any arm point [m]."""
        lengths = sum(float(np.linalg.norm(p)) for _, p in self.placements[1:])
        return lengths + float(np.linalg.norm(self.tip_xyz)) + float(self.radii.max())


@dataclass(frozen=True)
class ArmPoints:
    """Arm geometry for N configurations, trunk frame B [m].

    Attributes:
        p_joints_B: the joint origins (N, n, 3); link k runs from joint k to joint k+1.
        p_ee_B: end-effector positions (N, 3).
        p_tip_B: end of the last link's capsule (N, 3).
    """

    p_joints_B: np.ndarray
    p_ee_B: np.ndarray
    p_tip_B: np.ndarray


def arm_fk(q: np.ndarray, chain: ArmChain) -> ArmPoints:
    """Batched arm kinematics in the trunk frame for joint angles q (N, n) [rad]."""
    origins, rot = chain_fk(chain.placements, chain.axes, q, chain.base)
    last = origins[:, -1]
    return ArmPoints(origins, last + rot @ chain.ee_xyz, last + rot @ chain.tip_xyz)


def joint_batches(
    n: int,
    lower: np.ndarray,
    upper: np.ndarray,
    seed: int = 0,
    batch: int = _BATCH,
    limit_fraction: float = LIMIT_FRACTION,
) -> Iterator[np.ndarray]:
    """``n`` configurations [rad] within [lower, upper], in batches (≤ batch, n_joints):
    boundary-weighted Sobol.

    One scrambled Sobol sequence in [0, 1)^n_joints (so a run with 2n samples contains the n of
    a run with n); each coordinate u becomes clip((u − f) / (1 − 2f), 0, 1): the joint sits at
    its lower limit with probability f, at its upper limit with probability f, uniform between.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    batch = 1 << max(math.ceil(math.log2(max(batch, 2))), 1)  # Sobol balance: powers of 2
    sobol = qmc.Sobol(len(lower), rng=np.random.default_rng(seed))
    for start in range(0, n, batch):
        unit = sobol.random(batch)[: n - start]
        unit = np.clip((unit - limit_fraction) / (1.0 - 2.0 * limit_fraction), 0.0, 1.0)
        yield np.minimum(lower + unit * (upper - lower), upper)  # no rounding past a limit


def sample_joints(
    n: int,
    lower: np.ndarray,
    upper: np.ndarray,
    seed: int = 0,
    limit_fraction: float = LIMIT_FRACTION,
) -> np.ndarray:
    """All of :func:`joint_batches` as one array (n, n_joints) [rad]."""
    return np.concatenate(list(joint_batches(n, lower, upper, seed, _BATCH, limit_fraction)))


# ---------------------------------------------------------------------------------------------
# Obstacles at the standing pose


@dataclass(frozen=True)
class Capsule:
    """Segment a→b [m] swept by a sphere of ``radius`` [m], trunk frame; ``group`` is its leg."""

    name: str
    group: str
    a: np.ndarray
    b: np.ndarray
    radius: float


@dataclass(frozen=True)
class LegChain:
    """One leg's chain: HAA, HFE, KFE placements and axes, the foot in the KFE frame, home,
    limits, and the capsule radii of its segments HAA→HFE, HFE→KFE, KFE→foot [m]."""

    leg: str
    placements: tuple[Placement, ...]
    p_foot_kfe: np.ndarray
    home: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    axes: tuple[tuple[float, float, float], ...] = (_Z, _Z, _Z)
    radii: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def points(self, q: np.ndarray) -> np.ndarray:
        """HAA, HFE, KFE origins and the foot (N, 4, 3), trunk frame, for q (N, 3) [rad]."""
        origins, rot = chain_fk(self.placements, self.axes, q)
        foot = origins[:, -1] + rot @ self.p_foot_kfe
        return np.concatenate((origins, foot[:, None]), axis=1)


@dataclass(frozen=True)
class Obstacles:
    """What the arm must not hit at the standing pose, trunk frame B.

    Attributes:
        trunk_half: half extents of the trunk box [m].
        capsules: leg segments and feet at ``home``.
        ground_z: height of the ground plane [m] (lowest foot point).
        trunk_centre: centre of the trunk box [m] (axis-aligned; HyQ's: the trunk origin).
    """

    trunk_half: np.ndarray
    capsules: tuple[Capsule, ...]
    ground_z: float
    trunk_centre: np.ndarray = field(default_factory=lambda: np.zeros(3))


def standing_obstacles(
    legs: dict[str, LegChain],
    trunk_box: Sequence[float],
    foot_radius: float,
    trunk_centre: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
) -> Obstacles:
    """Trunk box, the legs at their ``home`` pose (capsules and foot spheres) and the ground
    under the lowest foot."""
    capsules = []
    foot_z = []
    for leg, chain in legs.items():
        pts = chain.points(chain.home[None])[0]
        for k, seg in enumerate(("hip", "upper", "lower")):
            capsules.append(Capsule(f"{leg}_{seg}", leg, pts[k], pts[k + 1], chain.radii[k]))
        capsules.append(Capsule(f"{leg}_foot", leg, pts[3], pts[3], foot_radius))
        foot_z.append(pts[3, 2])
    ground_z = float(min(foot_z) - foot_radius)
    half = np.array(trunk_box, dtype=float) / 2
    return Obstacles(half, tuple(capsules), ground_z, np.array(trunk_centre, dtype=float))


# ---------------------------------------------------------------------------------------------
# Collisions


def box_signed_distance(p: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance [m] of points p (..., 3) to the origin-centred box of half extents half."""
    d = np.abs(p) - half
    return np.linalg.norm(np.maximum(d, 0.0), axis=-1) + np.minimum(d.max(axis=-1), 0.0)


def segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] of points p (..., 3) to the segment a→b."""
    ab = b - a
    den = float(ab @ ab)
    t = np.zeros(p.shape[:-1]) if den == 0.0 else np.clip((p - a) @ ab / den, 0.0, 1.0)
    return np.linalg.norm(p - a - t[..., None] * ab, axis=-1)


def sphere_count(length: float, radius: float) -> int:
    """Spheres along a link of ``length`` [m] and capsule ``radius`` [m], at most radius/2 apart:
    ``ceil(length / (radius / 2)) + 1``, the quotient taken :data:`SPHERE_TOLERANCE` below
    itself. A link exactly a whole number of half radii long (the HyArm's wrist: 4 of them)
    then gets the same count on every sample: without the tolerance the quotient, 4 to within
    rounding, gave 5 or 6 spheres by the last bit of whichever sample came first in its batch,
    so a sample's collision test depended on its batch (with the fix one elbow-up sample of the
    default 2²¹ changed sides; docs/workspace.md)."""
    return math.ceil(length / (radius / 2) - SPHERE_TOLERANCE) + 1


def _spheres(a: np.ndarray, b: np.ndarray, radius: float) -> np.ndarray:
    """Centres (M, m, 3) of spheres along the segments a→b (M, 3), at most radius/2 apart."""
    length = float(np.linalg.norm(b[0] - a[0]))  # the same for every sample: fixed by the design
    t = np.linspace(0.0, 1.0, sphere_count(length, radius))
    return a[:, None] + t[None, :, None] * (b - a)[:, None]


def _aabb(caps: Sequence[Capsule]) -> tuple[np.ndarray, np.ndarray]:
    lo = np.min([np.minimum(c.a, c.b) - c.radius for c in caps], axis=0)
    hi = np.max([np.maximum(c.a, c.b) + c.radius for c in caps], axis=0)
    return lo, hi


def _overlap(lo: np.ndarray, hi: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    return np.all((lo < box[1]) & (hi > box[0]), axis=-1)


def collision_free(arm: ArmPoints, obstacles: Obstacles, radii: np.ndarray) -> np.ndarray:
    """Mask (N,) of the configurations in which no arm link hits the trunk, a leg or the ground.

    ``radii`` are the links' capsule radii [m] (:attr:`ArmChain.radii`). The first link is not
    checked (it only turns about the first joint's axis: a property of the mount), nor the first
    :data:`SHOULDER_CLEARANCE` of the second against the trunk. Per link: the ground test is exact
    (a capsule's lowest point is at one of its ends); the trunk and leg tests run with the link's
    spheres on the samples whose link bounding box meets the obstacle's (per leg, then per
    segment).
    """
    ok = np.ones(len(arm.p_ee_B), dtype=bool)
    ends = np.concatenate((arm.p_joints_B, arm.p_tip_B[:, None]), axis=1)
    if len(radii) != ends.shape[1] - 1:
        raise ConfigError(f"{len(radii)} link radii for an arm of {ends.shape[1] - 1} links")
    half, centre = obstacles.trunk_half, obstacles.trunk_centre
    trunk_box = (centre - half, centre + half)
    legs: dict[str, list[Capsule]] = {}
    for cap in obstacles.capsules:
        legs.setdefault(cap.group, []).append(cap)
    for k in range(1, len(radii)):  # the first link (k = 0) is not checked
        radius = float(radii[k])
        a, b = ends[:, k], ends[:, k + 1]
        ok &= np.minimum(a[:, 2], b[:, 2]) - radius >= obstacles.ground_z
        lo, hi = np.minimum(a, b) - radius, np.maximum(a, b) + radius
        rows = np.flatnonzero(ok & _overlap(lo, hi, trunk_box))
        if rows.size:
            centres = _spheres(a[rows], b[rows], radius)
            sd = box_signed_distance(centres - centre, half) - radius
            if k == 1:  # the shoulder housing around the second joint, fixed by the mount
                near = np.linalg.norm(centres - a[rows, None], axis=-1) < SHOULDER_CLEARANCE
                sd = np.where(near, np.inf, sd)
            ok[rows] &= sd.min(axis=1) > 0
        for caps in legs.values():
            rows = np.flatnonzero(ok & _overlap(lo, hi, _aabb(caps)))
            for cap in caps if rows.size else ():
                sub = rows[ok[rows] & _overlap(lo[rows], hi[rows], _aabb((cap,)))]
                if sub.size:
                    d = segment_distance(_spheres(a[sub], b[sub], radius), cap.a, cap.b)
                    ok[sub] &= d.min(axis=1) > cap.radius + radius
    return ok


def hand_contacts(arm: ArmPoints, ground_z: float, band: float, radius: float) -> np.ndarray:
    """x-y [m] (M, 2) of the hand's lowest point where it is less than ``band`` above the ground.

    The hand is the last link's capsule (HyArm: ``wrist_fe``; radius r = ``radius``): its lowest
    point lies under the lower of its two ends, at that end's height less r.
    """
    a, b = arm.p_joints_B[:, -1], arm.p_tip_B
    low = np.where((a[:, 2] <= b[:, 2])[:, None], a, b)
    z_low = low[:, 2] - radius
    return low[(z_low >= ground_z) & (z_low < ground_z + band), :2]
