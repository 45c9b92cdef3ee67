"""``quadarm bench``: its JSON schema, consistent numbers, and a tick that is the loop's tick.

No timed thresholds: only what must hold on any machine (a tick contains a physics step; the
stages add up to the tick) and what can be checked exactly (the instrumented tick moves the
robot as the experiment loop does; the GRF step is the controller's; quadprog solves the same
QP as DAQP).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from quadarm.bench import (
    PLATFORM_PARTS,
    STAGES,
    grf_step,
    run_scenario,
    stand_scenario,
    walk_scenario,
)
from quadarm.cli import main
from quadarm.control import platform_tick
from quadarm.control.daqp_direct import QUADPROG
from quadarm.control.state import model_state
from quadarm.experiments.loop import run_closed_loop
from quadarm.model import native
from quadarm.sim import measure_kernel
from quadarm.sim.config import PlantConfig

SCENARIO_KEYS = {"tick_median_us", "tick_p99_us", "mj_step_median_us", "ratio", "realtime_factor"}
GRF_KEYS = {"step_median_us", "daqp_call_us", "wrapper_overhead_us", "quadprog_us"}


def test_json_schema_and_consistent_numbers(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--json", "--ticks", "200"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"stand", "walk", "grf", "machine", "oracle"} <= out.keys()
    assert out["world"] == "realistic" and out["stand"]["base_estimator"]
    assert out["machine"]["cpu_count"] >= 1 and len(out["machine"]["load_average"]) == 3
    assert out["machine"]["native_kernels"] == native.STATUS  # which path the ticks ran
    assert out["machine"]["compiled_oracle_reading"] == measure_kernel.available()
    both = [(out, "stand"), (out, "walk"), (out["oracle"], "stand"), (out["oracle"], "walk")]
    for parent, name in both:
        r = parent[name]
        assert SCENARIO_KEYS <= r.keys() and set(r["stages"]) == set(STAGES), name
        assert set(r["platform_parts"]) == set(PLATFORM_PARTS) | {"leg_ik"}
        assert r["platform_parts"]["leg_ik"] == r["platform_parts"]["joint_pd"]  # the alias
        assert all(r[k] > 0 for k in SCENARIO_KEYS), r
        assert all(v >= 0 for v in r["stages"].values()), r["stages"]
        assert r["tick_median_us"] >= r["mj_step_median_us"]  # a tick contains an mj_step
        assert r["tick_p99_us"] >= r["tick_median_us"]
        assert r["ratio"] == pytest.approx(r["tick_median_us"] / r["mj_step_median_us"])
        # the stages are the call-by-call tick's, which the compiled tick replaces
        assert sum(r["stages"].values()) <= 1.5 * r["stages_tick_median_us"]
        assert sum(r["platform_parts"][k] for k in PLATFORM_PARTS) <= 1.5 * r["stages"]["platform"]
        parts = r["platform_parts"]  # the fused tick's call(s), or the call-by-call path's
        one = parts["fused_tick"] > 0  # one call where the C library's clock is there
        two = parts["fused_front"] > 0 and parts["fused_back"] > 0
        assert (one or two) == (native.available() and QUADPROG is not None)
        assert (one or two) != (parts["joint_pd"] > 0), parts
        assert not (one and two) and one == (two is False and bool(platform_tick.CLOCK)), parts
        assert r["stages"]["platform"] > 0 and r["stages"]["step"] > 0
        assert r["fell"] is False  # the ticks timed whole: a robot standing or walking
        # the ticks are the compiled tick's (compiled_tick.py), but for a walk's gait events
        # (a phase's end, a touchdown), finished call by call
        assert r["ticks"] >= r["compiled_ticks"] >= 0.9 * r["ticks"], (name, r["world"])
        assert r["stages_tick_median_us"] > 0 and r["tick_median_us"] > 0
        assert r["noslip_iterations"] == PlantConfig().noslip_iterations  # the default plant
        # the estimator runs in the realistic world only, timed on its own unless its tick
        # and the sensors' reading are one compiled call (then within ``sensing``)
        assert r["fused_sensing"] == (r["world"] == "realistic"), r["world"]
        assert (r["stages"]["base_estimator"] > 0) == (
            r["world"] == "realistic" and not r["fused_sensing"]
        ), r["world"]
        assert r["stages"]["sensing"] > 0
        assert r["state_in_platform"]  # the platform controller makes the model state's call
        # the Numba runtime's count: every call from Python unboxes arrays, so never zero
        n_alloc = r["numba_allocations_per_tick"]
        assert n_alloc is not None and 0 < n_alloc < 1e4
    assert out["oracle"]["stand"]["world"] == "oracle"
    for r in (out["walk"], out["oracle"]["walk"]):
        assert r["payload_estimator"] and r["stages"]["payload_estimator"] > 0
    g = out["grf"]
    assert GRF_KEYS <= g.keys() and all(g[k] is not None and g[k] > 0 for k in GRF_KEYS - {
        "wrapper_overhead_us"})  # fmt: skip
    assert g["wrapper_overhead_us"] == pytest.approx(g["solve_grf_us"] - g["daqp_call_us"])
    assert g["step_median_us"] >= g["solve_grf_us"]  # the step contains the solve
    if g["daqp_direct_call_us"] is not None:  # which calls DAQP's C solver (daqp_direct)
        assert g["solve_grf_us"] >= g["daqp_direct_call_us"] > 0
    # quadprog, a second solver (dual active set, Goldfarb–Idnani), finds DAQP's optimum
    assert g["quadprog_max_force_diff_N"] < 1e-6
    for parent, name in both:  # the same step, right after the Python tick
        assert parent[name]["mj_step_interleaved_median_us"] > 0


def _plain_loop(sc, ticks: int, tmp: Path) -> None:  # type: ignore[no-untyped-def]
    run_closed_loop(
        sc.plant, sc.controller, sc.reference, ticks * sc.plant.dt, tmp / "log.h5",
        progress=False, stability_margin=sc.stability_margin, sensing=sc.sensing,
    )  # fmt: skip


@pytest.mark.parametrize("world", ["realistic", "oracle"])
@pytest.mark.parametrize("scenario", ["stand", "walk"])
def test_instrumented_tick_is_the_loop_tick(scenario: str, world: str, tmp_path: Path) -> None:
    """The bench's stage-by-stage tick and the experiment loop (run_closed_loop, with the
    realistic world's estimator where it runs) move the robot the same (same seeds, 80 ticks:
    20 to warm up, 20 timed stage by stage, 20 timed whole, 20 for the interleaved bare step;
    the walk's payload estimator included)."""
    build = stand_scenario if scenario == "stand" else walk_scenario
    a, b = build("hyq-hyarm", world), build("hyq-hyarm", world)
    times = run_scenario(a, 20, 20 - a.start)  # 20 warm-up ticks, 20 by stage, 20 whole, 20
    _plain_loop(b, 80, tmp_path)
    assert times.stages.shape == (20, len(STAGES))
    assert times.whole is not None and times.whole.shape == (20,) and times.whole.min() > 0
    # the ticks timed whole: the loop's, compiled but for a walk's gait events
    assert 20 >= times.compiled_ticks >= 18, times.compiled_ticks
    np.testing.assert_allclose(a.plant.data.qpos, b.plant.data.qpos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.plant.data.qvel, b.plant.data.qvel, rtol=0, atol=1e-12)
    assert a.controller.payload_estimate_kg == b.controller.payload_estimate_kg
    # the wrapped platform calls were restored
    assert "solve" not in vars(a.controller.platform.ik)


