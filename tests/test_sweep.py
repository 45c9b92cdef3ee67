"""``quadarm sweep``: parameters, up-front validation, a small sweep on a local Dask cluster that
matches the same runs one by one, and a failing run that does not stop the sweep.

Compared metrics leave out the wall-clock fields (``wall_time_s``, ``realtime_factor``) and
``out_dir``: see :data:`quadarm.sweep.WALL_CLOCK_FIELDS`.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import pytest
import tyro

from quadarm.commands.sweep import SweepCmd
from quadarm.errors import ConfigError, UnknownNameError
from quadarm.experiments.registry import run_experiment
from quadarm.sweep import (
    WALL_CLOCK_FIELDS,
    comparable,
    expand,
    parse_params,
    run_ids,
    run_sweep,
    scalar_metrics,
    validate,
)

#: Short static-arm runs (about 2 s each): 4.5 s simulated, metrics from 1.5 s on.
SHORT = {"duration_s": ["4.5"], "motion_start_s": ["0.5"], "settle_s": ["1.0"]}
PARAMS = {"freq_hz": ["0.5", "0.7"], "optimization": ["true", "false"], **SHORT}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b and type(a) is type(b)


# --------------------------------------------------------------------------- parameters


def test_parse_params() -> None:
    assert parse_params(["freq_hz=0.5, 0.6", "optimization=true,false"]) == {
        "freq_hz": ["0.5", "0.6"],
        "optimization": ["true", "false"],
    }
    assert parse_params([]) == {}


@pytest.mark.parametrize(
    ("item", "message"),
    [
        (["freq_hz"], "has no '='"),
        (["=0.5"], "has no name"),
        (["freq_hz="], "empty value"),
        (["freq_hz=0.5,,0.6"], "empty value"),
        (["freq_hz=0.5", "freq_hz=0.6"], "given twice"),
        (["freq_hz=0.5,0.5"], "lists the value '0.5' twice"),
    ],
)
def test_parse_params_errors(item: list[str], message: str) -> None:
    with pytest.raises(ConfigError, match=message) as err:
        parse_params(item)
    assert "\n" not in str(err.value)


def test_expand_order() -> None:
    combos = expand({"a": ["1", "2"], "b": ["x", "y", "z"]})
    assert combos[:4] == [{"a": "1", "b": "x"}, {"a": "1", "b": "y"}, {"a": "1", "b": "z"},
                          {"a": "2", "b": "x"}]  # fmt: skip
    assert len(combos) == 6 and expand({}) == [{}]
    assert run_ids({"a": ["1", "2"], "c": ["k"]}) == ["000-a=1", "001-a=2"]


def _no_cluster(*args: object) -> None:
    raise AssertionError("a cluster was started before the configs were validated")


def test_unknown_parameter_fails_before_any_run(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr("quadarm.sweep.dask_runner._client", _no_cluster)
    out = tmp_path / "sweep"
    with pytest.raises(UnknownNameError) as err:
        run_sweep("static-arm", {"freq_hz": ["0.5"], "frequency": ["1"]}, out, progress=False)
    msg = str(err.value)
    assert "'frequency'" in msg and "valid:" in msg
    for name in ("freq_hz", "amplitude_rad", "duration_s", "optimization", "seed"):
        assert name in msg
    assert "setup" not in msg
    assert not out.exists()


def test_bad_value_fails_before_any_run(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr("quadarm.sweep.dask_runner._client", _no_cluster)
    with pytest.raises(ConfigError, match=r"freq_hz.*2\.0 Hz.*combination freq_hz=9"):
        run_sweep("static-arm", {"freq_hz": ["0.5", "9"]}, tmp_path / "s", progress=False)
    with pytest.raises(ConfigError, match="not a boolean"):
        run_sweep("static-arm", {"optimization": ["maybe"]}, tmp_path / "s", progress=False)
    with pytest.raises(UnknownNameError, match="unknown experiment"):
        run_sweep("no-such-experiment", {}, tmp_path / "s", progress=False)
    with pytest.raises(ConfigError, match="--plot"):
        SweepCmd("static-arm", ("freq_hz=0.5",), plot="com_y_rms_p2p_m:seed").run()
    with pytest.raises(ConfigError, match=r"seed=-1 must be ≥ 0 \(sweep combination seed=-1"):
        run_sweep("walk", {"seed": ["0", "-1"]}, tmp_path / "s", progress=False)
    assert not (tmp_path / "s").exists()  # refused before a folder or a worker


def test_bad_names_fail_before_any_run(tmp_path: Path, monkeypatch) -> None:
    """A body or joint name only the robot's model knows is refused in one line before a folder
    or a worker, naming the combination; one setup is built per distinct set of text values."""
    from quadarm.experiments.walk import Walk

    monkeypatch.setattr("quadarm.sweep.dask_runner._client", _no_cluster)
    out = tmp_path / "s"
    push = "2:0,100,0:0.1"
    for params, pattern in (
        ({"push_body": ["trunk", "no_body"], "push": [push]}, "push_body='no_body' is not a body"),
        ({"joint_failure": ["lf_kfe_joint", "knee"]}, "joint_failure='knee' is not an actuated"),
    ):
        with pytest.raises(ConfigError, match=pattern) as err:
            run_sweep("walk", params, out, progress=False)
        assert "sweep combination" in str(err.value) and "\n" not in str(err.value)
    assert not out.exists()
    builds: list[int] = []
    build = Walk.build
    monkeypatch.setattr(Walk, "build", lambda self, c: builds.append(c.seed) or build(self, c))
    validate("walk", expand({"seed": ["0", "1", "2"], "push_body": ["trunk", "lf_foot"]}))
    assert len(builds) == 2  # one per body, not per seed


def test_robot_and_mount_are_parameters(monkeypatch) -> None:
    """The names are the registry's (``quadarm experiment`` flags without the dashes)."""
    from quadarm.experiments.registry import get_experiment, parameters

    for name in ("static-arm", "walk"):
        with pytest.raises(UnknownNameError) as err:
            validate(name, [{"no_such": "1"}])
        assert f"valid: {', '.join(parameters(get_experiment(name).Config))}" in str(err.value)
        assert "robot" in str(err.value) and "mount" in str(err.value)
    configs = validate(
        "static-arm", expand({"robot": ["hyq-hyarm", "go2+z1"], "mount": ["front-top"]})[1:]
    )
    assert (configs[0].setup.robot, configs[0].setup.mount) == ("go2+z1", "front-top")
    monkeypatch.setattr("quadarm.sweep.dask_runner._client", _no_cluster)
    with pytest.raises(UnknownNameError, match="unknown robot 'b2-z1'"):
        run_sweep("static-arm", {"robot": ["b1-z1", "b2-z1"]}, progress=False)


