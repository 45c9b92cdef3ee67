"""Pinocchio forward-kinematics passes per closed-loop tick, counted by wrapping Pinocchio.

Every Pinocchio function that composes the joint placements from a configuration ``q`` (a
forward-kinematics pass) is wrapped for the test and its calls counted per tick, per model.
The controller's model gets one pass, ``ccrba``'s, whose placements and Jacobians the model
state (feet, foot Jacobians, CoM, centroidal inertia) and the hand contact read. What remains
beside it, and why it is not shared (each would change results or is another configuration):

* ``computeGeneralizedGravity`` (the legs' gravity torques of eq. 7): Pinocchio's Python API
  has no variant that takes the placements already computed; the same torques from the
  subtree CoMs would be summed in another order;
* walking: the payload estimator's ``rnea`` and ``computeJointJacobians`` on its own
  payload-free model (eq. 20's ``τ_ID`` is the arm without payload; its end-effector
  Jacobian is needed before the controller's pass, which must follow the estimate).

The realistic world's base-state estimator, the leg IK (its Newton step at the *desired*
joint angles) and the walk reference's trunk-frame feet add no Pinocchio pass: their leg
kinematics are compiled (estimation/ekf_kernel.py, control/leg_ik_kernel.py). Where a robot's
legs are not four 3-joint revolute chains the leg IK falls back to Pinocchio
(``computeJointJacobians`` per step, ``framesForwardKinematics`` for the feet).

With the compiled kernels (model/native.py) the same Pinocchio algorithms run from C++, out of
the bindings' sight: there the kernels' calls are counted (each makes its Python counterpart's
passes, tests/test_native.py) and the bindings must see none.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from quadarm.bench import stand_scenario, walk_scenario
from quadarm.control import platform_tick, state
from quadarm.estimation import online_payload
from quadarm.model import native

#: Pinocchio functions that run a forward-kinematics pass when given q (argument 3).
FK_FUNCTIONS = (
    "forwardKinematics", "framesForwardKinematics", "computeJointJacobians", "rnea", "ccrba",
    "crba", "computeGeneralizedGravity", "nonLinearEffects", "computeAllTerms",
    "computeFrameJacobian", "centerOfMass", "jacobianCenterOfMass", "computeCentroidalMap",
    "computeCentroidalMomentum", "aba", "computeMinverse", "computeStaticTorque",
)  # fmt: skip


@contextmanager
def counted(names: dict[int, str]) -> Iterator[Counter[tuple[str, str]]]:
    """Count (function, model) of each pass while inside; ``names``: id(model) → label."""
    calls: Counter[tuple[str, str]] = Counter()
    saved = {f: getattr(pin, f) for f in FK_FUNCTIONS if hasattr(pin, f)}

    def wrap(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def counting(*args: Any, **kwargs: Any) -> Any:
            if len(args) >= 3 and isinstance(args[2], np.ndarray):  # given q: a pass
                calls[(name, names.get(id(args[0]), "other"))] += 1
            return fn(*args, **kwargs)

        return counting

    for f, fn in saved.items():
        setattr(pin, f, wrap(f, fn))
    try:
        yield calls
    finally:
        for f, fn in saved.items():
            setattr(pin, f, fn)


class _CountedKernel:
    """A compiled kernel whose ``run`` calls are counted as ``(name, model)``."""

    def __init__(self, kernel: Any, key: tuple[str, str], calls: Counter[tuple[str, str]]):
        self.kernel, self.key, self.calls = kernel, key, calls

    def run(self, *args: Any) -> None:
        self.calls[self.key] += 1
        self.kernel.run(*args)

    @property
    def address(self) -> int:  # for a call from compiled code, counted where it is made
        return int(self.kernel.address)


def _count_kernels(
    sc: Any, calls: Counter[tuple[str, str]], monkeypatch: pytest.MonkeyPatch
) -> None:
    ctrl = sc.controller
    ctrl.robot.state_kernel = _CountedKernel(
        ctrl.robot.state_kernel, ("StateKernel", "controller"), calls
    )
    p = ctrl.platform
    p._gravity = _CountedKernel(p._gravity, ("GravityKernel", "controller"), calls)
    fused_state = state._fused_state  # the model state's kernel, called from compiled code

    def counted_state(*args: Any) -> Any:
        calls[("StateKernel", "controller")] += 1
        return fused_state(*args)

    monkeypatch.setattr(state, "_fused_state", counted_state)
    # the controller's own model state (into its buffers, by pack) on the counted kernel
    ctrl.model_state = state.StateBuffers(ctrl.robot)
    packed_state = state._packed_state

    def counted_packed(*args: Any) -> Any:
        calls[("StateKernel", "controller")] += 1
        return packed_state(*args)

    monkeypatch.setattr(state, "_packed_state", counted_packed)
    # the fused tick calls the gravity kernel from compiled code: in front, which tick (one
    # call) runs through its own reference, or which the controller calls (two calls); and
    # tick_state the model state's kernel too, the call the controller hands the platform
    front, one, with_state = platform_tick.front, platform_tick.tick, platform_tick.tick_state

    def counted_front(*args: Any) -> Any:
        calls[("GravityKernel", "controller")] += 1
        return front(*args)

    def counted_tick(*args: Any) -> Any:
        calls[("GravityKernel", "controller")] += 1
        return one(*args)

    def counted_tick_state(*args: Any) -> Any:
        calls[("GravityKernel", "controller")] += 1
        calls[("StateKernel", "controller")] += 1
        return with_state(*args)

    monkeypatch.setattr(platform_tick, "front", counted_front)
    monkeypatch.setattr(platform_tick, "tick", counted_tick)
    monkeypatch.setattr(platform_tick, "tick_state", counted_tick_state)
    if ctrl.payload_estimator is not None:
        e = ctrl.payload_estimator
        if e.fused:  # the kernel called from the compiled update: count that call
            fused = online_payload._fused_update

            def counted_update(*args: Any) -> Any:
                calls[("PayloadKernel", "payload estimator")] += 1
                return fused(*args)

            monkeypatch.setattr(online_payload, "_fused_update", counted_update)
        else:
            e.kernel = _CountedKernel(e.kernel, ("PayloadKernel", "payload estimator"), calls)


def _tick_passes(sc: Any, ticks: int, monkeypatch: pytest.MonkeyPatch) -> Counter[tuple[str, str]]:
    """Passes per tick (each tick the same), over ``ticks`` ticks of the experiment loop's
    body after the scenario's start (the walk's crawl under way); with the compiled kernels,
    their calls beside the bindings' passes."""
    plant, ctrl = sc.plant, sc.controller
    kernel_calls: Counter[tuple[str, str]] = Counter()
    if native.available():
        _count_kernels(sc, kernel_calls, monkeypatch)
    names = {id(ctrl.robot.model): "controller"}
    platform = ctrl.platform
    names[id(platform.ik.model)] = "leg IK"
    if getattr(sc.reference, "ik", None) is not None:
        names[id(sc.reference.ik.model)] = "walk reference"
    if ctrl.payload_estimator is not None:
        names[id(ctrl.payload_estimator.model.model)] = "payload estimator"
    meas = plant.measure() if sc.sensing is None else sc.sensing.reset(plant)
    ctrl.reset(meas)
    stance = None

    def tick() -> None:
        nonlocal stance
        m = plant.measure() if sc.sensing is None else sc.sensing.measure(plant, stance)
        ref = sc.reference(plant.time, m)
        stance = ref.stance
        plant.apply(ctrl.compute(m, ref).tau)
        plant.step()

    for _ in range(sc.start + 5):
        tick()
    kernel_calls.clear()
    with counted(names) as calls:
        for _ in range(ticks):
            tick()
    calls.update(kernel_calls)
    if native.available() and ctrl.model_state.state is not None:  # the buffered path counted
        assert ctrl.state is ctrl.model_state.state
    per_tick = Counter({k: v // ticks for k, v in calls.items()})
    assert all(v % ticks == 0 for v in calls.values()), calls
    return per_tick


@pytest.fixture(params=["bindings", "native"])
def path(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Which path the scenarios are built with: Pinocchio's bindings, or the compiled kernels."""
    if request.param == "bindings":
        monkeypatch.setattr(native, "NATIVE", None)
    elif not native.available():
        pytest.skip(native.STATUS)
    return str(request.param)


#: What each compiled kernel runs (the passes of its Python counterpart; tests/test_native.py).
KERNEL_PASSES = {
    "StateKernel": ["ccrba"],  # then computeJointJacobians and the frames from its placements
    "GravityKernel": ["computeGeneralizedGravity"],
    "PayloadKernel": ["rnea", "computeJointJacobians"],
}


def _expected(path: str, passes: dict[tuple[str, str], int]) -> Counter[tuple[str, str]]:
    if path == "bindings":
        return Counter(passes)
    kernel_of = {p: k for k, ps in KERNEL_PASSES.items() for p in ps}
    return Counter({(kernel_of[f], model): 1 for (f, model) in passes})


@pytest.mark.parametrize("world", ["realistic", "oracle"])
def test_standing_tick_has_one_controller_pass(
    world: str, path: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    passes = _tick_passes(stand_scenario("hyq-hyarm", world), 10, monkeypatch)
    assert passes == _expected(path, {
        ("ccrba", "controller"): 1,  # the one pass of the controller's model
        ("computeGeneralizedGravity", "controller"): 1,  # no variant without q (docstring)
    })  # fmt: skip


def test_walking_tick_passes(path: str, monkeypatch: pytest.MonkeyPatch) -> None:
    passes = _tick_passes(walk_scenario("hyq-hyarm", "realistic"), 10, monkeypatch)
    assert passes == _expected(path, {
        ("ccrba", "controller"): 1,
        ("computeGeneralizedGravity", "controller"): 1,
        ("rnea", "payload estimator"): 1,  # its own payload-free model (eq. 20)
        ("computeJointJacobians", "payload estimator"): 1,  # its Jacobian before the pass
    })  # fmt: skip