def test_grf_step_is_the_controllers() -> None:
    """grf_step's forces and eq. (7) torques equal the platform controller's own."""
    sc = stand_scenario("hyq-hyarm", "oracle")
    meas = sc.plant.measure()
    ref = sc.reference(sc.plant.time, meas)
    platform = sc.controller.platform
    robot = platform.robot
    s = model_state(robot, meas)
    platform.reset(meas.q[robot.leg_slice])
    out = platform.compute(s, ref, meas.q[robot.leg_slice], meas.qd[robot.leg_slice])
    g_legs = pin.computeGeneralizedGravity(robot.model, robot.data, s.q)[platform.leg_v]
    _, sol, tau_ff = grf_step(platform, s, ref, g_legs)
    np.testing.assert_allclose(sol.forces, out.forces_W, rtol=0, atol=1e-9)
    tau_expected = -(s.Jc.T @ out.forces_W.ravel())[platform.leg_v] + g_legs
    np.testing.assert_allclose(tau_ff, tau_expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "args",
    [["--ticks", "3"], ["--robot", "no-such-robot"], ["--world", "moon"]],
    ids=["ticks", "robot", "world"],
)
def test_bad_input_is_refused_in_one_line(args: list[str], capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["bench", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("quadarm: error:") and "\n" not in err
