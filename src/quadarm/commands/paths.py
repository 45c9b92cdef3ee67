"""Checks of user-given paths, with one-line errors."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from quadarm.errors import ConfigError


def writable_file(path: Path) -> Path:
    """``path`` if a file can be written there, else :class:`ConfigError`."""
    if path.exists() and path.is_dir():
        raise ConfigError(f"{path} is a folder; give a file path")
    if not path.parent.exists():
        raise ConfigError(f"folder {path.parent} does not exist")
    return path


@contextmanager
def writing(flag: str, path: Path) -> Iterator[Path]:
    """``path`` checked by :func:`writable_file`; an :class:`OSError` while it is written (a
    write error names no file: ``/proc/version`` gives EIO) becomes a :class:`ConfigError`
    naming the flag and the path."""
    writable_file(path)
    try:
        yield path
    except OSError as exc:
        raise ConfigError(f"{flag} {path}: cannot write it ({exc.strerror or exc})") from exc
