"""Workspace of the arm on each mount: the paper's Section III-C (Figs. 3–4), measured.

For one :class:`~quadarm.robots.mounts.Mount`:

1. the arm's joint space is sampled within the Table I ranges (:func:`sample_joints`: a
   scrambled Sobol sequence over all six joints, each joint held at a limit with probability
   :data:`LIMIT_FRACTION` per side, so that the faces of the joint box, whose images bound the
   workspace, get samples of their own);
2. a batched forward kinematics of the six z-axis joints (:func:`arm_fk`) gives the joint
   origins and the end effector (EE) in the trunk frame B;
3. configurations in which an arm link hits the trunk box, a leg at the standing pose or the
   ground are discarded (:func:`collision_free`);
4. the remaining EE positions are voxelised, one-voxel gaps between samples closed, and the set
   measured (:func:`measure`).

Collision rules (``docs/workspace.md`` explains them):

* every arm link after ``shoulder_aa`` is its capsule (segment and ``capsule_radius``); against
  the trunk and the legs it is approximated by spheres at most half a radius apart;
* ``shoulder_aa`` is not checked: it only spins about the SAA axis, so it fills the same place in
  every configuration (a property of the mount, not of a configuration). Nor are the first
  :data:`SHOULDER_CLEARANCE` metres of ``shoulder_fe`` checked against the trunk: they turn about
  the SFE centre, which the mount fixes;
* trunk: the box :data:`~quadarm.robots.hyq.TRUNK_BOX`; legs at ``home``: capsules HAA→HFE,
  HFE→KFE (upper-leg radius), KFE→foot (the file's lower-leg radius) and the foot sphere;
* ground: the plane through the lowest foot point at ``home``; every checked link's capsule must
  stay above it (touching allowed; exact for capsules).

The ground is *reached* where the hand (the ``wrist_fe`` capsule, which carries the EE frame on
its axis) touches it: its lowest point less than one voxel above the ground.

Plotting lives in :mod:`quadarm.analysis.workspace_plots`.
"""

from __future__ import annotations

import functools
import json
import math
import time
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage
from scipy.stats import qmc

from quadarm.errors import ConfigError, check_positive, check_range
from quadarm.robots import hyarm, hyq
from quadarm.robots.mounts import DEFAULT_MOUNT, MOUNTS, Mount, get_mount
from quadarm.robots.urdf_xml import rpy_to_matrix

#: Default joint-space samples per mount: doubling it changes each metric by ≤ 2 % of its value
#: (small regions: by < 0.001 m³); the convergence study is in ``docs/workspace.md``.
DEFAULT_SAMPLES = 2**21
#: Default voxel edge [m].
DEFAULT_VOXEL = 0.02
#: Probability that a sampled joint sits at its lower (and, separately, its upper) limit.
LIMIT_FRACTION = 0.1
#: Part of ``shoulder_fe`` next to the SFE centre not checked against the trunk [m].
SHOULDER_CLEARANCE = 0.05
#: Samples of each front leg's joint space for its swing volume.
LEG_SWING_SAMPLES = 2**15
#: Samples per FK/collision batch (≈ 60 MB of temporaries each).
_BATCH = 2**16
_THREADS = 2

#: Table I ranges [rad], chain order SAA … WFE.
Q_LOWER = np.array([j.lower for j in hyarm.JOINTS])
Q_UPPER = np.array([j.upper for j in hyarm.JOINTS])
#: Keys of every mount's metrics (``metrics.json``), in table order.
METRIC_KEYS: tuple[str, ...] = (
    "volume_m3",
    "front_volume_m3",
    "above_volume_m3",
    "below_volume_m3",
    "front_above_volume_m3",
    "uniformity",
    "lateral_symmetry",
    "ground_reach_area_m2",
    "reaches_ground",
    "leg_overlap_m3",
    "leg_overlap_left_m3",
    "leg_overlap_right_m3",
    "collision_free_fraction",
    "samples",
    "voxel_m",
    "seconds",
)

Placement = tuple[np.ndarray, np.ndarray]  # (R 3×3, p 3): a fixed transform
Metrics = dict[str, float | int | bool]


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


