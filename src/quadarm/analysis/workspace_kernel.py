"""The workspace analysis's per-sample work compiled: :func:`arm_fk` and :func:`collision_free`
of :mod:`quadarm.analysis.workspace_geometry`, one pass over the samples each.

The NumPy functions stay the reference (tests/test_workspace.py compares the two on every
mount). They build their results array by array (a batch of 2¹⁶ samples makes ≈ 60 MB of
temporaries), which made the three mounts' 2²¹ samples ≈ 22 s of one core; these loops take
each sample through the chain and its collision tests at once.

Arithmetic, in NumPy's order where NumPy's is elementwise (the rotations' turns, the capsules'
spheres, the distances, the box test); the matrix products (``rot @ p``, ``(p − a) @ ab``) are
plain sums here and BLAS calls in NumPy, so the two can differ in the last bit of a coordinate.
A sample lands in another voxel, or flips a collision test, only where a coordinate sits on a
voxel face or a distance on its threshold to the last bit: over the three mounts' 2²¹ samples
each the metrics are the NumPy path's exactly (tests/test_workspace.py checks the mask and the
voxels on 2¹⁶ samples per mount).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from quadarm.analysis.workspace_geometry import (
    SHOULDER_CLEARANCE,
    SPHERE_TOLERANCE,
    ArmChain,
    ArmPoints,
    Obstacles,
    _aabb,
)

#: Axis codes: a joint's axis as the kernel dispatches on it (z, x, y as in ``_turn``; other).
_AXES: dict[tuple[float, ...], int] = {(0.0, 0.0, 1.0): 0, (1.0, 0.0, 0.0): 1, (0.0, 1.0, 0.0): 2}


def arm_points(q: np.ndarray, chain: ArmChain) -> ArmPoints:
    """:func:`~quadarm.analysis.workspace_geometry.arm_fk`, compiled."""
    q = np.ascontiguousarray(np.atleast_2d(q), dtype=float)
    n = chain.n
    if q.shape[1] != n:
        from quadarm.errors import ConfigError

        raise ConfigError(f"q has {q.shape[1]} columns; the chain has {n} joints")
    rot_base, p_base = chain.base if chain.base is not None else (np.eye(3), np.zeros(3))
    rots = np.array([np.asarray(r, dtype=float) for r, _ in chain.placements]).reshape(n, 3, 3)
    ps = np.array([np.asarray(p, dtype=float) for _, p in chain.placements]).reshape(n, 3)
    codes = np.array([_AXES.get(tuple(float(v) for v in a), 3) for a in chain.axes])
    turns = np.empty((n, 3, 3))  # the general axes' Rodrigues terms: [u]× and u uᵀ
    outers = np.empty((n, 3, 3))
    for k, a in enumerate(chain.axes):
        u = np.asarray(a, dtype=float) / np.linalg.norm(a)
        turns[k] = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
        outers[k] = np.outer(u, u)
    origins = np.empty((len(q), n, 3))
    ee, tip = np.empty((len(q), 3)), np.empty((len(q), 3))
    _fk(q, np.asarray(rot_base, dtype=float), np.asarray(p_base, dtype=float), rots, ps, codes,
        turns, outers, np.asarray(chain.ee_xyz, dtype=float),
        np.asarray(chain.tip_xyz, dtype=float), origins, ee, tip)  # fmt: skip
    return ArmPoints(origins, ee, tip)


@nb.njit(cache=True, nogil=True)
def _mat_vec(R: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    for i in range(3):
        out[i] = R[i, 0] * p[0] + R[i, 1] * p[1] + R[i, 2] * p[2]


@nb.njit(cache=True, nogil=True)
def _fk(q, rot_base, p_base, rots, ps, codes, turns, outers, ee_xyz, tip_xyz, origins, ee, tip):  # type: ignore[no-untyped-def]
    """chain_fk and arm_fk for every sample: ``pos += rot p_k``, ``rot = rot R_k``, the origin,
    then ``rot = rot · R(a_k, q_k)`` (``_turn``'s column formulas for z, x, y; Rodrigues)."""
    n = q.shape[1]
    R = np.empty((3, 3))
    T = np.empty((3, 3))
    M = np.empty((3, 3))
    v = np.empty(3)
    pos = np.empty(3)
    for s in range(q.shape[0]):
        R[:] = rot_base
        pos[:] = p_base
        for k in range(n):
            _mat_vec(R, ps[k], v)
            for i in range(3):
                pos[i] = pos[i] + v[i]
            for i in range(3):
                for j in range(3):
                    T[i, j] = (
                        R[i, 0] * rots[k, 0, j] + R[i, 1] * rots[k, 1, j] + R[i, 2] * rots[k, 2, j]
                    )
            origins[s, k] = pos
            c, sn = np.cos(q[s, k]), np.sin(q[s, k])
            code = codes[k]
            for i in range(3):
                x, y, z = T[i, 0], T[i, 1], T[i, 2]
                if code == 0:
                    R[i, 0], R[i, 1], R[i, 2] = c * x + sn * y, c * y - sn * x, z
                elif code == 1:
                    R[i, 0], R[i, 1], R[i, 2] = x, c * y + sn * z, c * z - sn * y
                elif code == 2:
                    R[i, 0], R[i, 1], R[i, 2] = c * x - sn * z, y, sn * x + c * z
            if code == 3:
                for i in range(3):
                    for j in range(3):
                        eye = 1.0 if i == j else 0.0
                        M[i, j] = c * eye + sn * turns[k, i, j] + (1 - c) * outers[k, i, j]
                for i in range(3):
                    for j in range(3):
                        R[i, j] = T[i, 0] * M[0, j] + T[i, 1] * M[1, j] + T[i, 2] * M[2, j]
        _mat_vec(R, ee_xyz, v)
        for i in range(3):
            ee[s, i] = pos[i] + v[i]
        _mat_vec(R, tip_xyz, v)
        for i in range(3):
            tip[s, i] = pos[i] + v[i]


def free_mask(arm: ArmPoints, obstacles: Obstacles, radii: np.ndarray) -> np.ndarray:
    """:func:`~quadarm.analysis.workspace_geometry.collision_free`, compiled."""
    ends = np.ascontiguousarray(np.concatenate((arm.p_joints_B, arm.p_tip_B[:, None]), axis=1))
    radii = np.asarray(radii, dtype=float)
    if len(radii) != ends.shape[1] - 1:
        from quadarm.errors import ConfigError

        raise ConfigError(f"{len(radii)} link radii for an arm of {ends.shape[1] - 1} links")
    groups: dict[str, list] = {}
    for cap in obstacles.capsules:
        groups.setdefault(cap.group, []).append(cap)
    caps = [c for group in groups.values() for c in group]  # grouped, in the groups' order
    group_of = np.array([i for i, group in enumerate(groups.values()) for _ in group])
    group_box = np.array([np.stack(_aabb(group)) for group in groups.values()]).reshape(-1, 2, 3)
    cap_box = np.array([np.stack(_aabb((c,))) for c in caps]).reshape(-1, 2, 3)
    cap_a = np.array([c.a for c in caps], dtype=float).reshape(-1, 3)
    cap_ab = np.array([c.b - c.a for c in caps], dtype=float).reshape(-1, 3)
    cap_den = np.array([float((c.b - c.a) @ (c.b - c.a)) for c in caps])
    cap_r = np.array([c.radius for c in caps], dtype=float)
    half = np.asarray(obstacles.trunk_half, dtype=float)
    centre = np.asarray(obstacles.trunk_centre, dtype=float)
    ok = np.empty(len(ends), dtype=np.bool_)
    _free(ends, radii, float(obstacles.ground_z), half, centre, centre - half, centre + half,
          group_of, group_box, cap_box, cap_a, cap_ab, cap_den, cap_r, SHOULDER_CLEARANCE,
          SPHERE_TOLERANCE, ok)  # fmt: skip
    return ok


@nb.njit(cache=True, nogil=True)
def _overlaps(lo: np.ndarray, hi: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray) -> bool:
    for i in range(3):
        if not (lo[i] < box_hi[i] and hi[i] > box_lo[i]):
            return False
    return True


@nb.njit(cache=True, nogil=True)
def _count(a: np.ndarray, b: np.ndarray, r: float, tolerance: float) -> int:
    """sphere_count of the link a→b: linspace(0, 1, that) along it (the first is a, the last b)."""
    length = math.sqrt((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 + (b[2] - a[2]) ** 2)
    return math.ceil(length / (r / 2) - tolerance) + 1


@nb.njit(cache=True, nogil=True)
def _t(j: int, m: int) -> float:
    """``np.linspace(0, 1, m)[j]``: ``j · (1 / (m − 1)) + 0``, the last exactly 1 (m = 1: 0)."""
    if m == 1:
        return 0.0
    if j == m - 1:
        return 1.0
    return j * (1.0 / (m - 1)) + 0.0


@nb.njit(cache=True, nogil=True)
def _free(ends, radii, ground_z, half, centre, trunk_lo, trunk_hi, group_of, group_box, cap_box,  # type: ignore[no-untyped-def]
          cap_a, cap_ab, cap_den, cap_r, clearance, tolerance, ok):  # fmt: skip
    """collision_free per sample, its tests in its order; a sample stops at its first hit."""
    lo = np.empty(3)
    hi = np.empty(3)
    cen = np.empty(3)
    n_caps = cap_a.shape[0]
    n_groups = group_box.shape[0]
    for s in range(ends.shape[0]):
        free = True
        for k in range(1, radii.shape[0]):
            if not free:
                break
            r = radii[k]
            a, b = ends[s, k], ends[s, k + 1]
            if not (min(a[2], b[2]) - r >= ground_z):
                free = False
                break
            for i in range(3):
                lo[i] = min(a[i], b[i]) - r
                hi[i] = max(a[i], b[i]) + r
            m = -1  # the link's spheres, counted where a test needs them
            if _overlaps(lo, hi, trunk_lo, trunk_hi):
                m = _count(a, b, r, tolerance)
                sd_min = np.inf
                for j in range(m):
                    t = _t(j, m)
                    for i in range(3):
                        cen[i] = a[i] + t * (b[i] - a[i])
                    d0 = abs(cen[0] - centre[0]) - half[0]
                    d1 = abs(cen[1] - centre[1]) - half[1]
                    d2 = abs(cen[2] - centre[2]) - half[2]
                    e0, e1, e2 = max(d0, 0.0), max(d1, 0.0), max(d2, 0.0)
                    sd = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) + min(max(d0, d1, d2), 0.0) - r
                    if k == 1:
                        u0, u1, u2 = cen[0] - a[0], cen[1] - a[1], cen[2] - a[2]
                        if math.sqrt(u0 * u0 + u1 * u1 + u2 * u2) < clearance:
                            sd = np.inf
                    sd_min = min(sd_min, sd)
                if not sd_min > 0:
                    free = False
                    break
            for g in range(n_groups):
                if not free or not _overlaps(lo, hi, group_box[g, 0], group_box[g, 1]):
                    continue
                for c in range(n_caps):
                    if group_of[c] != g or not free:
                        continue
                    if not _overlaps(lo, hi, cap_box[c, 0], cap_box[c, 1]):
                        continue
                    if m < 0:
                        m = _count(a, b, r, tolerance)
                    d_min = np.inf
                    for j in range(m):
                        t = _t(j, m)
                        w0 = a[0] + t * (b[0] - a[0]) - cap_a[c, 0]
                        w1 = a[1] + t * (b[1] - a[1]) - cap_a[c, 1]
                        w2 = a[2] + t * (b[2] - a[2]) - cap_a[c, 2]
                        ab0, ab1, ab2 = cap_ab[c, 0], cap_ab[c, 1], cap_ab[c, 2]
                        u = 0.0
                        if cap_den[c] != 0.0:
                            u = min(max((w0 * ab0 + w1 * ab1 + w2 * ab2) / cap_den[c], 0.0), 1.0)
                        x0, x1, x2 = w0 - u * ab0, w1 - u * ab1, w2 - u * ab2
                        d_min = min(d_min, math.sqrt(x0 * x0 + x1 * x1 + x2 * x2))
                    if not d_min > cap_r[c] + r:
                        free = False
        ok[s] = free
