"""Compiled kernels that no longer match their sources: removed before they are loaded.

Numba's cache (``cache=True``) checks a compiled function against its own source file only.
A kernel that calls a kernel of another module, or reads another module's constant, keeps its
compiled code when that other module changes: after such an edit (or a ``git pull`` that
brings one) the tick would run the old code, silently. quadarm's kernels call each other across
modules everywhere (the platform's fused tick calls the joint PD, the leg IK and the EKF's
chain products), so :func:`check` runs when ``quadarm`` is imported:

* it compares every source file of the package (its size and modification time, then, for
  those that differ, a hash of its contents) with the record it left in the package's
  ``__pycache__`` (:data:`RECORD`);
* where sources changed, every module that imports a changed one, directly or through others,
  has its Numba cache files removed (``<module>.*.nbi`` and ``.nbc`` where Numba keeps them:
  the package's ``__pycache__`` folders, or under ``NUMBA_CACHE_DIR``), so Numba compiles them
  again; then the record is written.

The unchanged case costs one ``stat`` per source file (≈ 2.5 ms here). A tree with cache
files but no record (one made before this check) has them all removed once. Where the package's
``__pycache__`` cannot be written (an installed, read-only package: an upgrade rewrites every
file, which Numba's own check sees) nothing is done. Nothing here imports Numba.
"""

from __future__ import annotations

import os
import zlib
from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pathlib import Path

#: the record of the sources the cache was last checked against, in the package's __pycache__:
#: a first line ``<format> <fingerprint of the files' sizes and times>``, then the files as JSON
RECORD = "quadarm-kernel-sources.json"
_FORMAT = 2


