"""An experiment's part of the paper's reproduction: its cases, its report section, its table
and videos. Plain values: ``quadarm reproduce`` and the report read their fields, never keys."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class PaperCase:
    """One run of the reproduction.

    Attributes:
        key: its name in the reproduction's ``metrics.json`` (``experiments.<key>``).
        overrides: config field → value (the same names as the CLI flags and a sweep).
        folder: its run folder, relative to the reproduction's folder.
        label: what it is, for the report (``0.7 Hz, with optimization``).

    A case whose ``overrides`` set ``world`` runs in that world whatever the reproduction's
    (a goal stated for one world, e.g. hand-hold's ``--world oracle``), once: with seed 0 and
    not again as the oracle column (in the oracle world a seed draws only the sensor noise).
    """

    key: str
    overrides: tuple[tuple[str, Any], ...]
    folder: str
    label: str


#: The key of a case's result when the robot cannot do it (:class:`~quadarm.errors.NotApplicable`):
#: its value is the reason; such a case has no metrics and is not a failure.
NOT_APPLICABLE_KEY = "not_applicable"


@dataclass(frozen=True)
class CaseResult:
    """A case that ran (or failed): its metrics and its run folder."""

    case: PaperCase
    metrics: dict[str, Any]
    out_dir: Path

    @property
    def ok(self) -> bool:
        """Whether the run succeeded (a failed one has only ``error`` in its metrics)."""
        return "error" not in self.metrics

    @property
    def not_applicable(self) -> str | None:
        """The reason the robot cannot do this case, or None (:data:`NOT_APPLICABLE_KEY`)."""
        return self.metrics.get(NOT_APPLICABLE_KEY)


@dataclass(frozen=True)
class PaperSection:
    """The report section of one experiment.

    Attributes:
        key: short name (``A`` … ``D``), the section's goal rows carry it.
        title: section heading.
        paper_text: what the paper shows and states.
        figures: figures shown, relative to the reproduction's folder.
        folder: the folder that holds the section's own outputs (a table, a combined figure).
        table: name of the section's table in the reproduction's ``metrics.json``, or None.
        beyond: the section is beyond the paper (its future work, Section VII): ``paper_text``
            then quotes what the paper promised, and its goals are quadarm's own; on a robot
            other than the paper's they still apply (the experiment states them per robot)
            unless ``goal_robots`` names the robots they are stated for.
        goal_robots: the robots a beyond-the-paper section's goals are stated for (None: every
            robot; the paper's own sections: the paper's robot only, always).
    """

    key: str
    title: str
    paper_text: str
    figures: tuple[str, ...] = ()
    folder: str | None = None
    table: str | None = None
    beyond: bool = False
    goal_robots: tuple[str, ...] | None = None


@dataclass(frozen=True)
class PaperTable:
    """A table against the paper: its rows (for ``metrics.json``) and its Markdown."""

    rows: list[dict[str, Any]]
    markdown: str


@dataclass(frozen=True)
class PaperVideo:
    """A video of the reproduction: one case, or several side by side.

    Attributes:
        key: its name in the reproduction's ``metrics.json`` (``videos.<key>``).
        file: file name in ``videos/``.
        cases: keys of the cases whose logs it shows.
        labels: one caption per case when side by side.
    """

    key: str
    file: str
    cases: tuple[str, ...]
    labels: tuple[str, ...] = ()
