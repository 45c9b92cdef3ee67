"""The stability margin of a tick in one compiled call (planning/support.py).

:func:`stance_margin` is :func:`~quadarm.planning.support.stability_margin` of the stance
feet (and a hand's point): the point selection, the ordering, the convex hull, each edge's
numerator (:func:`_margin_terms`), the edge lengths and the divisions in one Numba call
(:func:`_margin_value`). The lengths are ``math.hypot``'s bits: CPython's own algorithm
(``vector_norm`` of Modules/mathmodule.c: a power-of-two scaling, error-free squares,
compensated sums and one correction of the square root) is written out in :func:`py_hypot`,
since libm's hypot differs from it on ≈ 0.3 % of inputs (measured); where its squares could
lose bits to underflow (a coordinate below 2⁻⁴⁵⁰ of the larger) or the larger is subnormal,
the call says so and the reference itself decides (its lengths are ``math.hypot``'s). Every
other step is the reference's IEEE operation in its order (the lexicographic sort is stable
as ``sorted``'s, the comparisons Python's ``min``/``max`` make), so the margin is the
reference's bits (tests/test_support_margin.py). Non-finite inputs take the reference itself
(its comparisons with NaN decide the hull there).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from quadarm import scratch
from quadarm.planning.support import stability_margin

__all__ = ["stance_margin"]

#: :func:`_margin_terms`' codes besides an edge count (and :func:`_margin_value`'s ``HYPOT``:
#: a length :func:`py_hypot` leaves to ``math.hypot``)
ONE_POINT, SEGMENT, REFERENCE, HYPOT = -1, -2, -3, -4
#: the smallest nonzero scaled coordinate whose square :func:`py_hypot` makes exactly
_TINY = 2.0**-450

_NO_POINT = np.zeros(0)
#: the hull's work arrays are on the stack (quadarm.scratch) for up to this many points (the
#: feet and a hand's); more are allocated
MAX_STACK_POINTS = 8
_P = MAX_STACK_POINTS
_TWICE = 2 * MAX_STACK_POINTS
_ROWS = 3 * MAX_STACK_POINTS


@nb.njit(cache=True)
def _product(x: float, y: float) -> tuple[float, float]:
    """``x·y`` as ``hi + lo`` exactly (Veltkamp–Dekker splitting, Dekker's product): ``hi``
    is the rounded product; exact unless a part underflows."""
    t = x * 134217729.0  # 2²⁷ + 1
    xh = t - (t - x)
    xl = x - xh
    t = y * 134217729.0
    yh = t - (t - y)
    yl = y - yh
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    return z, p - z + q + xl * yl


@nb.njit(cache=True)
def py_hypot(x: float, y: float) -> float:
    """``math.hypot(x, y)``'s bits (CPython's ``vector_norm`` for two coordinates, module
    doc), or −1.0 where they are left to ``math.hypot``: the larger magnitude subnormal, or
    a nonzero one below 2⁻⁴⁵⁰ of it once scaled (its square's low part could underflow)."""
    x = abs(x)
    y = abs(y)
    top = 0.0
    if x > top:
        top = x
    if y > top:
        top = y
    if math.isinf(top):
        return top
    if x != x or y != y:
        return math.nan
    if top == 0.0:
        return top
    e = math.frexp(top)[1]
    if e < -1023:
        return -1.0
    scale = math.ldexp(1.0, -e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    for v in (x, y):
        v *= scale  # lossless
        if v != 0.0 and v < _TINY:
            return -1.0
        hi, lo = _product(v, v)
        s = csum + hi  # dl_fast_sum(csum, hi)
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _product(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    v = csum - 1.0 + (frac1 + frac2)
    h += v / (2.0 * h)  # the square root's differential correction
    return h / scale


@nb.njit(cache=True)
def _cross(ox: float, oy: float, ax: float, ay: float, bx: float, by: float) -> float:
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@nb.njit(cache=True)
def _chain(
    sx: np.ndarray,
    sy: np.ndarray,
    start: int,
    stop: int,
    step: int,
    cx: np.ndarray,
    cy: np.ndarray,
) -> int:
    """One chain of support._hull's monotone chain over the sorted points visited from
    ``start`` to ``stop`` by ``step``, into ``cx``, ``cy``; returns its length."""
    m = 0
    for i in range(start, stop, step):
        while m >= 2 and _cross(cx[m - 2], cy[m - 2], cx[m - 1], cy[m - 1], sx[i], sy[i]) <= 0:
            m -= 1
        cx[m] = sx[i]
        cy[m] = sy[i]
        m += 1
    return m


@nb.njit(cache=True)
def _margin_terms(
    com_W: np.ndarray,  # (≥ 2,)
    feet_W: np.ndarray,  # (n, ≥ 2)
    stance: np.ndarray,  # (n,) bool
    extra: np.ndarray,  # (0,) or (≥ 2,): one more support point (a hand on the ground)
    out: np.ndarray,  # (n + 1, 3) out
) -> int:
    """Rows ``(ex (py − ay) − ey (px − ax), ex, ey)`` of the hull's edges a → b (their count
    returned), or for fewer than three points / a degenerate hull the vector from the point
    or segment to the CoM in ``out[0, :2]`` (``ONE_POINT``, ``SEGMENT``), or ``REFERENCE``
    (non-finite or no point: the reference decides)."""
    n = 0
    m = feet_W.shape[0] + (1 if extra.size else 0)
    small = m <= MAX_STACK_POINTS  # the work arrays on the stack (quadarm.scratch)
    xs = nb.carray(scratch.f8(_P), (_P,))[:m] if small else np.empty(m)
    ys = nb.carray(scratch.f8(_P), (_P,))[:m] if small else np.empty(m)
    for i in range(feet_W.shape[0]):
        if stance[i]:
            xs[n] = feet_W[i, 0]
            ys[n] = feet_W[i, 1]
            n += 1
    if extra.size:
        xs[n] = extra[0]
        ys[n] = extra[1]
        n += 1
    px, py = com_W[0], com_W[1]
    if n == 0 or not (math.isfinite(px) and math.isfinite(py)):
        return REFERENCE
    for i in range(n):
        if not (math.isfinite(xs[i]) and math.isfinite(ys[i])):
            return REFERENCE
    hx = nb.carray(scratch.f8(_TWICE), (_TWICE,))[: 2 * n] if small else np.empty(2 * n)
    hy = nb.carray(scratch.f8(_TWICE), (_TWICE,))[: 2 * n] if small else np.empty(2 * n)
    h = 0
    if n == 3:  # support._ccw: the triangle's vertices counter-clockwise, or none
        c = _cross(xs[0], ys[0], xs[1], ys[1], xs[2], ys[2])
        if c > 0:
            order = (0, 1, 2)
            h = 3
        elif c < 0:
            order = (0, 2, 1)
            h = 3
        else:
            order = (0, 1, 2)
        for j in range(h):
            hx[j] = xs[order[j]]
            hy[j] = ys[order[j]]
    elif n > 3:  # support._hull: monotone chain on the points sorted as tuples
        sx = nb.carray(scratch.f8(_P), (_P,))[:n] if small else np.empty(n)
        sy = nb.carray(scratch.f8(_P), (_P,))[:n] if small else np.empty(n)
        for i in range(n):
            sx[i] = xs[i]
            sy[i] = ys[i]
        for i in range(1, n):  # insertion sort: stable, as sorted()
            x, y = sx[i], sy[i]
            j = i - 1
            while j >= 0 and (x < sx[j] or (x == sx[j] and y < sy[j])):
                sx[j + 1] = sx[j]
                sy[j + 1] = sy[j]
                j -= 1
            sx[j + 1] = x
            sy[j + 1] = y
        cx = nb.carray(scratch.f8(_P), (_P,))[:n] if small else np.empty(n)
        cy = nb.carray(scratch.f8(_P), (_P,))[:n] if small else np.empty(n)
        for start, stop, step in ((0, n, 1), (n - 1, -1, -1)):  # lower chain, then upper
            m = _chain(sx, sy, start, stop, step, cx, cy)
            for j in range(m - 1):  # each chain's last point starts the other
                hx[h] = cx[j]
                hy[h] = cy[j]
                h += 1
    if h >= 3:
        for j in range(h):
            ax, ay = hx[j], hy[j]
            k = j + 1 if j + 1 < h else 0
            ex, ey = hx[k] - ax, hy[k] - ay
            out[j, 0] = ex * (py - ay) - ey * (px - ax)
            out[j, 1] = ex
            out[j, 2] = ey
        return h
    if n == 1:
        out[0, 0] = px - xs[0]
        out[0, 1] = py - ys[0]
        return ONE_POINT
    ax, ay = xs[0], ys[0]
    ex, ey = xs[n - 1] - ax, ys[n - 1] - ay
    d = ex * ex + ey * ey
    if 1e-12 > d:  # max(d, 1e-12)
        d = 1e-12
    t = ((px - ax) * ex + (py - ay) * ey) / d
    if 0.0 > t:  # max(t, 0.0)
        t = 0.0
    if 1.0 < t:  # min(t, 1.0)
        t = 1.0
    out[0, 0] = px - (ax + t * ex)
    out[0, 1] = py - (ay + t * ey)
    return SEGMENT


@nb.njit(cache=True)
def _margin_value(com_W, feet_W, stance, extra):  # type: ignore[no-untyped-def]
    """:func:`_margin_terms` and the margin from its rows: ``(edges, min num / length)`` over
    the edges of nonzero length, ``(ONE_POINT or SEGMENT, −length)``, or the code with NaN
    where the reference decides (``REFERENCE``; ``HYPOT``: a length for ``math.hypot``)."""
    r = feet_W.shape[0] + 1
    rows = nb.carray(scratch.f8(_ROWS), (_ROWS,))
    out = rows[: 3 * r].reshape((r, 3)) if r <= MAX_STACK_POINTS else np.empty((r, 3))
    code = _margin_terms(com_W, feet_W, stance, extra, out)
    if code > 0:
        best = math.inf
        for j in range(code):
            length = py_hypot(out[j, 1], out[j, 2])
            if length < 0.0:
                return HYPOT, math.nan
            if length > 0.0:  # inward distance of the CoM from edge a → b (CCW)
                value = out[j, 0] / length
                if value < best:  # min(best, value)
                    best = value
        return code, best
    if code == ONE_POINT or code == SEGMENT:
        length = py_hypot(out[0, 0], out[0, 1])
        if length < 0.0:
            return HYPOT, math.nan
        return code, -length
    return code, math.nan


def stance_margin(
    com_W: np.ndarray, feet_W: np.ndarray, stance: np.ndarray, extra: np.ndarray = _NO_POINT
) -> float:
    """``stability_margin(com_W[:2], feet_W[stance][:, :2])`` (with ``extra``, a hand's
    point, after the feet: ``support_margin``'s polygon), the same bits (module doc).

    Args:
        com_W: the CoM (≥ 2,) [m]; only x, y are read.
        feet_W: every foot's position (n, ≥ 2) [m]. stance: which are support points (n,).
        extra: () or one more support point (≥ 2,) [m].
    """
    code, value = _margin_value(com_W, feet_W, stance, extra)
    if code > 0 or code == ONE_POINT or code == SEGMENT:
        return value
    # REFERENCE or HYPOT: the reference itself (its lengths by math.hypot)
    points = np.asarray(feet_W, dtype=float)[np.asarray(stance, dtype=bool)][:, :2]
    if extra.size:
        points = np.vstack((points, np.asarray(extra, dtype=float)[None, :2]))
    return stability_margin(np.asarray(com_W, dtype=float)[:2], points)
