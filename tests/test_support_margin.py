"""The tick's compiled stability margin (planning/support_kernel.py) against the reference.

``stance_margin`` must return ``stability_margin``'s bits (``support_margin``'s with a hand's
point) on every case the reference distinguishes: 1–12 support points (past the stack's
work arrays of ``MAX_STACK_POINTS``, the allocated ones), triangles either way
round, collinear and repeated points, zero-length edges, signed zeros, the CoM inside and
outside, and non-finite inputs (which take the reference).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import heap_allocations_per_call
from quadarm.planning.support import stability_margin, support_margin
from quadarm.planning.support_kernel import MAX_STACK_POINTS, _margin_value, py_hypot, stance_margin


def _same(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b and math.copysign(1, a) == math.copysign(1, b)


def _reference(com, feet, stance, hand):  # type: ignore[no-untyped-def]
    return support_margin(com[:2], feet[stance][:, :2], None if hand is None else hand[:2])


def _hypot_many_cases(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Pairs over many scales and ratios, with zeros, signed zeros, ties and powers of two."""
    x = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 8, n)
    y = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 8, n)
    k = n // 10
    y[:k] = x[:k] * 10.0 ** rng.uniform(-20, 0, k)  # close and far ratios
    x[k : 2 * k] = np.ldexp(1.0, rng.integers(-60, 60, k))  # powers of two
    y[2 * k : 3 * k] = x[2 * k : 3 * k]  # ties
    x[3 * k : 3 * k + 50] = 0.0
    y[3 * k + 50 : 3 * k + 100] = -0.0
    return x, y


def test_py_hypot_gives_math_hypots_bits() -> None:
    """CPython's algorithm written out (support_kernel.py) against the interpreter's own, on
    200 000 pairs; a case it leaves to ``math.hypot`` (−1) is counted and must be rare."""
    rng = np.random.default_rng(7)
    x, y = _hypot_many_cases(rng, 200_000)
    left = 0
    for a, b in zip(x.tolist(), y.tolist(), strict=True):
        got = py_hypot(a, b)
        if got == -1.0:
            left += 1
            continue
        assert _same(got, math.hypot(a, b)), (a, b, got, math.hypot(a, b))
    assert left < 100  # only ratios beyond 2⁻⁴⁵⁰ are left (none drawn here but by chance)


@pytest.mark.parametrize(
    ("x", "y"),
    [(0.0, 0.0), (-0.0, 0.0), (3.0, 4.0), (math.inf, math.nan), (math.nan, 1.0),
     (-math.inf, 2.0), (1e308, 1e308), (5e-324, 0.0), (1.0, 1e-300), (1e-310, 1e-310),
     (2.0**-1000, 2.0**-1000)],
)  # fmt: skip
def test_py_hypot_special_values(x: float, y: float) -> None:
    """Zeros, infinities, NaN, overflow-sized and subnormal values: ``math.hypot``'s result,
    or −1 (left to it) where the squares could lose bits (subnormal, or 2⁻⁴⁵⁰ apart)."""
    got = py_hypot(x, y)
    if got == -1.0:
        assert (x, y) in ((5e-324, 0.0), (1.0, 1e-300), (1e-310, 1e-310))
        return
    assert _same(got, math.hypot(x, y))


def test_a_length_left_to_math_hypot_gives_the_reference_bits() -> None:
    """An edge whose components are 2⁻⁴⁵⁰ apart: the margin takes ``math.hypot`` for it."""
    feet = np.array([[0.3, 0.2, 0.0], [0.3 + 1e-300, -0.2, 0.0], [-0.3, 0.0, 0.0]])
    stance = np.ones(3, dtype=bool)
    com = np.array([0.01, 0.02, 0.5])
    assert py_hypot(1e-300, -0.4) == -1.0
    assert _same(stance_margin(com, feet, stance), stability_margin(com[:2], feet[:, :2]))


