"""Workspace analysis, part 1: batched arm kinematics and the collision checks against the
trunk, the standing legs and the ground (rules in :mod:`quadarm.analysis.workspace`)."""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from quadarm.errors import ConfigError
from quadarm.robots import hyarm, hyq
from quadarm.robots.mounts import DEFAULT_MOUNT, Mount
from quadarm.robots.urdf_xml import rpy_to_matrix

#: Probability that a sampled joint sits at its lower (and, separately, its upper) limit.
LIMIT_FRACTION = 0.1
#: Part of ``shoulder_fe`` next to the SFE centre not checked against the trunk [m].
SHOULDER_CLEARANCE = 0.05
#: Table I ranges [rad], chain order SAA … WFE.
Q_LOWER = np.array([j.lower for j in hyarm.JOINTS])
Q_UPPER = np.array([j.upper for j in hyarm.JOINTS])
#: Samples per FK/collision batch (≈ 60 MB of temporaries each).
_BATCH = 2**16
Placement = tuple[np.ndarray, np.ndarray]  # (R 3×3, p 3): a fixed transform


# ---------------------------------------------------------------------------------------------
# Batched kinematics


def chain_fk_z(
    placements: Sequence[Placement], q: np.ndarray, base: Placement | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics of a serial chain of revolute joints about their local z, batched.

    ``placements[k] = (R_k, p_k)`` is joint k's fixed origin in the frame of joint k−1 (in the
    chain's root frame for k = 0), as in URDF; ``base`` maps the root frame into the output frame.
    With T_k = base · Π_{i≤k} [R_i, p_i] · Rz(q_i), returns the joint origins (N, n, 3) and the
    rotation of the last joint frame (N, 3, 3).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n_samples, n_joints = q.shape
    if n_joints != len(placements):
        raise ConfigError(f"q has {n_joints} columns; the chain has {len(placements)} joints")
    rot_base, p_base = base if base is not None else (np.eye(3), np.zeros(3))
    rot = np.broadcast_to(np.asarray(rot_base, dtype=float), (n_samples, 3, 3))
    pos = np.broadcast_to(np.asarray(p_base, dtype=float), (n_samples, 3))
    origins = np.empty((n_samples, n_joints, 3))
    for k, (rot_k, p_k) in enumerate(placements):
        pos = pos + rot @ np.asarray(p_k, dtype=float)
        rot = rot @ np.asarray(rot_k, dtype=float)
        origins[:, k] = pos
        c, s = np.cos(q[:, k])[:, None], np.sin(q[:, k])[:, None]
        x_axis, y_axis = rot[:, :, 0], rot[:, :, 1]
        rot = np.stack((c * x_axis + s * y_axis, c * y_axis - s * x_axis, rot[:, :, 2]), axis=2)
    return origins, rot


ARM_PLACEMENTS: tuple[Placement, ...] = tuple(
    (rpy_to_matrix(j.rpy), np.array(j.xyz)) for j in hyarm.JOINTS
)
#: End of the last link's capsule in the WFE frame (as :mod:`quadarm.robots.hyarm` builds it).
TIP_XYZ = np.asarray(hyarm.link_segment(len(hyarm.JOINTS) - 1)[0])


@dataclass(frozen=True)
class ArmPoints:
    """Arm geometry for N configurations, trunk frame B [m].

    Attributes:
        p_joints_B: the six joint origins (N, 6, 3); link k runs from joint k to joint k+1.
        p_ee_B: end-effector positions (N, 3).
        p_tip_B: end of the last link's capsule (N, 3).
    """

    p_joints_B: np.ndarray
    p_ee_B: np.ndarray
    p_tip_B: np.ndarray


def arm_fk(q: np.ndarray, mount: Mount) -> ArmPoints:
    """Batched arm kinematics in the trunk frame for joint angles q (N, 6) [rad]."""
    origins, rot = chain_fk_z(ARM_PLACEMENTS, q, (mount.rotation, np.array(mount.xyz)))
    last = origins[:, -1]
    return ArmPoints(origins, last + rot @ np.array(hyarm.EE_XYZ), last + rot @ TIP_XYZ)


def joint_batches(
    n: int, seed: int = 0, batch: int = _BATCH, limit_fraction: float = LIMIT_FRACTION
) -> Iterator[np.ndarray]:
    """``n`` configurations [rad] within Table I, in batches (≤ batch, 6): boundary-weighted Sobol.

    One scrambled Sobol sequence in [0, 1)⁶ (so a run with 2n samples contains the n of a run
    with n); each coordinate u becomes clip((u − f) / (1 − 2f), 0, 1): the joint sits at its lower
    limit with probability f, at its upper limit with probability f, uniform in between.
    """
    batch = 1 << max(math.ceil(math.log2(max(batch, 2))), 1)  # Sobol balance: powers of 2
    sobol = qmc.Sobol(len(Q_LOWER), rng=np.random.default_rng(seed))
    for start in range(0, n, batch):
        unit = sobol.random(batch)[: n - start]
        unit = np.clip((unit - limit_fraction) / (1.0 - 2.0 * limit_fraction), 0.0, 1.0)
        yield np.minimum(Q_LOWER + unit * (Q_UPPER - Q_LOWER), Q_UPPER)  # no rounding past a limit


def sample_joints(n: int, seed: int = 0, limit_fraction: float = LIMIT_FRACTION) -> np.ndarray:
    """All of :func:`joint_batches` as one array (n, 6) [rad]."""
    return np.concatenate(list(joint_batches(n, seed, _BATCH, limit_fraction)))


def arm_reach() -> float:
    """Upper bound of the distance from the arm base to any arm point [m]."""
    lengths = sum(float(np.linalg.norm(p)) for _, p in ARM_PLACEMENTS[1:])
    return lengths + float(np.linalg.norm(TIP_XYZ)) + max(li.capsule_radius for li in hyarm.LINKS)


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
    """One leg's chain: HAA, HFE, KFE placements, the foot in the KFE frame, home and limits."""

    leg: str
    placements: tuple[Placement, ...]
    p_foot_kfe: np.ndarray
    home: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def points(self, q: np.ndarray) -> np.ndarray:
        """HAA, HFE, KFE origins and the foot (N, 4, 3), trunk frame, for q (N, 3) [rad]."""
        origins, rot = chain_fk_z(self.placements, q)
        foot = origins[:, -1] + rot @ self.p_foot_kfe
        return np.concatenate((origins, foot[:, None]), axis=1)


@functools.cache
def lower_leg_radius() -> float:
    """Radius of the lower-leg collision cylinder of the HyQ file [m]."""
    for link in hyq.load_hyq_tree().findall("link"):
        if link.get("name", "").endswith("_lowerleg"):
            cyl = link.find("collision/geometry/cylinder")
            if cyl is not None:
                return float(cyl.get("radius", "0"))
    raise ConfigError("the HyQ description has no lower-leg collision cylinder")  # pragma: no cover


def leg_radii() -> tuple[float, float, float]:
    """Radii of the leg segments HAA→HFE, HFE→KFE, KFE→foot [m]."""
    return (hyq.UPPER_LEG_RADIUS, hyq.UPPER_LEG_RADIUS, lower_leg_radius())


@functools.cache
def leg_chains() -> dict[str, LegChain]:
    """The four legs' chains, read with Pinocchio from the composite description."""
    import pinocchio as pin

    from quadarm.robots.description import build_description

    desc = build_description(DEFAULT_MOUNT)
    model = pin.buildModelFromXML(desc.urdf)
    out = {}
    for leg in desc.legs:
        names = desc.leg_joints[leg]
        placements = tuple(
            (np.array(jp.rotation), np.array(jp.translation))
            for jp in (model.jointPlacements[model.getJointId(n)] for n in names)
        )
        frame = model.frames[model.getFrameId(desc.foot_frames[leg])]
        if model.names[frame.parentJoint] != names[-1]:  # pragma: no cover
            raise ConfigError(f"foot frame of {leg} is not attached to {names[-1]}")
        out[leg] = LegChain(
            leg,
            placements,
            np.array(frame.placement.translation),
            np.array([desc.home[n] for n in names]),
            np.array([desc.limits[n].lower for n in names]),
            np.array([desc.limits[n].upper for n in names]),
        )
    return out


@dataclass(frozen=True)
class Obstacles:
    """What the arm must not hit at the standing pose, trunk frame B.

    Attributes:
        trunk_half: half extents of the trunk box centred on the trunk origin [m].
        capsules: leg segments and feet at ``home``.
        ground_z: height of the ground plane [m] (lowest foot point).
    """

    trunk_half: np.ndarray
    capsules: tuple[Capsule, ...]
    ground_z: float


@functools.cache
def standing_obstacles() -> Obstacles:
    """Trunk box, legs at the ``home`` standing pose and the ground under the feet."""
    capsules = []
    foot_z = []
    for leg, chain in leg_chains().items():
        pts = chain.points(chain.home[None])[0]
        for k, (seg, radius) in enumerate(zip(("hip", "upper", "lower"), leg_radii(), strict=True)):
            capsules.append(Capsule(f"{leg}_{seg}", leg, pts[k], pts[k + 1], radius))
        capsules.append(Capsule(f"{leg}_foot", leg, pts[3], pts[3], hyq.FOOT_RADIUS))
        foot_z.append(pts[3, 2])
    ground_z = float(min(foot_z) - hyq.FOOT_RADIUS)
    return Obstacles(np.array(hyq.TRUNK_BOX) / 2, tuple(capsules), ground_z)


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


def _spheres(a: np.ndarray, b: np.ndarray, radius: float) -> np.ndarray:
    """Centres (M, m, 3) of spheres along the segments a→b (M, 3), at most radius/2 apart."""
    length = float(np.linalg.norm(b[0] - a[0]))  # the same for every sample: fixed by the design
    t = np.linspace(0.0, 1.0, math.ceil(length / (radius / 2)) + 1)
    return a[:, None] + t[None, :, None] * (b - a)[:, None]


def _aabb(caps: Sequence[Capsule]) -> tuple[np.ndarray, np.ndarray]:
    lo = np.min([np.minimum(c.a, c.b) - c.radius for c in caps], axis=0)
    hi = np.max([np.maximum(c.a, c.b) + c.radius for c in caps], axis=0)
    return lo, hi


def _overlap(lo: np.ndarray, hi: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    return np.all((lo < box[1]) & (hi > box[0]), axis=-1)


def collision_free(arm: ArmPoints, obstacles: Obstacles) -> np.ndarray:
    """Mask (N,) of the configurations in which no arm link hits the trunk, a leg or the ground.

    Per link: the ground test is exact (a capsule's lowest point is at one of its ends); the trunk
    and leg tests run with the link's spheres on the samples whose link bounding box meets the
    obstacle's (per leg, then per segment).
    """
    ok = np.ones(len(arm.p_ee_B), dtype=bool)
    ends = np.concatenate((arm.p_joints_B, arm.p_tip_B[:, None]), axis=1)
    half = obstacles.trunk_half
    legs: dict[str, list[Capsule]] = {}
    for cap in obstacles.capsules:
        legs.setdefault(cap.group, []).append(cap)
    for k in range(1, len(hyarm.LINKS)):  # shoulder_aa (k = 0) is not checked
        radius = hyarm.LINKS[k].capsule_radius
        a, b = ends[:, k], ends[:, k + 1]
        ok &= np.minimum(a[:, 2], b[:, 2]) - radius >= obstacles.ground_z
        lo, hi = np.minimum(a, b) - radius, np.maximum(a, b) + radius
        rows = np.flatnonzero(ok & _overlap(lo, hi, (-half, half)))
        if rows.size:
            centres = _spheres(a[rows], b[rows], radius)
            sd = box_signed_distance(centres, half) - radius
            if k == 1:  # the shoulder housing around the SFE centre, fixed by the mount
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


def hand_contacts(arm: ArmPoints, ground_z: float, band: float) -> np.ndarray:
    """x-y [m] (M, 2) of the hand's lowest point where it is less than ``band`` above the ground.

    The hand is the last link's capsule (``wrist_fe``, radius r): its lowest point lies under the
    lower of its two ends, at that end's height less r.
    """
    a, b = arm.p_joints_B[:, -1], arm.p_tip_B
    low = np.where((a[:, 2] <= b[:, 2])[:, None], a, b)
    z_low = low[:, 2] - hyarm.LINKS[-1].capsule_radius
    return low[(z_low >= ground_z) & (z_low < ground_z + band), :2]
