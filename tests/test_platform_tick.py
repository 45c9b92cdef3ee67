"""The platform controller's fused tick (control/platform_tick.py) against its call-by-call
path, to the bit: on walking runs (stance and swing ticks, the IK's guess and the previous
solution carried from tick to tick) of every registered robot (all have four 3-joint legs,
which the fused tick serves), and on the ticks
where a step fails (a non-finite problem, a reference of other shapes)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from conftest import ROBOTS, heap_allocations_per_call
from quadarm.bench import run_scenario, stand_scenario, walk_scenario
from quadarm.control.daqp_direct import QUADPROG
from quadarm.control.platform import PlatformController, PlatformOutput
from quadarm.control.state import model_state
from quadarm.experiments import compiled_tick
from quadarm.model import native

pytestmark = pytest.mark.skipif(
    not native.available() or QUADPROG is None,
    reason="the fused tick needs the compiled kernels (native/) and DAQP's direct call",
)


def _state(pc: PlatformController) -> tuple[Any, ...]:
    """What the controller carries from tick to tick (copies; the previous solution is the
    output's, compared with it)."""
    com_B0 = None if pc._com_B0 is None else pc._com_B0.copy()
    return pc._q_des.copy(), pc._com_B.copy(), com_B0, pc.ik._J.copy(), pc._previous


def _restore(pc: PlatformController, state: tuple[Any, ...]) -> None:
    q_des, com_B, com_B0, J, previous = state
    pc._q_des = q_des.copy()
    pc._com_B[:] = com_B
    pc._com_B0 = None if com_B0 is None else com_B0.copy()
    pc._previous = previous
    pc.ik._J[:] = J


def _same_output(a: PlatformOutput, b: PlatformOutput) -> None:
    for name in ("tau_legs", "forces_W", "q_legs_des"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    sa, sb = a.solution, b.solution
    assert sa is not None and sb is not None
    for f in dataclasses.fields(sa):
        if f.name == "solve_time_s":  # a wall-clock quantity
            continue
        x, y = getattr(sa, f.name), getattr(sb, f.name)
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        else:
            assert x == y or (x != x and y != y), (f.name, x, y)


def _both_paths(pc: PlatformController, captured: list[bool], states: list[bool]) -> None:
    """Make ``pc.compute`` run the call-by-call path, then (from the same state) the fused
    tick as two calls and as one (``one_call``, its solve timed inside), compare outputs and
    carried state, and go on with the one call's."""
    compute = pc.compute

    def both(s, ref, q_legs, qd_legs, state=None):  # type: ignore[no-untyped-def]
        # ``state``: the model state's call (the controller's), made by each path again:
        # first on the call-by-call path, inside the one call's compiled call on that one
        before = _state(pc)
        pc.fused_tick = False
        want = compute(s, ref, q_legs, qd_legs, state)
        want_state = _state(pc)
        pc.fused_tick = True
        for one_call in (False, True):
            _restore(pc, before)
            pc.one_call = one_call
            got = compute(s, ref, q_legs, qd_legs, state)
            _same_output(got, want)
            for a, b in zip(_state(pc)[:4], want_state[:4], strict=True):
                if a is None or b is None:
                    assert a is b
                else:
                    np.testing.assert_array_equal(a, b)
        assert got.solution is not None and 0.0 < got.solution.solve_time_s < 0.1
        states.append(state is not None)
        captured.append(bool(ref.stance.all()))
        return got

    pc.compute = both  # type: ignore[method-assign]


@pytest.mark.parametrize(
    ("robot", "world"),
    [(ROBOTS[0], "oracle")] + [(r, ("realistic", "oracle")[i % 2]) for i, r in enumerate(ROBOTS)],
)  # every registered robot, the worlds alternating; the first (hyq-hyarm) in both
def test_fused_tick_equals_call_by_call(
    robot: str, world: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the platform's own compute on every tick: the loop's compiled tick, which calls the
    # fused tick's kernel itself (tests/test_compiled_tick.py), switched off
    monkeypatch.setattr(compiled_tick, "ENABLED", False)
    sc = walk_scenario(robot, world)
    pc = sc.controller.platform
    assert pc._tick is not None, "the fused tick is not in use"
    captured: list[bool] = []
    states: list[bool] = []
    _both_paths(pc, captured, states)
    run_scenario(sc, 234, 100)  # the crawl's wait, then 100 + 3 × 234 ticks
    swing = sum(not all_stance for all_stance in captured)
    assert len(captured) >= 700 and 150 < swing < len(captured) - 150, swing
    assert all(states)  # the controller's model state's call was handed to the platform


def _standing_tick() -> tuple[PlatformController, Any, Any, np.ndarray, np.ndarray]:
    sc = stand_scenario("hyq-hyarm", "oracle")
    ctrl = sc.controller
    meas = sc.plant.measure()
    ctrl.reset(meas)
    ref = sc.reference(sc.plant.time, meas)
    s = model_state(ctrl.robot, meas)
    return ctrl.platform, s, ref, meas.q[ctrl.legs], meas.qd[ctrl.legs]


def _fused_against_reference(
    pc: PlatformController, s: Any, ref: Any, q: np.ndarray, qd: np.ndarray
) -> PlatformOutput:
    """One tick from a reset on the call-by-call path, then on the fused tick: the outputs
    compared; the fused tick's returned."""
    outs = []
    for fused, one_call in ((False, True), (True, False), (True, True)):
        pc.reset(q)
        pc.fused_tick, pc.one_call = fused, one_call
        outs.append(pc.compute(s, ref, q, qd))
    _same_output(outs[1], outs[0])
    _same_output(outs[2], outs[0])
    return outs[2]


def test_a_non_finite_problem_takes_the_same_fallback() -> None:
    pc, s, ref, q, qd = _standing_tick()
    s = dataclasses.replace(s, I_G=np.full((3, 3), np.nan))
    sol = _fused_against_reference(pc, s, ref, q, qd).solution
    assert sol is not None and sol.fallback_used and not sol.ok


def test_a_reference_of_other_shapes_builds_as_the_python_path() -> None:
    """A CoM velocity reference of one entry (broadcast by NumPy's PD law): the build's
    ``BUILD_BAD_SHAPES`` hands over to build_pd's own handling, as on the call-by-call path."""
    pc, s, ref, q, qd = _standing_tick()
    ref = dataclasses.replace(ref, com_vel_W=np.zeros(1))
    sol = _fused_against_reference(pc, s, ref, q, qd).solution
    assert sol is not None and sol.ok


@pytest.mark.parametrize("world", ["realistic", "oracle"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_fused_tick_allocates_nothing(
    robot: str, world: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The fused tick's work arrays live on the stack (quadarm.scratch): the model state, the
    leg gravity, the joint PD with the IK, the QP's build, DAQP's solve and eq. (7) in one
    compiled call make no heap array, on a walk's swing tick (the swing rates and
    feed-forward) and a stance tick."""
    from quadarm.control import platform_tick

    # every tick's call from Python, to capture it (and no compiled tick compiled while the
    # kernel's name is the capturing function's)
    monkeypatch.setattr(compiled_tick, "ENABLED", False)
    sc = walk_scenario(robot, world)
    calls: list[tuple[Any, ...]] = []
    tick_state = platform_tick.tick_state

    def capture(*args: Any) -> Any:
        calls.append(args)
        return tick_state(*args)

    platform_tick.tick_state = capture  # type: ignore[assignment]
    try:
        run_scenario(sc, 234, 100)  # the crawl's wait, then 802 ticks: stance and swing
    finally:
        platform_tick.tick_state = tick_state
    stance = 25  # tick_state's argument: the reference's stance feet
    kinds = {bool(np.all(args[stance])): args for args in calls}
    assert set(kinds) == {True, False}, "a stance and a swing tick"
    for args in kinds.values():
        assert heap_allocations_per_call(tick_state, *args) == 0
