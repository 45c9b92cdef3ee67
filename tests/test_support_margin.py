"""The tick's compiled stability margin (planning/support_kernel.py) against the reference.

``stance_margin`` must return ``stability_margin``'s bits (``support_margin``'s with a hand's
point) on every case the reference distinguishes: 1–5 support points, triangles either way
round, collinear and repeated points, zero-length edges, signed zeros, the CoM inside and
outside, and non-finite inputs (which take the reference).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadarm.planning.support import stability_margin, support_margin
from quadarm.planning.support_kernel import stance_margin


def _same(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b and math.copysign(1, a) == math.copysign(1, b)


def _reference(com, feet, stance, hand):  # type: ignore[no-untyped-def]
    return support_margin(com[:2], feet[stance][:, :2], None if hand is None else hand[:2])


def test_random_supports_give_the_reference_bits() -> None:
    rng = np.random.default_rng(0)
    kinds = {"inside": 0, "outside": 0}
    for trial in range(20000):
        n = int(rng.integers(1, 6))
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
