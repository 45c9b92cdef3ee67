"""Checks of user-given paths, with one-line errors."""

from __future__ import annotations

from pathlib import Path

from quadarm.errors import ConfigError


def writable_file(path: Path) -> Path:
    """``path`` if a file can be written there, else :class:`ConfigError`."""
    if path.exists() and path.is_dir():
        raise ConfigError(f"{path} is a folder; give a file path")
    if not path.parent.exists():
        raise ConfigError(f"folder {path.parent} does not exist")
    return path
