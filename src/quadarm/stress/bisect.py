"""Bisection of a monotone pass/fail predicate: the largest value that passes (a force, a slope)
or the smallest (a friction coefficient), to a stated resolution.

The predicate is one simulation, so every evaluation is recorded (:class:`Trial`) and a
bisection makes ``⌈log₂((hi − lo) / resolution)⌉`` of them, plus the checks of its ends: the end
that should pass is evaluated unless it is ``known`` to (the unfaulted case), and the end that
should fail is evaluated once when the search has closed in on it, so a result at the range's
end says so (:attr:`Bisection.bounded` false) instead of claiming a limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from quadarm.errors import ConfigError


@dataclass(frozen=True)
class Trial:
    """One evaluation: the value, whether it passed, and what the probe measured."""

    value: float
    passed: bool
    detail: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Bisection:
    """A bisection's outcome.

    Attributes:
        value: the last value that passed (the limit, within ``resolution``), or ``None``
            when even the end that should pass failed.
        failed_at: the closest value that failed (``None``: none failed).
        bounded: whether a failure was found (else ``value`` is the range's end, the limit
            lies beyond it).
        resolution: the bracket ``|failed_at − value|`` the search stops at.
        trials: every evaluation, in order.
    """

    value: float | None
    failed_at: float | None
    bounded: bool
    resolution: float
    trials: tuple[Trial, ...]


Predicate = Callable[[float], Trial]


def bisect_limit(
    predicate: Predicate,
    passing: float,
    failing: float,
    resolution: float,
    known: bool = False,
) -> Bisection:
    """Search between ``passing`` (the end expected to pass) and ``failing`` (expected to fail)
    for the boundary, to ``resolution``; ``passing`` may be above ``failing`` (a smallest value
    that passes). ``known``: ``passing`` is not evaluated (it is the unfaulted case).

    ``predicate(value)`` must be monotone: passing at ``x`` implies passing at every value
    between ``x`` and ``passing``.
    """
    if not resolution > 0.0:
        raise ConfigError(f"resolution={resolution!r} must be > 0")
    if passing == failing:
        raise ConfigError(f"bisection range {passing!r} … {failing!r} is empty")
    trials: list[Trial] = []

    def ask(x: float) -> bool:
        trial = predicate(x)
        trials.append(trial)
        return trial.passed

    if not known and not ask(passing):
        return Bisection(None, passing, True, resolution, tuple(trials))
    good, bad = passing, failing
    bad_tested = False
    while abs(bad - good) > resolution * (1 + 1e-9):
        mid = 0.5 * (good + bad)
        if ask(mid):
            good = mid
        else:
            bad, bad_tested = mid, True
    if not bad_tested:  # closed in on the end expected to fail: test it
        if ask(failing):
            return Bisection(failing, None, False, resolution, tuple(trials))
    return Bisection(good, bad, True, resolution, tuple(trials))


__all__ = ["Bisection", "Predicate", "Trial", "bisect_limit"]