def test_sweep_over_robots(tmp_path: Path) -> None:
    """Two robots, one short static-arm run each: each run's log names its robot."""
    import h5py

    params = {"robot": ["hyq-hyarm", "b1-z1"], "duration_s": ["3"], **{
        k: v for k, v in SHORT.items() if k != "duration_s"}}  # fmt: skip
    table = run_sweep("static-arm", params, tmp_path / "sweep", workers=2, progress=False)
    assert table.n_errors == 0
    assert [r["robot"] for r in table.rows] == ["hyq-hyarm", "b1-z1"]
    assert [r["run_id"] for r in table.rows] == ["000-robot=hyq-hyarm", "001-robot=b1-z1"]
    for row in table.rows:
        with h5py.File(table.out_dir / row["run_id"] / "log.h5", "r") as f:
            assert f.attrs["robot"] == row["robot"]
        assert row["sim_time_s"] == pytest.approx(3.0)


def test_cli_flags() -> None:
    cmd = tyro.cli(
        SweepCmd,
        args=["static-arm", "--param", "freq_hz=0.5,0.6", "--param", "seed=1,2", "--workers", "3"],
    )
    assert cmd.experiment == "static-arm" and cmd.workers == 3
    assert cmd.param == ("freq_hz=0.5,0.6", "seed=1,2")
    assert cmd.scheduler is None and cmd.out is None and cmd.plot is None


# --------------------------------------------------------------------------- the sweep


