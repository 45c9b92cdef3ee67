"""The experiment loop's compiled per-tick helpers against the NumPy expressions they replaced."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import ROBOTS
from quadarm.control.so3 import exp_map
from quadarm.experiments import loop
from quadarm.experiments.loop import rpy_from_matrix, torque_ratios


def test_rpy_gives_libms_bits() -> None:
    """The compiled roll, pitch, yaw against libm's ``atan2`` (``math.atan2``) and ``hypot``
    (``np.hypot``'s; CPython's ``math.hypot`` is an algorithm of its own), the calls the
    compiled code makes. NumPy's ``arctan2`` gives libm's bits only where NumPy has no SIMD
    version of its own for the processor (on AVX-512 it differs in the last bit), so it is not
    the reference."""
    rng = np.random.default_rng(0)
    for R in exp_map(rng.standard_normal((20000, 3)) * 2.0):
        expected = np.array([
            math.atan2(R[2, 1], R[2, 2]),
            math.atan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0])),
            math.atan2(R[1, 0], R[0, 0]),
        ])  # fmt: skip
        assert np.array_equal(rpy_from_matrix(R), expected)
    assert np.array_equal(rpy_from_matrix(np.eye(3)), np.zeros(3))


def test_torque_ratios_are_the_maxima_of_abs_tau_over_effort() -> None:
    rng = np.random.default_rng(1)
    effort = rng.uniform(5.0, 150.0, 18)
    for _ in range(2000):
        tau = rng.standard_normal(18) * effort * rng.uniform(0.1, 2.0)
        ratio = np.abs(tau) / effort
        assert torque_ratios(tau, effort, 12) == (ratio.max(), ratio[:12].max())
    tau = np.zeros(18)
    tau[15] = np.nan  # an arm joint's NaN: the whole maximum is NaN, the legs' is not
    top, legs = torque_ratios(tau, effort, 12)
    assert np.isnan(top) and legs == 0.0
    tau[3] = np.nan
    assert all(np.isnan(v) for v in torque_ratios(tau, effort, 12))


def test_crawl_reference_rows_are_np_where() -> None:
    """The crawl's stance/swing row selection against np.where, to the bit, every stance set."""
    from quadarm.planning.crawl import _select_rows

    rng = np.random.default_rng(2)
    for code in range(16):
        stance = np.array([(code >> i) & 1 == 1 for i in range(4)])
        feet, swing_feet, swing_vel, swing_acc = rng.standard_normal((4, 4, 3))
        out = np.full((3, 4, 3), np.nan)
        _select_rows(stance, feet, swing_feet, swing_vel, swing_acc, *out)
        assert np.array_equal(out[0], np.where(stance[:, None], feet, swing_feet))
        assert np.array_equal(out[1], np.where(stance[:, None], 0.0, swing_vel))
        assert np.array_equal(out[2], np.where(stance[:, None], 0.0, swing_acc))