def test_random_supports_give_the_reference_bits() -> None:
    rng = np.random.default_rng(0)
    kinds = {"inside": 0, "outside": 0}
    for trial in range(20000):
        n = int(rng.integers(1, 13))
        feet = rng.normal(0.0, 0.4, (n, 3))
        style = trial % 5
        if style == 1:  # collinear points (a degenerate hull: the segment's distance)
            d = rng.normal(size=2)
            feet[:, :2] = rng.normal(size=2) + np.outer(rng.uniform(-1, 1, n), d)
        elif style == 2 and n > 1:  # repeated points, zero-length edges
            feet[1:] = feet[0] if trial % 2 else feet[:1].repeat(n - 1, 0)
            feet[rng.integers(0, n)] = rng.normal(0.0, 0.4, 3)
        elif style == 3:  # grid points and signed zeros: ties in the sort
            feet[:, :2] = rng.integers(-1, 2, (n, 2)) * rng.choice([0.0, -0.0, 0.25], (n, 2))
        stance = rng.random(n) < 0.8
        if not stance.any():
            stance[0] = True
        com = rng.normal(0.0, 0.3, 3)
        hand = rng.normal(0.0, 0.4, 3) if trial % 3 == 0 else None
        got = stance_margin(com, feet, stance, np.zeros(0) if hand is None else hand)
        want = _reference(com, feet, stance, hand)
        assert _same(got, want), (trial, got, want)
        kinds["inside" if want > 0 else "outside"] += 1
    assert min(kinds.values()) > 1000  # both signs of the margin were met


def test_the_walks_stance_sets() -> None:
    """HyQ's four feet, every stance set of a crawl (and all four), CoM around the support."""
    feet = np.array([[0.37, 0.25, 0.0], [0.37, -0.25, 0.0], [-0.37, 0.25, 0.0],
                     [-0.37, -0.25, 0.0]])  # fmt: skip
    rng = np.random.default_rng(1)
    for swing in (None, 0, 1, 2, 3):
        stance = np.ones(4, dtype=bool)
        if swing is not None:
            stance[swing] = False
        for _ in range(500):
            f = feet + rng.normal(0.0, 0.02, feet.shape)
            com = rng.normal(0.0, 0.15, 3)
            assert _same(stance_margin(com, f, stance), stability_margin(com[:2], f[stance][:, :2]))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_take_the_reference(bad: float) -> None:
    feet = np.array([[0.3, 0.2, 0.0], [0.3, -0.2, 0.0], [-0.3, 0.2, 0.0], [-0.3, -0.2, 0.0]])
    stance = np.ones(4, dtype=bool)
    for where in range(5):
        f, com = feet.copy(), np.zeros(3)
        if where < 4:
            f[where, where % 2] = bad
        else:
            com[0] = bad
        assert _same(stance_margin(com, f, stance), stability_margin(com[:2], f[:, :2]))


def test_no_support_point_is_the_references_error() -> None:
    feet = np.zeros((4, 3))
    with pytest.raises(IndexError):
        stability_margin(np.zeros(2), feet[:0, :2])
    with pytest.raises(IndexError):
        stance_margin(np.zeros(3), feet, np.zeros(4, dtype=bool))


def test_the_margin_allocates_nothing_on_the_stack_sizes() -> None:
    """Four feet and a hand's point: the hull's work arrays on the stack (quadarm.scratch);
    past ``MAX_STACK_POINTS`` they are allocated."""
    rng = np.random.default_rng(2)
    for n, hand in ((4, np.zeros(0)), (4, rng.normal(size=3)), (MAX_STACK_POINTS - 1, None)):
        extra = rng.normal(size=3) if hand is None else hand
        feet = rng.normal(0.0, 0.4, (n, 3))
        args = (rng.normal(0.0, 0.1, 3), feet, np.ones(n, dtype=bool), extra)
        assert heap_allocations_per_call(_margin_value, *args) == 0
    feet = rng.normal(0.0, 0.4, (MAX_STACK_POINTS + 1, 3))
    args = (np.zeros(3), feet, np.ones(len(feet), dtype=bool), np.zeros(0))
    assert heap_allocations_per_call(_margin_value, *args) > 0
