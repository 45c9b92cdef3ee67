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