# ---------------------------------------------------------------------------------------------
# Voxels


@dataclass(frozen=True)
class VoxelGrid:
    """A dense grid of cubic voxels of edge ``voxel`` [m].

    Voxel ``idx`` spans ``origin + (lo + idx)·voxel`` to ``origin + (lo + idx + 1)·voxel`` on
    each axis. :meth:`around` puts ``origin = (0, 0, ground_z)``, so the y range is symmetric
    about 0 (mirroring y → −y is ``occ[:, ::-1]``) and layer ``−lo[2]`` is the band
    [ground_z, ground_z + voxel) just above the ground.
    """

    voxel: float
    origin: tuple[float, float, float]
    lo: tuple[int, int, int]
    shape: tuple[int, int, int]

    @classmethod
    def around(
        cls, centre: Sequence[float], radius: float, voxel: float, ground_z: float = 0.0
    ) -> VoxelGrid:
        """A grid holding the ball of ``radius`` [m] around ``centre`` [m]."""
        origin = np.array([0.0, 0.0, ground_z])
        c = np.asarray(centre, dtype=float) - origin
        lo = np.floor((c - radius) / voxel).astype(int)
        hi = np.ceil((c + radius) / voxel).astype(int)
        half_y = int(max(-lo[1], hi[1], 1))
        return cls(
            voxel,
            (0.0, 0.0, float(ground_z)),
            (int(lo[0]), -half_y, int(lo[2])),
            (int(hi[0] - lo[0]), 2 * half_y, int(hi[2] - lo[2])),
        )

    def mark(self, occ: np.ndarray, points: np.ndarray) -> None:
        """Set, in place, the voxels of ``occ`` that hold a point (points outside are dropped)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3) - np.array(self.origin)
        idx = np.floor(p / self.voxel).astype(np.int64) - np.array(self.lo)
        idx = idx[np.all((idx >= 0) & (idx < np.array(self.shape)), axis=1)]
        occ[idx[:, 0], idx[:, 1], idx[:, 2]] = True

    def occupancy(self, points: np.ndarray) -> np.ndarray:
        """Boolean grid: True where a point falls in the voxel."""
        occ = np.zeros(self.shape, dtype=bool)
        self.mark(occ, points)
        return occ

    def centres(self, axis: int) -> np.ndarray:
        """Voxel centre coordinates along ``axis`` [m]."""
        return self.origin[axis] + (self.lo[axis] + np.arange(self.shape[axis]) + 0.5) * self.voxel

    def extent(self, axis: int) -> tuple[float, float]:
        """(min, max) coordinate of the grid along ``axis`` [m]."""
        low = self.origin[axis] + self.lo[axis] * self.voxel
        return low, low + self.shape[axis] * self.voxel


def close_gaps(occ: np.ndarray) -> np.ndarray:
    """Morphological closing with the 3×3×3 cube: fills gaps of one voxel between samples."""
    return ndimage.binary_closing(occ, structure=np.ones((3, 3, 3), dtype=bool))


def volume(occ: np.ndarray, voxel: float) -> float:
    """Occupied volume [m³]."""
    return float(np.count_nonzero(occ)) * voxel**3


def lateral_symmetry(occ: np.ndarray) -> float:
    """Voxel IoU of the set and its mirror about y = 0: |V ∩ m(V)| / |V ∪ m(V)| ∈ [0, 1]."""
    mirror = occ[:, ::-1]
    union = int(np.count_nonzero(occ | mirror))
    return float(np.count_nonzero(occ & mirror)) / union if union else 1.0


def region_volumes(occ: np.ndarray, grid: VoxelGrid, trunk_half: np.ndarray) -> dict[str, float]:
    """Volumes [m³] of the voxels whose centre is in front of (x > trunk front face), above
    (z > trunk top), below (z < trunk bottom), and both in front and above the trunk box."""
    front = grid.centres(0) > trunk_half[0]
    z = grid.centres(2)
    above, below = z > trunk_half[2], z < -trunk_half[2]
    per_xz = occ.sum(axis=1)
    v3 = grid.voxel**3
    return {
        "front_volume_m3": float(per_xz[front].sum()) * v3,
        "above_volume_m3": float(per_xz[:, above].sum()) * v3,
        "below_volume_m3": float(per_xz[:, below].sum()) * v3,
        "front_above_volume_m3": float(per_xz[front][:, above].sum()) * v3,
    }


def uniformity(front: float, above: float, below: float) -> float:
    """min / max of the three region volumes: 1 when equal, 0 when one of them is empty."""
    top = max(front, above, below)
    return min(front, above, below) / top if top > 0 else 0.0


def ground_cells(p_xy: np.ndarray, grid: VoxelGrid) -> np.ndarray:
    """Boolean x-y grid (the grid's x and y cells) of the ground points p_xy (M, 2) [m]."""
    flat = VoxelGrid(grid.voxel, grid.origin, (grid.lo[0], grid.lo[1], 0), (*grid.shape[:2], 1))
    p = np.column_stack((p_xy, np.full(len(p_xy), grid.origin[2])))
    return close_gaps_2d(flat.occupancy(p)[:, :, 0])


def close_gaps_2d(cells: np.ndarray) -> np.ndarray:
    """Closing with the 3×3 square: fills gaps of one cell between samples."""
    return ndimage.binary_closing(cells, structure=np.ones((3, 3), dtype=bool))


def ball(radius: float, voxel: float) -> np.ndarray:
    """Structuring element: the voxel offsets whose centre lies within ``radius`` [m]."""
    r = max(math.floor(radius / voxel), 0)
    o = np.arange(-r, r + 1)
    xx, yy, zz = np.meshgrid(o, o, o, indexing="ij")
    return (xx**2 + yy**2 + zz**2) * voxel**2 <= radius**2 + 1e-12


def _leg_swing_points(leg: str, n: int, spacing: float) -> np.ndarray:
    chain = leg_chains()[leg]
    unit = qmc.Sobol(3, rng=np.random.default_rng(1)).random_base2(max(math.ceil(math.log2(n)), 1))
    unit = np.clip((unit - LIMIT_FRACTION) / (1.0 - 2.0 * LIMIT_FRACTION), 0.0, 1.0)
    pts = chain.points(chain.lower + unit * (chain.upper - chain.lower))
    segments = []
    for k in range(3):
        length = float(np.linalg.norm(pts[0, k + 1] - pts[0, k]))
        t = np.linspace(0.0, 1.0, math.ceil(length / spacing) + 1)
        segments.append(pts[:, k, None] + t[None, :, None] * (pts[:, k + 1] - pts[:, k])[:, None])
    return np.concatenate(segments, axis=1).reshape(-1, 3)


@functools.cache
def leg_swing(grid: VoxelGrid, leg: str, n: int = LEG_SWING_SAMPLES) -> np.ndarray:
    """Voxels swept by one leg over its joint ranges (read-only; cached per grid).

    The axes of the hip, upper- and lower-leg segments of ``n`` boundary-weighted Sobol samples
    of (HAA, HFE, KFE) are marked every half voxel, one-voxel gaps are closed, and the set is
    dilated by the upper-leg radius.
    """
    occ = close_gaps(grid.occupancy(_leg_swing_points(leg, n, grid.voxel / 2)))
    occ = ndimage.binary_dilation(occ, structure=ball(hyq.UPPER_LEG_RADIUS, grid.voxel))
    occ.flags.writeable = False
    return occ


# ---------------------------------------------------------------------------------------------
# One mount


@dataclass(frozen=True)
class MountWorkspace:
    """The workspace of one mount: its voxels, a sample of EE points and the metrics.

    Attributes:
        mount: the mount analysed.
        grid: the voxel grid.
        occupancy: the workspace voxels (after gap closing).
        ground: the x-y cells where the hand touches the ground (after gap closing).
        p_ee_B: a subsample of the collision-free EE positions (for figures) [m].
        obstacles: trunk, legs and ground used by the collision filter.
        metrics: see ``docs/workspace.md`` (keys :data:`METRIC_KEYS`).
    """

    mount: Mount
    grid: VoxelGrid
    occupancy: np.ndarray
    ground: np.ndarray
    p_ee_B: np.ndarray
    obstacles: Obstacles
    metrics: Metrics


def measure(occ: np.ndarray, ground: np.ndarray, grid: VoxelGrid, obstacles: Obstacles) -> Metrics:
    """The metrics of a workspace: voxels ``occ`` and ground-contact cells ``ground``."""
    voxel = grid.voxel
    regions = region_volumes(occ, grid, obstacles.trunk_half)
    left, right = leg_swing(grid, "LF"), leg_swing(grid, "RF")
    area = float(np.count_nonzero(ground)) * voxel**2
    return {
        "volume_m3": volume(occ, voxel),
        **regions,
        "uniformity": uniformity(
            regions["front_volume_m3"], regions["above_volume_m3"], regions["below_volume_m3"]
        ),
        "lateral_symmetry": lateral_symmetry(occ),
        "ground_reach_area_m2": area,
        "reaches_ground": area > 0,
        "leg_overlap_m3": volume(occ & (left | right), voxel),
        "leg_overlap_left_m3": volume(occ & left, voxel),
        "leg_overlap_right_m3": volume(occ & right, voxel),
    }


def analyse_mount(
    mount: Mount,
    samples: int = DEFAULT_SAMPLES,
    voxel: float = DEFAULT_VOXEL,
    seed: int = 0,
    plot_points: int = 30_000,
) -> MountWorkspace:
    """Sample, filter and measure the workspace of ``mount`` (see the module docstring)."""
    t0 = time.perf_counter()
    obstacles = standing_obstacles()
    grid = VoxelGrid.around(mount.xyz, arm_reach(), voxel, obstacles.ground_z)
    occ = np.zeros(grid.shape, dtype=bool)
    stride = max(samples // plot_points, 1)

    def batch(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        arm = arm_fk(q, mount)
        ok = collision_free(arm, obstacles)
        free = ArmPoints(arm.p_joints_B[ok], arm.p_ee_B[ok], arm.p_tip_B[ok])
        return free.p_ee_B, hand_contacts(free, obstacles.ground_z, voxel)

    n_free = 0
    kept: list[np.ndarray] = []
    contacts: list[np.ndarray] = []

    def collect(result: tuple[np.ndarray, np.ndarray]) -> None:
        nonlocal n_free
        p_ee, p_contact = result
        n_free += len(p_ee)
        grid.mark(occ, p_ee)
        kept.append(p_ee[::stride])
        contacts.append(p_contact)

    with ThreadPoolExecutor(_THREADS) as pool:  # numpy releases the GIL in the heavy parts
        pending: deque[Future[tuple[np.ndarray, np.ndarray]]] = deque()
        for q in joint_batches(samples, seed):
            pending.append(pool.submit(batch, q))
            if len(pending) > 2 * _THREADS:  # bounded memory: a few batches in flight
                collect(pending.popleft().result())
        while pending:
            collect(pending.popleft().result())
    occ = close_gaps(occ)
    ground = ground_cells(np.concatenate(contacts), grid)
    metrics = measure(occ, ground, grid, obstacles)
    metrics.update(
        collision_free_fraction=n_free / samples,
        samples=samples,
        voxel_m=voxel,
        seconds=time.perf_counter() - t0,
    )
    return MountWorkspace(mount, grid, occ, ground, np.concatenate(kept), obstacles, metrics)


# ---------------------------------------------------------------------------------------------
# Configuration and run


@dataclass(frozen=True)
class WorkspaceConfig:
    """Workspace analysis of the arm mounts (paper Section III-C).

    Attributes:
        mount: a paper mount name, a .toml/.json mount file, or ``all`` (the three paper mounts).
        samples: joint-space samples per mount (boundary-weighted Sobol within Table I).
        voxel: voxel edge [m].
        out: folder for metrics.json and the figures; nothing is written when None.
        seed: seed of the Sobol scrambling.
    """

    mount: str = "all"
    samples: int = DEFAULT_SAMPLES
    voxel: float = DEFAULT_VOXEL
    out: Path | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.mount, str) or not self.mount.strip():
            raise ConfigError(f"mount={self.mount!r} must be a mount name, a mount file or 'all'")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int):
            raise ConfigError(f"samples={self.samples!r} must be an integer; valid: 1000 … 2**24")
        check_range("samples", self.samples, 1000, 2**24)
        if isinstance(self.voxel, bool) or not isinstance(self.voxel, int | float):
            raise ConfigError(f"voxel={self.voxel!r} must be a number [m]; valid: 0.005 … 0.1 m")
        check_positive("voxel", self.voxel, "m")
        check_range("voxel", self.voxel, 0.005, 0.1, "m")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed={self.seed!r} must be an integer ≥ 0")
        if isinstance(self.out, str):
            object.__setattr__(self, "out", Path(self.out))
        if self.out is not None and not isinstance(self.out, Path):
            raise ConfigError(f"out={self.out!r} must be a folder path or None")

    def mounts(self) -> tuple[Mount, ...]:
        """The mounts to analyse (an unknown name raises UnknownNameError from get_mount)."""
        if self.mount == "all":
            return tuple(MOUNTS.values())
        return (get_mount(self.mount),)


def analyse(config: WorkspaceConfig) -> dict[str, MountWorkspace]:
    """Every mount of ``config`` analysed, keyed by mount name."""
    return {
        m.name: analyse_mount(m, config.samples, config.voxel, config.seed) for m in config.mounts()
    }


def write_metrics(metrics: dict[str, dict], out: Path) -> Path:
    """Write ``metrics.json`` (an object keyed by mount name) into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "metrics.json"
    path.write_text(json.dumps(metrics, indent=2) + "\n")
    return path


def run_workspace(config: WorkspaceConfig) -> dict[str, dict]:
    """Analyse the mounts; write ``metrics.json`` and the figures into ``config.out`` if given.

    Returns the metrics keyed by mount name (what ``metrics.json`` holds).
    """
    results = analyse(config)
    metrics = {name: dict(r.metrics) for name, r in results.items()}
    if config.out is not None:
        from quadarm.analysis.workspace_plots import write_figures

        write_metrics(metrics, config.out)
        write_figures(results, config.out)
    return metrics


_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("volume_m3", "V [m³]", "{:.3f}"),
    ("front_volume_m3", "front [m³]", "{:.3f}"),
    ("above_volume_m3", "above [m³]", "{:.3f}"),
    ("below_volume_m3", "below [m³]", "{:.3f}"),
    ("uniformity", "uniformity", "{:.2f}"),
    ("lateral_symmetry", "symmetry", "{:.2f}"),
    ("ground_reach_area_m2", "ground [m²]", "{:.3f}"),
    ("reaches_ground", "ground?", "{}"),
    ("leg_overlap_left_m3", "LF overlap [m³]", "{:.3f}"),
    ("leg_overlap_right_m3", "RF overlap [m³]", "{:.3f}"),
)


def _cell(value: object, fmt: str) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return fmt.format(value)


def ranking_table(metrics: dict[str, dict]) -> str:
    """The mounts' metrics as a markdown table, largest workspace first."""
    names = sorted(metrics, key=lambda n: -float(metrics[n].get("volume_m3", 0.0)))
    head = ["mount", *(label for _, label, _ in _COLUMNS)]
    rows = [[n, *(_cell(metrics[n].get(k), f) for k, _, f in _COLUMNS)] for n in names]
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    rule = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(head), rule, *(line(r) for r in rows)])


def convergence(
    mount: Mount, samples: Sequence[int], voxel: float = DEFAULT_VOXEL, seed: int = 0
) -> list[Metrics]:
    """Metrics of ``mount`` at each sample count (the study in ``docs/workspace.md``)."""
    return [analyse_mount(mount, n, voxel, seed).metrics for n in samples]


def main(argv: Sequence[str] | None = None) -> dict[str, dict]:
    """``python -m quadarm.analysis.workspace [--out DIR] …``: run and print the table."""
    import tyro

    config = tyro.cli(WorkspaceConfig, args=argv)
    metrics = run_workspace(config)
    print(ranking_table(metrics))
    print(f"total {sum(float(m['seconds']) for m in metrics.values()):.1f} s")
    return metrics


if __name__ == "__main__":
    main()
