"""quadarm's cache folder, and values derived once per input and machine, kept there.

The folder is ``$QUADARM_CACHE`` (default ``$XDG_CACHE_HOME/quadarm``, else
``~/.cache/quadarm``); converted meshes live in its ``meshes/``
(:mod:`quadarm.robots.mesh_cache`), derived values in its ``derived/``.

A **derived value** is a short float vector that is a deterministic function of an input array
and a rule, but costly: the time-delay controller's M̄ of a robot
(:func:`quadarm.control.tuning.derived_m_bar`, a Nelder–Mead minimisation over 300 inertia
samples, ≈ 0.7 s of every run's start on this machine). :func:`derived` returns the stored
value where one exists for the same key, else computes, stores and returns it. The key is a
hash of

* the value's kind and the rule (``rule``: for M̄ the sources of the functions that compute
  it, and its constants),
* the input's bytes (the inertia samples: any change of the robot, its mount, the sampling
  envelope or the armature changes them),
* this machine's numerical identity (:func:`machine_key`): Python, NumPy and SciPy versions,
  the CPU model and ``OPENBLAS_CORETYPE``. The minimisation's last bits depend on the BLAS
  kernels OpenBLAS picks for the CPU (docs/architecture.md), so a home folder shared by
  machines of different CPUs never hands one machine another's bits.

A stored value is the computed one to the bit (JSON floats are written with ``repr``, which
round-trips). An entry is one JSON file written atomically (a temporary file, then
:func:`os.replace`); one that cannot be read, or holds anything but the expected number of
finite floats, is computed again and rewritten. A folder that cannot be written costs only the
time: the value is computed and returned. ``QUADARM_DERIVED_CACHE=0`` computes every time.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import platform
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

#: Bump when the entries' format changes.
FORMAT_VERSION = 1


def cache_root() -> Path:
    """quadarm's cache folder: ``$QUADARM_CACHE``, ``$XDG_CACHE_HOME/quadarm`` or
    ``~/.cache/quadarm``."""
    root = os.environ.get("QUADARM_CACHE", "").strip()
    if root:
        return Path(root).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "quadarm"


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


@functools.cache
def machine_key() -> str:
    """What a derived value's last bits depend on besides its input: the interpreter, NumPy
    and SciPy, the machine's architecture and CPU model, and ``OPENBLAS_CORETYPE``."""
    import scipy

    parts = (
        sys.version, np.__version__, scipy.__version__, platform.machine(), _cpu_model(),
        os.environ.get("OPENBLAS_CORETYPE", ""),
    )  # fmt: skip
    return "|".join(parts)


def enabled() -> bool:
    """Whether derived values are read from and written to the cache
    (``QUADARM_DERIVED_CACHE=0``: not)."""
    return os.environ.get("QUADARM_DERIVED_CACHE", "1").strip() != "0"


def entry_path(kind: str, rule: str, data: bytes) -> Path:
    """The file that holds the value of ``kind`` under ``rule`` for the input bytes ``data``
    on this machine."""
    h = hashlib.sha256()
    for part in (f"{FORMAT_VERSION}|{kind}|{rule}|{machine_key()}".encode(), data):
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return cache_root() / "derived" / f"{kind}-{h.hexdigest()[:32]}.json"


def derived(
    kind: str, rule: str, data: bytes, n: int, compute: Callable[[], np.ndarray]
) -> np.ndarray:
    """The ``n`` floats ``compute()`` returns for the input bytes ``data`` under ``rule``:
    read from the cache where stored, else computed and stored (see the module docstring)."""
    if not enabled():
        return np.asarray(compute(), dtype=float)
    path = entry_path(kind, rule, data)
    stored = _read(path, kind, n)
    if stored is not None:
        return stored
    value = np.asarray(compute(), dtype=float)
    if value.shape == (n,) and np.isfinite(value).all():
        entry = {"kind": kind, "rule": rule, "machine": machine_key(), "values": value.tolist()}
        try:
            write_atomic(path, json.dumps(entry, indent=1).encode())
        except OSError:
            pass  # a folder that cannot be written: computed each time, as without a cache
    return value


def _read(path: Path, kind: str, n: int) -> np.ndarray | None:
    try:
        entry = json.loads(path.read_text(encoding="utf-8"))
        values = entry["values"]
        ok = (
            entry["kind"] == kind
            and isinstance(values, list)
            and len(values) == n
            and all(type(v) is float and math.isfinite(v) for v in values)
        )
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return np.array(values, dtype=float) if ok else None


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` (its folder made) so that the file, where it exists, is
    whole: a temporary file in the same folder, then :func:`os.replace`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a cache is readable like any file
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
