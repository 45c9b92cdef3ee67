"""Experiments by name: what ``quadarm experiment``, ``sweep``, ``reproduce`` and ``view`` run.

A name maps to an :class:`~quadarm.experiments.base.Experiment` (its module is imported on
first use). Parameters are the config's scalar fields under their own names (``freq_hz``,
``optimization``, ``seed`` …) plus the :data:`SETUP_PARAMETERS` ``robot``, ``mount``, ``world``,
``model_error``, ``base_state``, ``floor_friction`` (which set ``setup``) and the fault fields
of :class:`~quadarm.sim.faults.FaultConfig` (``push``, ``sensor_delay_s`` …, which set
``setup.plant.faults``); the CLI flags are the same names in kebab case (``--freq-hz``). Values
given as strings are converted to the field's type. :func:`make_config` applies them to the
defaults or to a config read from a file (``--config``).
"""

from __future__ import annotations

import dataclasses
import importlib
import typing
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError, UnknownNameError
from quadarm.experiments.base import Experiment
from quadarm.sim.faults import FaultConfig

#: Built-in experiments: name → module defining ``EXPERIMENT``. Registered objects replace them.
EXPERIMENTS: dict[str, str | Experiment] = {
    "static-arm": "quadarm.experiments.static_arm",
    "arm-tracking": "quadarm.experiments.arm_tracking",
    "payload": "quadarm.experiments.payload",
    "walk": "quadarm.experiments.walk",
    "hand-hold": "quadarm.experiments.hand_hold",
    "impedance": "quadarm.experiments.impedance",
    "brace": "quadarm.experiments.brace",
}

#: Parameters that set the config's ``setup`` (a :class:`RobotSetup`), not a field of its own.
SETUP_PARAMETERS: tuple[str, ...] = (
    "robot",
    "mount",
    "world",
    "model_error",
    "base_state",
    "floor_friction",
)

#: Parameters that set the plant's faults (``setup.plant.faults``), one per fault field.
FAULT_PARAMETERS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(FaultConfig))


def register(experiment: Experiment) -> None:
    """Add (or replace) an experiment under its ``name``."""
    EXPERIMENTS[experiment.name] = experiment


def names() -> list[str]:
    """Every registered experiment's name."""
    return list(EXPERIMENTS)


def get_experiment(name: str) -> Experiment:
    """The experiment called ``name``; :class:`UnknownNameError` listing the valid names."""
    if name not in EXPERIMENTS:
        raise UnknownNameError(f"unknown experiment {name!r}; valid: {', '.join(EXPERIMENTS)}")
    entry = EXPERIMENTS[name]
    if isinstance(entry, str):
        entry = importlib.import_module(entry).EXPERIMENT
        assert isinstance(entry, Experiment) and entry.name == name, entry
        EXPERIMENTS[name] = entry
    return entry


@dataclass(frozen=True)
class Parameter:
    """One settable value of an experiment's config.

    Attributes:
        name: config field name (``freq_hz``), or one of :data:`SETUP_PARAMETERS` (``robot``,
            ``world`` …) for the setup.
        type: its resolved type (``float``, ``bool``, ``Literal["tde", "pd"]``, ``str | None`` …).
        default: the config's default.
        help: the field's description from the config's docstring.
    """

    name: str
    type: Any
    default: Any
    help: str

    @property
    def flag(self) -> str:
        """The CLI flag: ``--freq-hz``."""
        return "--" + self.name.replace("_", "-")


_SCALARS = (bool, int, float, str)


def parameters(config_cls: type) -> dict[str, Parameter]:
    """The config's scalar fields (a default that is a bool, int, float or str, or ``None`` for
    a field typed ``X | None`` with X one of those), then the :data:`SETUP_PARAMETERS` and
    :data:`FAULT_PARAMETERS` where the config has a ``setup``: what a flag or a sweep sets."""
    hints = typing.get_type_hints(config_cls)
    docs = attribute_docs(config_cls)
    out: dict[str, Parameter] = {}
    setup_default = None
    for f in dataclasses.fields(config_cls):
        if not f.init:
            continue
        if f.default is not dataclasses.MISSING:
            default: Any = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            continue  # required fields are not parameters
        if f.name == "setup":
            setup_default = default
        elif isinstance(default, _SCALARS) or (default is None and _optional_scalar(hints[f.name])):
            out[f.name] = Parameter(f.name, hints[f.name], default, docs.get(f.name, ""))
    if setup_default is not None:
        setup_hints = typing.get_type_hints(type(setup_default))
        setup_docs = attribute_docs(type(setup_default))
        for name in SETUP_PARAMETERS:
            setup_field = next(x for x in dataclasses.fields(setup_default) if x.name == name)
            default = setup_field.default  # the declared default (None for mount)
            out[name] = Parameter(name, setup_hints[name], default, setup_docs.get(name, ""))
        fault_hints = typing.get_type_hints(FaultConfig)
        fault_docs = {k: v for c in FaultConfig.__mro__[::-1] for k, v in attribute_docs(c).items()}
        for f in dataclasses.fields(FaultConfig):
            help_text = fault_docs.get(f.name, "") + " (fault, docs/faults.md)"
            out[f.name] = Parameter(f.name, fault_hints[f.name], f.default, help_text)
    return out


