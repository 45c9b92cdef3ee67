"""Sweep parameters: ``--param NAME=V1,V2,...`` parsed, expanded into every combination, each
combination checked by building its config, and the run ids that name their folders.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping, Sequence
from typing import Any

from quadarm.errors import ConfigError, UnknownNameError

#: Types of a config field a ``--param`` can set (and of a sweep table's cells).
SCALAR_TYPES = (bool, int, float, str)


def parse_params(items: Sequence[str]) -> dict[str, list[str]]:
    """``["freq_hz=0.5,0.6", "optimization=true,false"]`` → ``{"freq_hz": ["0.5", "0.6"], …}``.

    Values are split at the commas outside brackets; a value in brackets is taken without them,
    so a value may hold commas: ``push=[1:0,100,0:0.1],[1:0,200,0:0.1]``.

    Raises :class:`ConfigError` (one line, naming the item) for an item without ``=``, an empty
    name or value, a name given twice, a value listed twice for the same name, or unbalanced
    brackets.
    """
    params: dict[str, list[str]] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--param {item!r} has no '='; expected NAME=V1,V2,...")
        name, _, raw = item.partition("=")
        name = name.strip()
        if not name:
            raise ConfigError(f"--param {item!r} has no name; expected NAME=V1,V2,...")
        if name in params:
            raise ConfigError(f"--param {name} is given twice; list all its values once: {name}=…")
        values = _split_values(item, raw)
        if not raw.strip() or any(not v for v in values):
            raise ConfigError(f"--param {item!r} has an empty value; expected {name}=V1,V2,...")
        seen: set[str] = set()
        for v in values:
            if v in seen:
                raise ConfigError(f"--param {name} lists the value {v!r} twice")
            seen.add(v)
        params[name] = values
    return params


def _split_values(item: str, raw: str) -> list[str]:
    """``raw`` split at the commas outside ``[…]``; a bracketed value loses its brackets."""
    parts, depth, current = [], 0, ""
    for ch in raw:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
            if depth < 0:
                break
        if ch == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += ch
    if depth != 0:
        raise ConfigError(f"--param {item!r} has unbalanced brackets; expected NAME=[V1],[V2],...")
    parts.append(current)
    values = []
    for part in (p.strip() for p in parts):
        if part.startswith("[") and part.endswith("]"):
            part = part[1:-1].strip()
        values.append(part)
    return values


def expand(params: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """The Cartesian product of ``params``, in a fixed order: the first parameter varies slowest,
    values in the order given. No parameters → one combination, the defaults (``[{}]``)."""
    names = list(params)
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*params.values())]


def validate(experiment: str, combos: Sequence[Mapping[str, Any]], base: Any = None) -> list[Any]:
    """Build every combination's config (see ``registry.make_config``; over ``base``, a config
    read with ``--config``, where given), so that a bad name or value fails before anything
    runs. Returns the configs, in order.

    The names are those of ``registry.parameters`` (the config's scalar fields, ``robot`` and
    ``mount``): the same as the flags of ``quadarm experiment`` without the dashes.
    """
    from quadarm.experiments.registry import get_experiment, make_config, parameters

    params = parameters(get_experiment(experiment).Config)
    names = {k for combo in combos for k in combo}
    for name in sorted(names):
        if name not in params:
            raise UnknownNameError(
                f"unknown parameter {name!r} for {experiment}; valid: {', '.join(params)}"
            )
    configs = []
    for combo in combos:
        try:
            configs.append(make_config(experiment, dict(combo), base))
        except UnknownNameError:
            raise
        except ConfigError as exc:
            raise ConfigError(f"{exc} (sweep combination {_where(combo)})") from exc
    _check_names(experiment, combos, configs)
    return configs


def _where(combo: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in combo.items())


def _check_names(experiment: str, combos: Sequence[Mapping[str, Any]], configs: list[Any]) -> None:
    """Build the setup (robot, plant, controller; no file written) of one combination per
    distinct set of swept text values (robot, mount, push_body, joint_failure, …): the names
    only the robot's model can check are refused before anything runs, not in every run."""
    import typing

    from quadarm.experiments.registry import get_experiment, parameters, with_meshes

    exp = get_experiment(experiment)
    params = parameters(exp.Config)
    text = {n for n, p in params.items() if p.type is str or str in typing.get_args(p.type)}
    seen: set[tuple[tuple[str, str], ...]] = set()
    for combo, config in zip(combos, configs, strict=True):
        key = tuple(sorted((k, str(v)) for k, v in combo.items() if k in text))
        if key in seen:
            continue
        seen.add(key)
        try:
            exp.build(with_meshes(config, False))
        except UnknownNameError:
            raise
        except ConfigError as exc:
            raise ConfigError(f"{exc} (sweep combination {_where(combo)})") from exc


def run_id(index: int, combo: Mapping[str, Any]) -> str:
    """A folder name for a combination: ``003-freq_hz=0.5-optimization=true``."""
    parts = [f"{index:03d}"] + [f"{k}={v}" for k, v in combo.items()]
    name = re.sub(r"[^A-Za-z0-9._=+-]+", "_", "-".join(parts))
    return name[:120]


def run_ids(params: Mapping[str, Sequence[Any]]) -> list[str]:
    """The run ids of :func:`expand(params) <expand>`, naming only the parameters that vary."""
    varying = [k for k, v in params.items() if len(v) > 1]
    return [run_id(i, {k: c[k] for k in varying}) for i, c in enumerate(expand(params))]


__all__ = ["SCALAR_TYPES", "expand", "parse_params", "run_id", "run_ids", "validate"]