@pytest.mark.parametrize("world", ["realistic", "oracle"])
def test_the_compiled_log_row_gives_the_per_signal_writes_bits(
    world: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The closed loop's log written row by row in one compiled call (``COMPILED_ROW``) and
    signal by signal from :func:`tick_values`: the same datasets to the bit (a walk into its
    first swings, the estimator's signals in the realistic world)."""
    from quadarm.bench import walk_scenario

    logs = []
    for compiled in (True, False):
        monkeypatch.setattr(loop, "COMPILED_ROW", compiled)
        sc = walk_scenario("hyq-hyarm", world)
        path = tmp_path / f"{compiled}.h5"
        loop.run_closed_loop(
            sc.plant, sc.controller, sc.reference, (sc.start + 1500) * sc.plant.dt, path,
            stability_margin=sc.stability_margin, sensing=sc.sensing, progress=False,
        )  # fmt: skip
        with h5py.File(path) as f:
            logs.append({k: f[k][()] for k in f})
    assert logs[0].keys() == logs[1].keys() and ("contact_est" in logs[0]) == (world == "realistic")
    for k in logs[0].keys() - {"qp_time_s"}:  # the solver's wall-clock time differs by run
        assert (
            logs[0][k].shape == logs[1][k].shape and logs[0][k].tobytes() == logs[1][k].tobytes()
        ), k
    assert (logs[0]["stance"] == 0).any()  # swing ticks were logged


def _walk_log(robot: str, world: str, path: Path, ticks: int) -> dict[str, np.ndarray]:
    from quadarm.bench import walk_scenario

    sc = walk_scenario(robot, world)
    loop.run_closed_loop(
        sc.plant, sc.controller, sc.reference, (sc.start + ticks) * sc.plant.dt, path,
        stability_margin=sc.stability_margin, sensing=sc.sensing, progress=False,
    )  # fmt: skip
    with h5py.File(path) as f:
        return {k: f[k][()] for k in f}


@pytest.mark.parametrize(
    ("robot", "world"),
    [(ROBOTS[0], "oracle")] + [(r, ("realistic", "oracle")[i % 2]) for i, r in enumerate(ROBOTS)],
)
def test_the_truth_margin_and_row_in_one_call_give_the_three_calls_bits(
    robot: str, world: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """:class:`TickRecord`'s one compiled call (ground truth, stance margin, row) against
    ``plant.ground_truth``, ``stance_stability_margin`` and ``record_tick`` one after another:
    the same log to the bit, margins included, on a walk of every registered robot into its
    swings (the fall checks' ground truth made on both paths)."""
    from quadarm.bench import walk_scenario

    sc = walk_scenario(robot, world)
    assert sc.stability_margin is loop.stance_stability_margin
    assert loop.fused_record(sc.plant, sc.stability_margin)
    fused = _walk_log(robot, world, tmp_path / "fused.h5", 1200)
    monkeypatch.setattr(loop, "fused_record", lambda plant, margin: False)
    apart = _walk_log(robot, world, tmp_path / "apart.h5", 1200)
    assert fused.keys() == apart.keys()
    for k in fused.keys() - {"qp_time_s"}:  # the solver's wall-clock time differs by run
        assert fused[k].shape == apart[k].shape and fused[k].tobytes() == apart[k].tobytes(), k
    margin = fused["stability_margin_m"]
    assert np.isfinite(margin).all() and (margin > 0).any() and (fused["stance"] == 0).any()


def test_no_margin_in_one_call_gives_the_three_calls_bits(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Standing without a margin function: the fused tail writes NaN as the margin and the
    same log to the bit as the three calls (the estimator's signals included)."""
    from quadarm.bench import stand_scenario

    logs = []
    for fused in (True, False):
        if not fused:
            monkeypatch.setattr(loop, "fused_record", lambda plant, margin: False)
        sc = stand_scenario(ROBOTS[0], "realistic")
        assert sc.stability_margin is None and loop.fused_record(sc.plant, None) == fused
        path = tmp_path / f"{fused}.h5"
        loop.run_closed_loop(
            sc.plant, sc.controller, sc.reference, 0.3, path, sensing=sc.sensing, progress=False
        )
        with h5py.File(path) as f:
            logs.append({k: f[k][()] for k in f})
    for k in logs[0].keys() - {"qp_time_s"}:
        assert logs[0][k].tobytes() == logs[1][k].tobytes(), k
    assert np.isnan(logs[0]["stability_margin_m"]).all()


def test_a_margin_for_the_reference_takes_the_three_calls(tmp_path: Path) -> None:
    """Where the fused call leaves the margin to the reference (a foot's position NaN: the
    reference decides the hull), :class:`TickRecord` makes the three calls: the row is
    ``record_tick``'s, the margin the reference's NaN."""
    from quadarm.bench import walk_scenario
    from quadarm.io.recorder import Recorder

    sc = walk_scenario(ROBOTS[0], "oracle")
    meas = sc.plant.measure()
    sc.controller.reset(meas)
    ref = sc.reference(sc.plant.time, meas)
    out = sc.controller.compute(meas, ref)
    site = sc.plant.foot_site_ids[0]
    sc.plant.data.site_xpos[site, 0] = np.nan  # the truth the row reads
    gt = sc.plant.ground_truth()
    rows = []
    for path in ("fused.h5", "apart.h5"):
        with Recorder(tmp_path / path, loop.signals(sc.plant)) as rec:
            if path == "fused.h5":
                tail = loop.TickRecord(rec, sc.plant, None, loop.stance_stability_margin)
                assert tail.fused
                got = tail(0.0, meas, ref, out, 0.0, False)
                assert got is not None  # the three calls' ground truth
            else:
                margin = loop.stance_stability_margin(ref, gt)
                loop.record_tick(rec, 0.0, meas, ref, out, gt, margin, 0.0, sc.plant, None)
            rows.append(rec._rows[0].copy())
    assert rows[0].tobytes() == rows[1].tobytes()
    # the fused call did leave it: its code for this truth is the reference's
    from quadarm.planning.support_kernel import REFERENCE, _margin_value

    assert ref.stance[0] and _margin_value(gt.com_W, gt.feet_W, ref.stance, np.zeros(0))[0] == (
        REFERENCE
    )
    col = 0
    for name, shape in loop.signals(sc.plant).items():
        if name == "stability_margin_m":
            break
        col += int(np.prod(shape, dtype=int))
    margin = rows[0][col]
    assert margin == loop.stance_stability_margin(ref, gt) or math.isnan(margin)


def test_a_row_of_other_values_is_refused(tmp_path: Path) -> None:
    """Values that do not fill the log's row (the estimator's signals for a log without them)
    end in one clear error, nothing stored."""
    from quadarm.bench import walk_scenario
    from quadarm.io.recorder import Recorder

    sc = walk_scenario("hyq-hyarm", "realistic")
    assert sc.sensing is not None
    meas = sc.sensing.reset(sc.plant)
    sc.controller.reset(meas)
    ref = sc.reference(sc.plant.time, meas)
    out = sc.controller.compute(meas, ref)
    gt = sc.plant.ground_truth()
    with Recorder(tmp_path / "log.h5", loop.signals(sc.plant)) as rec:
        with pytest.raises(ValueError, match="columns"):
            loop.record_tick(rec, 0.0, meas, ref, out, gt, 0.0, 0.0, sc.plant, sc.sensing)
        assert rec._fill == 0