def _optional_scalar(kind: Any) -> bool:
    """``X | None`` with X a bool, int, float, str or Literal (a value "left to the world")."""
    args = [a for a in typing.get_args(kind) if a is not type(None)]
    if len(args) != 1 or len(typing.get_args(kind)) != 2:
        return False
    return args[0] in _SCALARS or typing.get_origin(args[0]) is typing.Literal


def attribute_docs(cls: type) -> dict[str, str]:
    """Field descriptions from the class docstring's ``Attributes:`` section (Google style),
    continuation lines joined."""
    doc = cls.__doc__ or ""
    out: dict[str, str] = {}
    inside = False
    current: str | None = None
    for line in doc.splitlines():
        text = line.strip()
        if text == "Attributes:":
            inside = True
            continue
        if not inside:
            continue
        if not text:
            current = None
            continue
        head, sep, rest = text.partition(": ")
        names = [n.strip() for n in head.split(",")]
        if sep and all(n.isidentifier() for n in names):
            for n in names:
                out[n] = rest.strip()
            current = names[-1]
        elif current is not None:
            out[current] += " " + text
    return out


def _convert(param: Parameter, raw: Any) -> Any:
    if not isinstance(raw, str):
        return raw
    kind = param.type
    text = raw.strip()
    optional = type(None) in typing.get_args(kind)
    if optional and text.lower() in ("", "none"):
        return None
    if optional:  # ``float | None`` converts as ``float``
        rest = [a for a in typing.get_args(kind) if a is not type(None)]
        kind = rest[0] if len(rest) == 1 else kind
    if kind is bool:
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise ConfigError(f"{param.name}={raw!r} is not a boolean; valid: true, false")
    try:
        if kind is int:
            return int(text)
        if kind is float:
            return float(text)
    except ValueError as exc:
        raise ConfigError(f"{param.name}={raw!r} is not a number") from exc
    return text


def make_config(name: str, overrides: dict[str, Any], base: Any = None) -> Any:
    """The experiment's config with ``overrides`` applied (validated by the dataclass) to its
    defaults, or to ``base`` (a config of this experiment, e.g. read with ``--config``): there a
    new ``robot`` without a ``mount`` takes the new robot's default mount."""
    config_cls = get_experiment(name).Config
    params = parameters(config_cls)
    unknown = [k for k in overrides if k not in params]
    if unknown:
        raise UnknownNameError(
            f"unknown parameter {unknown[0]!r} for {name}; valid: {', '.join(params)}"
        )
    values = {k: _convert(params[k], v) for k, v in overrides.items()}
    setup_values = {k: values.pop(k) for k in SETUP_PARAMETERS if k in values}
    fault_values = {k: values.pop(k) for k in FAULT_PARAMETERS if k in values}
    if base is None:
        if setup_values or fault_values:
            setup_cls = typing.get_type_hints(config_cls)["setup"]
            values["setup"] = _with_faults(setup_cls(**setup_values), fault_values)
        config = config_cls(**values)
    else:
        if setup_values or fault_values:
            if "robot" in setup_values and "mount" not in setup_values:
                setup_values["mount"] = None  # the new robot's own
            setup = replace(base.setup, **setup_values) if setup_values else base.setup
            values["setup"] = _with_faults(setup, fault_values)
        config = replace(base, **values) if values else base
    setup, seed = getattr(config, "setup", None), getattr(config, "seed", None)
    if setup is not None and isinstance(seed, int):
        setup.plant_config(seed=seed)  # the plant of this seed is valid (seed ≥ 0 …)
    return config


def _with_faults(setup: Any, faults: dict[str, Any]) -> Any:
    """``setup`` with the fault fields ``faults`` set in its plant."""
    if not faults:
        return setup
    plant = replace(setup.plant, faults=replace(setup.plant.faults, **faults))
    return replace(setup, plant=plant)


def with_meshes(config: Any, meshes: bool) -> Any:
    """``config`` with its plant's visual meshes on or off (``PlantConfig.meshes``; physics and
    metrics are the same either way). A config without a ``setup`` is returned as it is."""
    setup = getattr(config, "setup", None)
    if setup is None or setup.plant.meshes == meshes:
        return config
    plant = dataclasses.replace(setup.plant, meshes=meshes)
    return dataclasses.replace(config, setup=dataclasses.replace(setup, plant=plant))


def run_experiment(
    name: str, overrides: dict[str, Any], out: Path, progress: bool | None = False
) -> dict[str, Any]:
    """Run one experiment with overrides into ``out``; returns its metrics."""
    from quadarm.experiments.runner import run

    return run(get_experiment(name), make_config(name, overrides), out, progress)
