"""Stale compiled kernels (quadarm/kernel_cache.py): on a package of its own in a temporary
folder, the check removes the Numba cache files of the modules that import a changed module,
directly, through others or relatively, keeps the others, ignores a file whose time changed
but not its contents, and removes every cache of a tree it has no record of; on quadarm itself,
an edit of the legs' chain products marks the kernels that call them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from quadarm import kernel_cache

SOURCES = {
    "__init__.py": "",
    "a.py": "from fakepkg import b\n\ndef f():\n    return b.X\n",
    "b.py": "X = 1\n",
    "c.py": "def g():\n    from fakepkg.d import y\n    return y\n",
    "d.py": "y = 2\n",
    "sub/__init__.py": "",
    "sub/e.py": "from ..b import X\n",
}
#: a cache file of each module, as Numba names them (<module file>.<function>-<line>.py311.*)
CACHES = {
    "a.py": ["a.f-3.py311.nbi", "a.f-3.py311.1.nbc"],
    "b.py": ["b.h-1.py311.nbi"],
    "c.py": ["c.g-1.py311.nbi"],
    "sub/e.py": ["e.k-1.py311.nbi"],
}


def _tree(tmp: Path) -> Path:
    root = tmp / "fakepkg"
    for rel, text in SOURCES.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


def _cache_files(root: Path, folder: Path | None = None) -> dict[str, list[Path]]:
    out = {}
    for rel, names in CACHES.items():
        d = folder if folder is not None else (root / rel).parent / "__pycache__"
        out[rel] = [d / n for n in names]
    return out


def _make_caches(root: Path, folder: Path | None = None) -> None:
    for files in _cache_files(root, folder).values():
        for f in files:
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_bytes(b"compiled")


def _present(root: Path, folder: Path | None = None) -> set[str]:
    return {rel for rel, fs in _cache_files(root, folder).items() if all(f.exists() for f in fs)}


def _edit(path: Path, text: str | None = None) -> None:
    """Rewrite ``path`` (the same contents where ``text`` is None) with a later time."""
    body = path.read_text() if text is None else text
    st = path.stat()
    path.write_text(body)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10_000_000))


def test_the_importers_of_a_changed_module_lose_their_caches(tmp_path: Path) -> None:
    root = _tree(tmp_path)
    _make_caches(root)
    # no record yet: whatever is cached may be stale, so everything goes (once)
    assert kernel_cache.check(root, "fakepkg") == {
        "fakepkg", "fakepkg.a", "fakepkg.b", "fakepkg.c", "fakepkg.d", "fakepkg.sub",
        "fakepkg.sub.e",
    }  # fmt: skip
    assert _present(root) == set()
    _make_caches(root)
    assert kernel_cache.check(root, "fakepkg") == set()  # nothing changed
    assert _present(root) == set(CACHES)
    _edit(root / "b.py", "X = 3\n")  # a imports it, e relatively; c and d do not
    assert kernel_cache.check(root, "fakepkg") == {"fakepkg.a", "fakepkg.b", "fakepkg.sub.e"}
    assert _present(root) == {"c.py"}
    _make_caches(root)
    _edit(root / "d.py")  # a new time, the same contents: nothing is stale
    assert kernel_cache.check(root, "fakepkg") == set()
    assert _present(root) == set(CACHES)
    _edit(root / "d.py", "y = 4\n")  # c imports it inside a function
    assert kernel_cache.check(root, "fakepkg") == {"fakepkg.c", "fakepkg.d"}
    assert _present(root) == set(CACHES) - {"c.py"}
    assert kernel_cache.check(root, "fakepkg") == set()  # the record was written


def test_caches_under_numba_cache_dir_are_found(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    root = _tree(tmp_path)
    assert kernel_cache.check(root, "fakepkg") is not None  # the record
    cache_dir = tmp_path / "numba-cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache_dir))
    import hashlib

    folder = root.resolve()
    mirror = cache_dir / f"{folder.name}_{hashlib.sha1(str(folder).encode()).hexdigest()}"
    _make_caches(root, mirror)  # the top folder's modules: a, b, c (e lives in sub/)
    _edit(root / "b.py", "X = 5\n")
    assert kernel_cache.check(root, "fakepkg") == {"fakepkg.a", "fakepkg.b", "fakepkg.sub.e"}
    left = {rel for rel, fs in _cache_files(root, mirror).items() if all(f.exists() for f in fs)}
    assert left == {"c.py", "sub/e.py"}  # e's file in the top folder's mirror is not e's


def test_a_missing_package_is_not_checked(tmp_path: Path) -> None:
    assert kernel_cache.check(tmp_path / "nothing" / "here", "fakepkg") is None


def test_quadarm_is_checked_and_its_kernels_depend_on_what_they_call() -> None:
    assert kernel_cache.check() in (set(), None)  # the import checked it already
    root = Path(kernel_cache.__file__).parent
    stale = kernel_cache.stale_modules(root, [os.path.join("estimation", "ekf_kernel.py")])
    for rel in ("control/leg_ik_kernel.py", "control/platform_kernel.py",
                "control/platform_tick.py", "sim/sensing.py"):  # fmt: skip
        assert os.path.normpath(rel) in stale, rel
    assert os.path.normpath("control/tde.py") not in stale  # it does not use the legs' chains
    stale = kernel_cache.stale_modules(root, ["scratch.py"])  # every kernel with work arrays
    assert {os.path.normpath(r) for r in ("estimation/ekf_kernel.py", "control/grf_kernel.py",
            "planning/support_kernel.py")} <= stale  # fmt: skip


@pytest.mark.parametrize("text", ["def f(:\n", "\x00\x01"])
def test_a_file_that_does_not_parse_is_a_module_without_imports(tmp_path: Path, text: str) -> None:
    root = _tree(tmp_path)
    assert kernel_cache.check(root, "fakepkg") is not None
    _edit(root / "c.py", text)
    assert kernel_cache.check(root, "fakepkg") == {"fakepkg.c"}
