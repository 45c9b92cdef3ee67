"""Support-polygon geometry on flat ground (x-y plane): margins and the CoM target."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from quadarm.errors import SolverError


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (monotone chain) of (n, 2) points."""
    return np.array(_hull(np.asarray(points, dtype=float)[:, :2].tolist()))


def _hull(points: Sequence[Sequence[float]]) -> list[tuple[float, float]]:
    """:func:`convex_hull_2d` on Python floats (the vertices as tuples)."""
    pts: list[tuple[float, float]] = sorted((p[0], p[1]) for p in points)
    if len(pts) <= 2:
        return pts

    def cross(o, a, b) -> float:  # type: ignore[no-untyped-def]
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def halfplanes(polygon_ccw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inequalities ``N p ≤ c`` (unit inward-facing rows negated) of a CCW convex polygon."""
    a = polygon_ccw
    b = np.roll(a, -1, axis=0)
    edge = b - a
    outward = np.column_stack([edge[:, 1], -edge[:, 0]])
    outward /= np.linalg.norm(outward, axis=1, keepdims=True)
    return outward, np.einsum("ij,ij->i", outward, a)


def stability_margin(com_xy: np.ndarray, feet_xy: np.ndarray) -> float:
    """Signed distance [m] from the CoM's ground projection to the support polygon's boundary:
    positive inside, negative outside. With fewer than 3 feet the polygon has no interior and
    the margin is minus the distance to the segment / point.

    Called every control tick on 3–4 points, so it works on Python floats: numpy's per-call
    overhead made the array version cost ≈ 100 µs a tick (measured).
    """
    px, py = np.asarray(com_xy, dtype=float)[:2].tolist()
    pts = [(p[0], p[1]) for p in np.asarray(feet_xy, dtype=float).tolist()]
    if len(pts) >= 3:
        hull = _hull(pts) if len(pts) > 3 else _ccw(pts)
        if len(hull) >= 3:
            best = math.inf
            for (ax, ay), (bx, by) in zip(hull, hull[1:] + hull[:1], strict=True):
                ex, ey = bx - ax, by - ay
                length = math.hypot(ex, ey)
                if length > 0.0:  # inward distance of p from edge a→b of a CCW polygon
                    best = min(best, (ex * (py - ay) - ey * (px - ax)) / length)
            return best
    if len(pts) == 1:
        return -math.hypot(px - pts[0][0], py - pts[0][1])
    (ax, ay), (bx, by) = pts[0], pts[-1]
    ex, ey = bx - ax, by - ay
    t = min(max(((px - ax) * ex + (py - ay) * ey) / max(ex * ex + ey * ey, 1e-12), 0.0), 1.0)
    return -math.hypot(px - (ax + t * ex), py - (ay + t * ey))


def support_margin(
    com_xy: np.ndarray, feet_xy: np.ndarray, hand_xy: np.ndarray | None = None
) -> float:
    """:func:`stability_margin` of the support polygon of the stance feet ``feet_xy`` (n, 2)
    and, where the hand is a contact, its contact point ``hand_xy`` (2,) [m]: the hand on the
    ground is one more point the polygon's convex hull is taken over (flat ground)."""
    if hand_xy is None:
        return stability_margin(com_xy, feet_xy)
    pts = np.vstack((np.asarray(feet_xy, dtype=float)[:, :2], np.asarray(hand_xy)[None, :2]))
    return stability_margin(com_xy, pts)


def _ccw(tri: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """A triangle's vertices in counter-clockwise order."""
    (ax, ay), (bx, by), (cx, cy) = tri
    cross = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return list(tri) if cross > 0 else [tri[0], tri[2], tri[1]] if cross < 0 else []


def project_into(point: np.ndarray, polygons: list[np.ndarray], margin: float) -> np.ndarray:
    """The point nearest to ``point`` (2,) that lies inside every polygon, ``margin`` [m] away
    from each edge: a 2-variable QP solved exactly by enumerating active sets (≤ 2 active)."""
    rows, rhs = [], []
    for poly in polygons:
        n, c = halfplanes(convex_hull_2d(poly))
        rows.append(n)
        rhs.append(c - margin)
    N = np.vstack(rows)
    c = np.concatenate(rhs)
    p = np.asarray(point, dtype=float)[:2]
    if np.all(N @ p <= c + 1e-12):
        return p.copy()
    best, best_d = None, np.inf
    for i in range(len(c)):  # one active constraint: project on the line
        q = p - (N[i] @ p - c[i]) * N[i]
        if np.all(N @ q <= c + 1e-9):
            d = float(np.linalg.norm(q - p))
            if d < best_d:
                best, best_d = q, d
    for i in range(len(c)):  # two active: the vertex
        for j in range(i + 1, len(c)):
            A = np.vstack([N[i], N[j]])
            if abs(np.linalg.det(A)) < 1e-12:
                continue
            q = np.linalg.solve(A, np.array([c[i], c[j]]))
            if np.all(N @ q <= c + 1e-9):
                d = float(np.linalg.norm(q - p))
                if d < best_d:
                    best, best_d = q, d
    if best is None:
        raise SolverError(
            f"no CoM position is {margin} m inside every support triangle; "
            "shorten the step or lower the stability margin"
        )
    return best
