"""What an experiment is: a config class, ``build(config) → Setup``, metrics, figures, and its
part of the paper (cases, goals, table, videos).

The one runner (:func:`quadarm.experiments.runner.run`) drives every experiment the same way
for the CLI, ``sweep``, ``reproduce`` and ``view``; an experiment only says what differs.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from quadarm.experiments.paper import CaseResult, PaperCase, PaperSection, PaperTable, PaperVideo

if TYPE_CHECKING:
    from quadarm.control.wholebody import WholeBodyController
    from quadarm.experiments.events import PlantEvent
    from quadarm.experiments.loop import LoopStats, MarginFn, ReferenceFn
    from quadarm.model.robot_model import RobotModel
    from quadarm.sim.plant import Plant

Log = dict[str, Any]  # read_log's columns: name → numpy array


@dataclass
class Setup:
    """Everything one run simulates, built from a config.

    Attributes:
        plant: the simulated robot, reset.
        robot: the controller's model.
        controller: the whole-body controller.
        reference: ``(t, measurement) → Reference``.
        duration_s: simulated time [s].
        events: scheduled plant events (payload attachment, pushes).
        stability_margin: ``(reference, ground truth) → margin [m]`` logged every tick, or None.
        label: progress-bar text.
        attrs: extra attributes of ``log.h5`` (``experiment`` is always written).
        extras: what the experiment's metrics and figures need besides the log (a planner …).
    """

    plant: Plant
    robot: RobotModel
    controller: WholeBodyController
    reference: ReferenceFn
    duration_s: float
    events: tuple[PlantEvent, ...] = ()
    stability_margin: MarginFn | None = None
    label: str = "simulating"
    attrs: dict[str, object] = field(default_factory=dict)
    extras: dict[str, Any] = field(default_factory=dict)


class Experiment(ABC):
    """One experiment. Subclasses set the class attributes and implement ``build`` and
    ``metrics``; the rest has defaults.

    Attributes:
        name: the registry name, also the CLI command (``quadarm experiment NAME``).
        description: one line, shown by ``quadarm experiment --help``.
        Config: the frozen config dataclass; its scalar fields are the CLI flags and the
            sweep's parameters, under the same names.
        main_metric: the metric a sweep plots by default.
        deprecated_flags: flag names of earlier releases → the config field they set.
        paper: the report section this experiment fills, or None.
        needs_arm: the experiment refuses a robot without an arm (``reproduce`` leaves it out
            on such a robot instead of running it into that refusal).
    """

    name: ClassVar[str]
    description: ClassVar[str]
    Config: ClassVar[type]
    main_metric: ClassVar[str | None] = None
    needs_arm: ClassVar[bool] = False
    deprecated_flags: ClassVar[Mapping[str, str]] = {}
    paper: ClassVar[PaperSection | None] = None

    @abstractmethod
    def build(self, config: Any) -> Setup:
        """Plant, controller, reference and events of one run of ``config``."""

    @abstractmethod
    def metrics(self, config: Any, log: Log, stats: LoopStats, setup: Setup) -> dict[str, Any]:
        """The run's metrics (written to ``metrics.json``; definitions in docs/metrics.md)."""

    def figures(self, config: Any, log: Log, setup: Setup, out_dir: Path) -> None:
        """Write the run's figures into ``out_dir`` (default: none)."""
        return None

    # ------------------------------------------------------------------ the paper
    def paper_cases(self, quick: bool) -> tuple[PaperCase, ...]:
        """The runs ``quadarm reproduce`` makes of this experiment (``quick``: shortened)."""
        return ()

    def paper_goals(self, results: Sequence[CaseResult]) -> list[dict[str, Any]]:
        """Goal rows (see :mod:`quadarm.report.goals`) from the cases that succeeded."""
        return []

    def paper_table(self, results: Sequence[CaseResult], section_dir: Path) -> PaperTable | None:
        """A table against the paper (may also write figures into ``section_dir``); None where
        the cases it needs are missing."""
        return None

    def paper_videos(self) -> tuple[PaperVideo, ...]:
        """The videos ``quadarm reproduce`` renders from its cases."""
        return ()

    # ------------------------------------------------------------------ registry
    def load(self) -> tuple[type, Callable[..., dict[str, Any]]]:
        """``(Config, run)``, with ``run(config, out=None, progress=None) → metrics``."""
        from quadarm.experiments.runner import run

        def run_config(
            config: Any, out: Path | None = None, progress: bool | None = None
        ) -> dict[str, Any]:
            return run(self, config, out, progress)

        return self.Config, run_config
