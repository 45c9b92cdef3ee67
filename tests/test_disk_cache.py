"""Derived values kept on disk (quadarm/disk_cache.py): the computed bits, computed once per
key, recomputed where an entry is damaged, harmless where the folder cannot be written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import ARM_ROBOTS, desc
from quadarm import disk_cache
from quadarm.control import tuning


@pytest.fixture
def root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("QUADARM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("QUADARM_DERIVED_CACHE", raising=False)
    return tmp_path / "cache"


class Counting:
    """A computation that counts its calls."""

    def __init__(self, value: np.ndarray) -> None:
        self.value, self.calls = value, 0

    def __call__(self) -> np.ndarray:
        self.calls += 1
        return self.value.copy()


VALUE = np.array([0.1, 1.0 / 3.0, 2.0**-40, 12345.678901234567])


def test_a_value_is_computed_once_and_read_back_to_the_bit(root: Path) -> None:
    f = Counting(VALUE)
    first = disk_cache.derived("demo", "rule 1", b"input", 4, f)
    second = disk_cache.derived("demo", "rule 1", b"input", 4, f)
    assert f.calls == 1
    assert first.tobytes() == second.tobytes() == VALUE.tobytes()
    (entry,) = (root / "derived").iterdir()
    assert entry.name.startswith("demo-") and entry.suffix == ".json"


def test_the_key_holds_the_input_the_rule_the_kind_and_the_machine(
    root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    base = disk_cache.entry_path("demo", "rule 1", b"input")
    others = {
        disk_cache.entry_path("demo", "rule 1", b"inpuT"),
        disk_cache.entry_path("demo", "rule 2", b"input"),
        disk_cache.entry_path("other", "rule 1", b"input"),
        # the parts are length-prefixed: moving a byte from the rule to the input is another key
        disk_cache.entry_path("demo", "rule ", b"1input"),
    }
    monkeypatch.setattr(disk_cache, "machine_key", lambda: "another CPU")
    others.add(disk_cache.entry_path("demo", "rule 1", b"input"))
    assert base not in others and len(others) == 5
    assert base.parent == root / "derived"


def test_the_machine_key_names_what_the_bits_depend_on() -> None:
    key = disk_cache.machine_key()
    assert np.__version__ in key
    import scipy

    assert scipy.__version__ in key


@pytest.mark.parametrize(
    "text",
    [
        "{",  # cut short
        '{"kind": "demo", "values": [0.1, 0.2, 0.3]}',  # too few
        '{"kind": "demo", "values": [0.1, 0.2, 0.3, NaN]}',  # not finite
        '{"kind": "demo", "values": [0.1, 0.2, 0.3, "4"]}',  # not a float
        '{"kind": "demo", "values": [0.1, 0.2, 0.3, 4]}',  # an int: not what was written
        '{"kind": "another", "values": [0.1, 0.2, 0.3, 0.4]}',  # another kind's
        '{"values": [0.1, 0.2, 0.3, 0.4]}',  # no kind
        "[]",
    ],
)
def test_a_damaged_entry_is_computed_again_and_rewritten(root: Path, text: str) -> None:
    path = disk_cache.entry_path("demo", "rule 1", b"input")
    path.parent.mkdir(parents=True)
    path.write_text(text)
    f = Counting(VALUE)
    assert disk_cache.derived("demo", "rule 1", b"input", 4, f).tobytes() == VALUE.tobytes()
    assert f.calls == 1
    assert json.loads(path.read_text())["values"] == VALUE.tolist()


def test_a_folder_that_cannot_be_written_costs_only_the_time(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("QUADARM_CACHE", str(blocker))
    f = Counting(VALUE)
    for _ in range(2):
        assert disk_cache.derived("demo", "rule 1", b"input", 4, f).tobytes() == VALUE.tobytes()
    assert f.calls == 2 and blocker.read_text() == "not a folder"


def test_a_value_that_is_not_finite_or_not_n_long_is_not_kept(root: Path) -> None:
    for bad in (np.array([1.0, np.nan, 2.0, 3.0]), np.array([1.0, 2.0])):
        f = Counting(bad)
        disk_cache.derived("demo", "rule 1", bad.tobytes(), 4, f)
        disk_cache.derived("demo", "rule 1", bad.tobytes(), 4, f)
        assert f.calls == 2
    assert not (root / "derived").exists()


def test_switched_off_it_computes_every_time_and_writes_nothing(
    root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("QUADARM_DERIVED_CACHE", "0")
    f = Counting(VALUE)
    for _ in range(2):
        disk_cache.derived("demo", "rule 1", b"input", 4, f)
    assert f.calls == 2 and not root.exists()


def test_the_derived_m_bar_is_the_computed_one_to_the_bit(
    root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    d = desc(None, ARM_ROBOTS[0])
    monkeypatch.setenv("QUADARM_DERIVED_CACHE", "0")
    computed = tuning.derived_m_bar(d)
    monkeypatch.delenv("QUADARM_DERIVED_CACHE")
    stored = tuning.derived_m_bar(d)  # computed, then stored
    calls: list[int] = []
    real = tuning.choose_m_bar

    def counting(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(tuning, "choose_m_bar", counting)
    read = tuning.derived_m_bar(d)  # read back: no minimisation
    assert calls == []
    assert computed.tobytes() == stored.tobytes() == read.tobytes()
    assert read.shape == (d.n_arm,)
    # another armature is another input (the samples' diagonal), so another entry
    tuning.derived_m_bar(d, armature=0.02)
    assert calls == [1] and len(list((root / "derived").iterdir())) == 2


def test_the_m_bar_rule_is_its_functions_sources(
    root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import inspect

    from quadarm.control import tde

    rule = tuning._m_bar_rule()
    assert rule is not None
    for f in (tde.choose_m_bar, tde._weighted_norm_log, tuning._m_bar_of):
        assert inspect.getsource(f) in rule

    def unreadable(obj: object) -> str:
        raise OSError("no source")

    # without its sources the rule has no key: M̄ is computed and nothing is kept
    monkeypatch.setattr(inspect, "getsource", unreadable)
    assert tuning._m_bar_rule() is None
    d = desc(None, ARM_ROBOTS[0])
    assert tuning.derived_m_bar(d).shape == (d.n_arm,)
    assert not root.exists()
