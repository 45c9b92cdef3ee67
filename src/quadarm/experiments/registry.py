"""Experiments by name: what ``quadarm sweep`` and ``quadarm reproduce`` run.

Each entry pairs a frozen config dataclass with its ``run(config, out, progress) → metrics``.
Overrides are config field names (``freq_hz``, ``optimization``, ``seed`` …), values converted
from strings to the field's type.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError, UnknownNameError


@dataclass(frozen=True)
class ExperimentEntry:
    name: str
    module: str  # module with the config class and run()
    config_class: str
    description: str
    main_metric: str | None = None  # plotted by default in sweeps

    def load(self) -> tuple[type, Callable[..., dict[str, Any]]]:
        mod = importlib.import_module(self.module)
        return getattr(mod, self.config_class), mod.run


EXPERIMENTS: dict[str, ExperimentEntry] = {
    e.name: e
    for e in (
        ExperimentEntry(
            "static-arm",
            "quadarm.experiments.static_arm",
            "StaticArmConfig",
            "experiment A: standing robot, SAA sinusoid",
            "com_y_rms_p2p_m",
        ),
        ExperimentEntry(
            "arm-tracking",
            "quadarm.experiments.arm_tracking",
            "ArmTrackingConfig",
            "experiment B: shoulder joints track sinusoids",
        ),
        ExperimentEntry(
            "payload",
            "quadarm.experiments.payload",
            "PayloadExperimentConfig",
            "experiment C: payload estimation",
            "abs_error_kg",
        ),
        ExperimentEntry(
            "walk",
            "quadarm.experiments.walk",
            "WalkConfig",
            "experiment D: crawl with the arm moving and a payload",
            "mean_speed_mps",
        ),
    )
}


def register(entry: ExperimentEntry) -> None:
    EXPERIMENTS[entry.name] = entry


def get_experiment(name: str) -> ExperimentEntry:
    if name not in EXPERIMENTS:
        raise UnknownNameError(f"unknown experiment {name!r}; valid: {', '.join(EXPERIMENTS)}")
    return EXPERIMENTS[name]


def _convert(field: dataclasses.Field[Any], raw: Any) -> Any:
    if not isinstance(raw, str):
        return raw
    kind = field.type if isinstance(field.type, str) else getattr(field.type, "__name__", "")
    text = raw.strip()
    if kind.startswith("bool"):
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise ConfigError(f"{field.name}={raw!r} is not a boolean; valid: true, false")
    try:
        if kind.startswith("int"):
            return int(text)
        if kind.startswith("float"):
            return float(text)
    except ValueError as exc:
        raise ConfigError(f"{field.name}={raw!r} is not a number") from exc
    return text


def make_config(name: str, overrides: dict[str, Any]) -> Any:
    """The experiment's config with ``overrides`` applied (validated by the dataclass)."""
    config_cls, _ = get_experiment(name).load()
    fields = {f.name: f for f in dataclasses.fields(config_cls) if f.init}
    unknown = [k for k in overrides if k not in fields]
    if unknown:
        simple = [n for n, f in fields.items() if n != "setup"]
        raise UnknownNameError(
            f"unknown parameter {unknown[0]!r} for {name}; valid: {', '.join(simple)}"
        )
    values = {k: _convert(fields[k], v) for k, v in overrides.items()}
    return config_cls(**values)


def run_experiment(
    name: str, overrides: dict[str, Any], out: Path, progress: bool | None = False
) -> dict[str, Any]:
    """Run one experiment with overrides into ``out``; returns its metrics."""
    config = make_config(name, overrides)
    _, run = get_experiment(name).load()
    return run(config, out, progress=progress)
