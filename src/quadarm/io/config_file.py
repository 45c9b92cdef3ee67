"""Reading back the ``config.toml`` a run writes: ``--config FILE``.

:func:`read_config` builds a config dataclass from a TOML file with strict types, the inverse of
:func:`quadarm.io.results.write_config`:

* a table per nested dataclass (``[setup.plant]``), an array of tables per tuple of dataclasses
  (``[[setup.plant.pushes]]``; the ``[setup.plant.pushes.0]`` tables of earlier files too);
* ``bool`` only from ``true``/``false`` (a number is not a boolean, a boolean not a number),
  ``int`` only from an integer, ``float`` from an integer or a float (``nan``, ``inf`` and the
  strings ``"nan"``, ``"inf"`` of earlier files), ``str`` from a string, a ``Literal`` from one
  of its values, ``X | None`` from ``"none"`` or an X, a tuple from an array (of the declared
  length where it has one);
* a key the dataclass does not have is refused, listing the valid ones; a missing key keeps the
  field's default (a file may give only what differs); fields not set by the constructor
  (``init=False``, written for information) are ignored;
* each dataclass's own checks run as it is built (``floor_friction`` out of range …).

Every refusal is one :class:`~quadarm.errors.ConfigError` line naming the file, the key, the
value and what is valid.
"""

from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from quadarm.errors import ConfigError

T = TypeVar("T")

_NONE = "none"


class _Refusal(ConfigError):
    """A refusal that already names the file and the key (not wrapped again)."""


def read_config(path: Path | str, cls: type[T]) -> T:
    """The ``cls`` instance a TOML file describes (see the module docstring)."""
    data, where = read_toml(path)
    return config_from_data(cls, data, where)


def read_toml(path: Path | str) -> tuple[dict[str, Any], str]:
    """A TOML file's tables and the words that start its refusals (``config file 'c.toml'``);
    a file that is missing, not a file or not TOML is refused in one line."""
    path = Path(path)
    where = f"config file {str(path)!r}"
    if not path.exists():
        raise ConfigError(f"{where} is missing")
    if not path.is_file():
        raise ConfigError(f"{where} is not a file")
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{where} does not parse as TOML: {_short(exc)}") from exc
    return data, where


def config_from_data(cls: type[T], data: Mapping[str, Any], where: str = "config") -> T:
    """The ``cls`` instance of the nested mapping ``data`` (a parsed TOML file); ``where`` starts
    every refusal (``config file 'run/config.toml'``)."""
    try:
        return typing.cast(T, _dataclass(cls, data, "", where))
    except _Refusal:
        raise
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from exc


def _short(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _key(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _dataclass(cls: type, data: Any, key: str, where: str) -> Any:
    if not isinstance(data, Mapping):
        raise _Refusal(f"{where}: {key or 'the file'} = {_show(data)} must be a table")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    settable = [name for name, f in fields.items() if f.init]
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        f = fields.get(name)
        if f is None:
            table = f"[{key}]" if key else "the file"
            raise _Refusal(
                f"{where}: unknown key {_key(key, name)!r} in {table}; valid: {', '.join(settable)}"
            )
        if not f.init:
            continue  # derived, written for information
        kwargs[name] = _value(hints[name], value, _key(key, name), where)
    try:
        return cls(**kwargs)
    except _Refusal:
        raise
    except (ConfigError, TypeError, ValueError) as exc:
        table = f"[{key}]" if key else "the file"
        raise _Refusal(f"{where}: {table}: {_short(exc)}") from exc


def _value(kind: Any, value: Any, key: str, where: str) -> Any:
    """``value`` read as ``kind``, or a one-line refusal."""
    origin = typing.get_origin(kind)
    if kind is Any:
        return value
    if isinstance(kind, type) and dataclasses.is_dataclass(kind):
        return _dataclass(kind, value, key, where)
    if origin is typing.Union or origin is types.UnionType:
        return _union(kind, value, key, where)
    if origin is typing.Literal:
        options = typing.get_args(kind)
        if value in options and type(value) is type(options[options.index(value)]):
            return value
        valid = ", ".join(str(o) for o in options)
        raise _Refusal(f"{where}: {key} = {_show(value)} is unknown; valid: {valid}")
    if origin is tuple:
        return _tuple(kind, value, key, where)
    if kind is bool:
        if isinstance(value, bool):
            return value
        raise _Refusal(f"{where}: {key} = {_show(value)} is not a boolean; valid: true, false")
    if kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise _Refusal(f"{where}: {key} = {_show(value)} is not an integer")
    if kind is float:
        return _float(value, key, where)
    if kind is str:
        if isinstance(value, str):
            return value
        raise _Refusal(f"{where}: {key} = {_show(value)} is not a string")
    if kind is Path:
        if isinstance(value, str) and value:
            return Path(value)
        raise _Refusal(f"{where}: {key} = {_show(value)} is not a path (a string)")
    raise _Refusal(f"{where}: {key} cannot be set from a file (type {kind})")


def _float(value: Any, key: str, where: str) -> float:
    if isinstance(value, bool):
        raise _Refusal(f"{where}: {key} = {_show(value)} is a boolean; valid: a number")
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str) and value.strip().lower() in ("nan", "inf", "+inf", "-inf"):
        return float(value)  # written as strings by earlier releases
    raise _Refusal(f"{where}: {key} = {_show(value)} is not a number")


def _union(kind: Any, value: Any, key: str, where: str) -> Any:
    args = typing.get_args(kind)
    rest = [a for a in args if a is not type(None)]
    if type(None) in args and isinstance(value, str) and value.strip().lower() == _NONE:
        if not any(_accepts_text(a, value) for a in rest):
            return None
    errors = []
    for alternative in rest:
        try:
            return _value(alternative, value, key, where)
        except _Refusal as exc:
            errors.append(str(exc))
    if len(errors) == 1:
        raise _Refusal(errors[0])
    valid = " or ".join(_describe(a) for a in rest)
    if type(None) in args:
        valid += ' or "none"'
    raise _Refusal(f"{where}: {key} = {_show(value)} is not valid; valid: {valid}")


def _accepts_text(kind: Any, text: str) -> bool:
    """Whether the string ``text`` is itself a value of ``kind`` (``"none"`` as a Literal)."""
    return typing.get_origin(kind) is typing.Literal and text in typing.get_args(kind)


def _describe(kind: Any) -> str:
    origin = typing.get_origin(kind)
    if origin is tuple:
        return "an array"
    if origin is typing.Literal:
        return "one of " + ", ".join(str(o) for o in typing.get_args(kind))
    if isinstance(kind, type) and dataclasses.is_dataclass(kind):
        return "a table"
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}.get(
        kind, str(kind)
    )


def _tuple(kind: Any, value: Any, key: str, where: str) -> tuple[Any, ...]:
    args = typing.get_args(kind)
    if isinstance(value, Mapping) and all(k.isdigit() for k in value):
        value = [value[k] for k in sorted(value, key=int)]  # [x.0], [x.1] tables
    if not isinstance(value, list):
        raise _Refusal(f"{where}: {key} = {_show(value)} is not an array")
    if len(args) == 2 and args[1] is Ellipsis:
        return tuple(_value(args[0], v, f"{key}[{i}]", where) for i, v in enumerate(value))
    if len(value) != len(args):
        raise _Refusal(
            f"{where}: {key} = {_show(value)} has {len(value)} items; valid: {len(args)}"
        )
    return tuple(
        _value(a, v, f"{key}[{i}]", where) for i, (a, v) in enumerate(zip(args, value, strict=True))
    )


__all__ = ["config_from_data", "read_config", "read_toml"]
