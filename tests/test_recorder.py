"""The chunked HDF5 log: a run that fails midway leaves a readable file with what it had."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from quadarm.experiments.common import RobotSetup, StandingReference, build_system, home_arm
from quadarm.experiments.loop import run_closed_loop
from quadarm.io.recorder import Recorder, read_log
from quadarm.planning.arm_trajectories import ArmTrajectory


def test_chunks_and_partial_last_chunk(tmp_path) -> None:
    path = tmp_path / "log.h5"
    with Recorder(path, {"t": (), "x": (3,)}, chunk=4) as rec:
        for k in range(10):
            rec.record(t=k * 0.1, x=np.full(3, k))
    log = read_log(path)
    assert log["t"].shape == (10,) and log["x"].shape == (10, 3)
    assert np.allclose(log["x"][:, 0], np.arange(10))


def test_failure_midway_leaves_a_readable_log(tmp_path) -> None:
    plant, robot, wbc = build_system(RobotSetup(world="oracle"))
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))

    class CableCut:  # a scheduled plant event that fails
        t_s = 0.25

        def apply(self, plant_) -> None:  # type: ignore[no-untyped-def]
            raise RuntimeError("sensor cable cut")

    path = tmp_path / "log.h5"
    with pytest.raises(RuntimeError, match="sensor cable cut"):
        run_closed_loop(plant, wbc, ref, 1.0, path, events=(CableCut(),), progress=False)
    with h5py.File(path, "r") as f:
        assert "sensor cable cut" in str(f.attrs["failed"])
        assert int(f.attrs["rows"]) == 250
    log = read_log(path)
    assert log["t"].shape == (250,) and np.all(np.isfinite(log["com_W"]))


def test_whole_chunks_written_directly_equal_the_selection_writes(tmp_path) -> None:
    """Full aligned chunks go through write_direct_chunk: the file reads back exactly the
    recorded values (scalars, vectors, matrices, a zero-length signal, a partial last chunk),
    as the same file written row range by row range does, with the same chunk layout."""
    signals = {"t": (), "q": (18,), "m": (3, 4), "none": (0,)}
    rng = np.random.default_rng(3)

    def draw(shape: tuple[int, ...]) -> object:
        return rng.standard_normal(shape) if shape else float(rng.standard_normal())

    rows = [{k: draw(s) for k, s in signals.items()} for _ in range(1037)]
    paths = tmp_path / "direct.h5", tmp_path / "rows.h5"
    with Recorder(paths[0], signals, chunk=100) as rec:
        for r in rows:
            rec.record(**r)
    assert rec.direct_chunks == 10 * 3  # ten whole chunks of t, q and m; 37 rows the usual way
    with Recorder(paths[1], signals, chunk=100) as rec:
        for i, r in enumerate(rows):
            rec.record(**r)
            if i == 0:
                rec.flush()  # a partial chunk first: every later chunk is off the boundary
    assert rec.direct_chunks == 0
    with h5py.File(paths[0]) as a, h5py.File(paths[1]) as b:
        assert a.attrs["rows"] == b.attrs["rows"] == len(rows)
        for k, shape in signals.items():
            expected = np.array([r[k] for r in rows]).reshape(len(rows), *shape)
            np.testing.assert_array_equal(a[k][()], expected)
            np.testing.assert_array_equal(b[k][()], expected)
            if all(shape):
                assert a[k].chunks == b[k].chunks == (100, *shape)


def test_a_row_filled_whole_is_the_tick_recorded_signal_by_signal(tmp_path) -> None:
    """``row()`` and ``commit()`` (the closed loop's compiled writer fills the row) store what
    ``record`` stores: the signals' values flattened side by side in their order."""
    signals = {"t": (), "q": (5,), "m": (2, 3), "none": (0,), "b": (4,)}
    rng = np.random.default_rng(5)
    rows = []
    for _ in range(333):
        rows.append({"t": float(rng.standard_normal()), "q": rng.standard_normal(5),
                     "m": rng.standard_normal((2, 3)), "none": np.zeros(0),
                     "b": rng.random(4) < 0.5})  # fmt: skip
    paths = tmp_path / "record.h5", tmp_path / "row.h5"
    with Recorder(paths[0], signals, chunk=100) as rec:
        for r in rows:
            rec.record(**r)
    with Recorder(paths[1], signals, chunk=100) as rec:
        assert rec.width == 1 + 5 + 6 + 0 + 4
        for r in rows:
            row = rec.row()
            row[:] = np.concatenate([np.ravel(r[k]) for k in signals]).astype(float)
            rec.commit()
    with h5py.File(paths[0]) as a, h5py.File(paths[1]) as b:
        for k in signals:
            assert a[k][()].tobytes() == b[k][()].tobytes(), k
        assert a.attrs["rows"] == b.attrs["rows"] == len(rows)