def test_sweep_matches_single_runs(tmp_path: Path) -> None:
    table = run_sweep("static-arm", PARAMS, tmp_path / "sweep", workers=2, progress=False)

    # the local cluster listens on loopback only
    assert table.scheduler_address.startswith("tcp://127.0.0.1:")
    assert len(table.worker_addresses) == 2
    assert all(a.startswith("tcp://127.0.0.1:") for a in table.worker_addresses)

    assert [r["run_id"] for r in table.rows] == [
        "000-freq_hz=0.5-optimization=true",
        "001-freq_hz=0.5-optimization=false",
        "002-freq_hz=0.7-optimization=true",
        "003-freq_hz=0.7-optimization=false",
    ]
    assert [(r["freq_hz"], r["optimization"]) for r in table.rows] == [
        (0.5, True), (0.5, False), (0.7, True), (0.7, False)
    ]  # fmt: skip
    assert table.n_errors == 0 and all(r["error"] == "" for r in table.rows)

    # the same configs one by one, in this process
    for i, combo in enumerate(expand(PARAMS)):
        single = scalar_metrics(run_experiment("static-arm", combo, tmp_path / f"single{i}"))
        expected = comparable(single)
        assert set(WALL_CLOCK_FIELDS) - {"task_wall_s"} <= set(single)  # a worker adds it
        assert "com_y_rms_p2p_m" in expected and "seed" in expected
        row = table.rows[i]
        diff = {k: (row.get(k), v) for k, v in expected.items() if not _same(row.get(k), v)}
        assert not diff, f"run {i}: sweep vs single {diff}"
        assert (table.out_dir / row["run_id"] / "metrics.json").exists()

    # the table, three ways
    rows = list(csv.DictReader((table.out_dir / "sweep.csv").open()))
    assert len(rows) == 4 and list(rows[0]) == table.columns
    assert float(rows[2]["com_y_rms_p2p_m"]) == table.rows[2]["com_y_rms_p2p_m"]
    data = json.loads((table.out_dir / "sweep.json").read_text())
    assert data["n_runs"] == 4 and data["n_errors"] == 0
    # throughput: 4 runs on 2 workers, their own times inside the study's wall time
    tp = data["throughput"]
    assert tp["runs"] == 4 and tp["workers"] == 2
    assert 0.0 < tp["busy_s"] <= 2 * tp["wall_s"] + 1e-6
    assert tp["runs_per_minute"] == pytest.approx(240.0 / tp["wall_s"])
    assert 0.0 < tp["worker_utilisation"] <= 1.0 + 1e-6
    assert all(r["task_wall_s"] >= r["wall_time_s"] > 0 for r in table.rows)
    assert data["scheduler_address"] == table.scheduler_address
    assert data["rows"][1]["com_y_rms_p2p_m"] == table.rows[1]["com_y_rms_p2p_m"]
    pq = pytest.importorskip("pyarrow.parquet")
    arrow = pq.read_table(table.out_dir / "sweep.parquet")
    assert arrow.num_rows == 4
    assert arrow.column("com_y_rms_p2p_m").to_pylist() == table.column("com_y_rms_p2p_m")
    assert arrow.column("optimization").to_pylist() == [True, False, True, False]


def test_failed_run_does_not_stop_the_sweep(tmp_path: Path, capsys, monkeypatch) -> None:
    """Through the CLI command, on an existing (1-worker, in-process, loopback) cluster via
    --scheduler: run 1 fails on its worker (its build raises, as a plant that cannot be made
    would) and run 0 completes. Values the configs can check (a negative seed) and names only
    the model can (a body, a joint; run 0's setup is built once before the cluster is used) are
    refused before (test_bad_value_fails_before_any_run, test_bad_names_fail_before_any_run)."""
    from dask.distributed import LocalCluster

    from quadarm.errors import ConfigError as _ConfigError
    from quadarm.experiments.static_arm import StaticArm

    build = StaticArm.build

    def failing_build(self, config):  # type: ignore[no-untyped-def]
        if config.seed == 7:
            raise _ConfigError("seed=7 cannot be built (test)")
        return build(self, config)

    monkeypatch.setattr(StaticArm, "build", failing_build)
    out = tmp_path / "sweep"
    params = ["seed=0,7", "freq_hz=2.0", "duration_s=0.6", "motion_start_s=0", "settle_s=0",
              "arm_pose=home"]  # fmt: skip
    second = run_ids(parse_params(params))[1]
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:  # fmt: skip
        cmd = SweepCmd("static-arm", tuple(params), scheduler=cluster.scheduler_address, out=out)
        assert cmd.run() == 1  # some runs failed
    printed = capsys.readouterr().out
    assert "2 runs (1 failed)" in printed and "sweep.parquet" in printed
    assert "throughput: 2 runs in" in printed and "runs/min" in printed
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert rows[1]["run_id"] == second and "ConfigError" in rows[1]["error"]
    assert "seed=7" in rows[1]["error"] and rows[1]["com_y_rms_p2p_m"] == ""
    assert rows[0]["error"] == "" and float(rows[0]["sim_time_s"]) == pytest.approx(0.6)
    assert (out / "sweep_com_y_rms_p2p_m_vs_seed.png").stat().st_size > 5_000