def _sources(root: str | Path) -> dict[str, tuple[int, int]]:
    """Every ``.py`` file under ``root``: its path relative to ``root`` → (size, mtime ns)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d != "__pycache__"]
        for name in filenames:
            if name.endswith(".py"):
                path = os.path.join(dirpath, name)
                st = os.stat(path)
                out[os.path.relpath(path, root)] = (st.st_size, st.st_mtime_ns)
    return out


def _fingerprint(stats: dict[str, tuple[int, int]]) -> str:
    """One number for all the files' paths, sizes and times (CRC-32: a change check, not a
    security one)."""
    text = "\n".join(f"{rel} {size} {mtime}" for rel, (size, mtime) in sorted(stats.items()))
    return f"{zlib.crc32(text.encode()):08x}-{len(stats)}"


def _digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _module(rel: str, package: str) -> str:
    """``control/grf.py`` → ``quadarm.control.grf``; ``x/__init__.py`` → ``quadarm.x``."""
    parts = rel[:-3].split(os.sep)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([package, *parts])


def _imports(path: Path, module: str, package: str, known: set[str]) -> set[str]:
    """The package's modules that ``path`` imports anywhere in its body (a ``from a import b``
    counts ``a.b`` where that is a module)."""
    import ast  # only where sources changed

    try:
        tree = ast.parse(path.read_bytes())
    except (OSError, SyntaxError, ValueError):
        return set()
    found = set()
    base = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the module's package upwards
                up = base.split(".")[: len(base.split(".")) - (node.level - 1)]
                src = ".".join(up + ([node.module] if node.module else []))
            else:
                src = node.module or ""
            names = [src] + [f"{src}.{a.name}" for a in node.names]
        for name in names:
            while name and name.startswith(package):
                if name in known:
                    found.add(name)
                    break
                name = name.rsplit(".", 1)[0] if "." in name else ""
    found.discard(module)
    return found


def stale_modules(root: Path, changed: Iterable[str], package: str = "quadarm") -> set[str]:
    """The modules of ``root`` (relative paths) whose compiled code may depend on the changed
    files ``changed``: those themselves and every module that imports one of them, directly or
    through others."""
    files = {rel: root / rel for rel in _sources(root)}
    names = {rel: _module(rel, package) for rel in files}
    known = set(names.values())
    importers: dict[str, set[str]] = {}
    for rel, path in files.items():
        for dep in _imports(path, names[rel], package, known):
            importers.setdefault(dep, set()).add(names[rel])
    by_name = {v: k for k, v in names.items()}
    todo = [_module(rel, package) for rel in changed]
    seen = set(todo)
    while todo:
        for user in importers.get(todo.pop(), ()):
            if user not in seen:
                seen.add(user)
                todo.append(user)
    return {by_name[m] for m in seen if m in by_name}


def _cache_dirs(root: Path, rel: str) -> list[Path]:
    """Where Numba keeps the cache files of module ``rel``: next to it in ``__pycache__``, and
    under ``NUMBA_CACHE_DIR`` (its folder's name and a hash of the folder's path, as Numba
    names it)."""
    import hashlib
    from pathlib import Path

    folder = (root / rel).parent.resolve()
    dirs = [folder / "__pycache__"]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        hashed = hashlib.sha1(str(folder).encode()).hexdigest()
        dirs.append(Path(user) / f"{folder.name}_{hashed}")
    return dirs


def _remove_caches(root: Path, rels: Iterable[str]) -> None:
    import contextlib
    from pathlib import Path

    for rel in rels:
        stem = Path(rel).stem
        for d in _cache_dirs(root, rel):
            for pattern in (f"{stem}.*.nbi", f"{stem}.*.nbc"):
                for f in d.glob(pattern):
                    with contextlib.suppress(OSError):
                        f.unlink()


def check(root: str | Path | None = None, package: str = "quadarm") -> set[str] | None:
    """Remove the Numba caches of ``root``'s modules whose sources, or the sources of a module
    they import, changed since the last check (module doc). Returns the modules whose caches
    were removed (empty: nothing changed), or None where nothing could be checked (no
    writable ``__pycache__``)."""
    base = os.path.dirname(os.path.abspath(__file__)) if root is None else os.fspath(root)
    record = os.path.join(base, "__pycache__", RECORD)
    try:
        now = _sources(base)
        head = f"{_FORMAT} {_fingerprint(now)}"
        try:
            with open(record, encoding="utf-8") as f:
                if f.readline().strip() == head:
                    return set()
        except OSError:
            pass
        return _update(base, record, now, head, package)
    except OSError:
        return None


def _update(
    base: str, record: str, now: dict[str, tuple[int, int]], head: str, package: str
) -> set[str]:
    """:func:`check` where the files' sizes or times changed: which contents changed, the
    caches of the modules that depend on them removed, the record written."""
    import json
    from pathlib import Path

    root = Path(base)
    record_path = Path(record)
    try:
        lines = record_path.read_text(encoding="utf-8").split("\n", 1)
        if not lines[0].startswith(f"{_FORMAT} "):
            raise ValueError
        files: dict[str, list] = json.loads(lines[1])
    except (OSError, ValueError, IndexError, TypeError):
        files = {}
    digests = {}
    changed = set()
    for rel, stat in now.items():
        entry = files.get(rel)
        if entry is not None and tuple(entry[:2]) == stat:
            digests[rel] = entry[2]
            continue
        digests[rel] = _digest(root / rel)
        if entry is None or entry[2] != digests[rel]:
            changed.add(rel)
    gone = set(files) - set(now)
    # no record: whatever is cached may be stale
    stale = set(now) if not files else stale_modules(root, changed, package) | gone
    if stale:
        _remove_caches(root, stale)
    record_path.parent.mkdir(exist_ok=True)
    body = json.dumps({rel: [*now[rel], digests[rel]] for rel in sorted(now)})
    tmp = record_path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(f"{head}\n{body}", encoding="utf-8")
    os.replace(tmp, record_path)
    return {_module(rel, package) for rel in stale}


__all__ = ["RECORD", "check", "stale_modules"]
