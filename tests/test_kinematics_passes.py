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


def _tick_passes(sc: Any, ticks: int) -> Counter[tuple[str, str]]:
    """Passes per tick (each tick the same), over ``ticks`` ticks of the experiment loop's
    body after the scenario's start (the walk's crawl under way)."""
    plant, ctrl = sc.plant, sc.controller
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
    with counted(names) as calls:
        for _ in range(ticks):
            tick()
    per_tick = Counter({k: v // ticks for k, v in calls.items()})
    assert all(v % ticks == 0 for v in calls.values()), calls
    return per_tick


@pytest.mark.parametrize("world", ["realistic", "oracle"])
def test_standing_tick_has_one_controller_pass(world: str) -> None:
    passes = _tick_passes(stand_scenario("hyq-hyarm", world), 10)
    assert passes == Counter({
        ("ccrba", "controller"): 1,  # the one pass of the controller's model
        ("computeGeneralizedGravity", "controller"): 1,  # no variant without q (docstring)
    })  # fmt: skip


def test_walking_tick_passes() -> None:
    passes = _tick_passes(walk_scenario("hyq-hyarm", "realistic"), 10)
    assert passes == Counter({
        ("ccrba", "controller"): 1,
        ("computeGeneralizedGravity", "controller"): 1,
        ("rnea", "payload estimator"): 1,  # its own payload-free model (eq. 20)
        ("computeJointJacobians", "payload estimator"): 1,  # its Jacobian before the pass
    })  # fmt: skip
