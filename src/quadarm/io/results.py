"""Run folders and their files: ``config.toml``, ``metrics.json``.

``runs/<experiment>-<UTC timestamp>/`` unless the user gives ``--out DIR``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError


def run_dir(experiment: str, out: Path | None, overwrite: bool = False) -> Path:
    """Create and return the output folder of a run: a new folder, or an empty one.

    A folder that holds files is refused (:class:`ConfigError`) so that one run's outputs never
    sit beside another's; ``overwrite`` clears it first (never the current folder, one above
    it, or the home folder).
    """
    if out is None:
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        out = Path("runs") / f"{experiment}-{stamp}"
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        if not overwrite:
            raise ConfigError(
                f"--out {out} is not empty; give a new folder, or --overwrite to clear it first"
            )
        _clear(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a parent that is a file, a read-only or virtual file system
        raise ConfigError(
            f"--out {out}: cannot create the folder ({exc.strerror or exc}); give a folder "
            "path that can be written"
        ) from exc
    return out


def _clear(folder: Path) -> None:
    """Remove everything inside ``folder``."""
    here = folder.resolve()
    cwd = Path.cwd().resolve()
    if here == cwd or here in cwd.parents or here == Path.home().resolve():
        raise ConfigError(
            f"--overwrite will not clear {folder} (the current folder, one above it, or home); "
            "give a run folder"
        )
    for child in here.iterdir():
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child)
        else:
            child.unlink()


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        # the constructor's fields only: what a config file sets (``init=False`` ones derive)
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        if isinstance(value, float) and not math.isfinite(value):
            return str(value)  # TOML's nan, inf, -inf
        return repr(value)
    if isinstance(value, str):  # a TOML basic string (JSON's escapes, and DEL escaped too)
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if value is None:
        return '"none"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def to_toml(data: dict[str, Any], prefix: str = "") -> str:
    """A small TOML writer for nested dicts of scalars and lists (what configs hold): a table
    per dict, an array of tables (``[[name]]``) per non-empty list of dicts."""
    lines = []
    tables: list[tuple[str, dict[str, Any], bool]] = []
    for key, value in data.items():
        if isinstance(value, dict):
            tables.append((key, value, False))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            tables.extend((key, v, True) for v in value)
        else:
            lines.append(f"{key} = {_toml_value(value)}")
    out = "\n".join(lines)
    for key, value, element in tables:
        name = f"{prefix}{key}"
        head = f"[[{name}]]" if element else f"[{name}]"
        out += f"\n\n{head}\n" + to_toml(value, prefix=name + ".")
    return out.strip() + "\n"


def write_config(path: Path, config: Any) -> None:
    """Write a dataclass config as TOML."""
    path.write_text(to_toml(_plain(config)))


def write_metrics(path: Path, metrics: dict[str, Any]) -> None:
    """Write metrics as JSON (numpy values converted), atomically (a temporary file renamed)."""
    text = json.dumps(_plain(metrics), indent=2, allow_nan=True) + "\n"
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)  # atomic: the file is either absent or whole
