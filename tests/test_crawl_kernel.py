"""The crawl planner's compiled per-tick calls (planning/crawl_kernel.py) against its Python
path, to the bit: two planners fed the same measured feet, every field of every tick's
reference compared, over walks that take every branch (shifts, swings, early, on-time and late
touchdowns, a blocked foot; flat, turning, sloped ground, terrain following on and off)."""

from __future__ import annotations

import numpy as np
import pytest

from quadarm.planning.arm_trajectories import ArmTrajectory, JointSine
from quadarm.planning.crawl import CrawlConfig, CrawlPlanner

FEET0 = np.array([[0.37, 0.2, 0.02], [0.37, -0.2, 0.02], [-0.37, 0.2, 0.02], [-0.37, -0.2, 0.02]])
FIELDS = (
    "com_W", "com_vel_W", "R_base_W", "w_base_W", "arm_q", "arm_qd", "arm_qdd", "stance",
    "feet_W", "feet_vel_W", "feet_acc_W",
)  # fmt: skip


def _planner(config: CrawlConfig, compiled: bool) -> CrawlPlanner:
    arm = ArmTrajectory(np.zeros(6), (JointSine(0, 0.3, 0.5, 1.0),))
    p = CrawlPlanner(config, np.array([0.01, -0.02, 0.6]), FEET0, 0.1, 0.02, arm)
    p.compiled = compiled
    return p


@pytest.mark.parametrize(
    ("config", "slope", "lag"),
    [
        (CrawlConfig(), 0.0, 0.0),
        (CrawlConfig(yaw_rate_rps=0.15, speed_mps=0.08), 0.0, 0.0),
        (CrawlConfig(follow_terrain=False), 0.0, 0.0),
        (CrawlConfig(), 0.15, 0.0),  # a slope up x: the plane fitted, the trunk pitched
        (CrawlConfig(), 0.0, 0.012),  # feet lagging above their references: late touchdowns
        (CrawlConfig(blocked_touchdown_m=0.0), 0.05, 0.004),
        (CrawlConfig(), 0.0, -0.03),  # feet measured below their references: early touchdowns
        (CrawlConfig(), 0.0, 0.03),  # held 3 cm above: the blocked-foot rule
    ],
)
def test_compiled_reference_is_the_python_one(config: CrawlConfig, slope: float, lag: float):
    fast, ref = _planner(config, True), _planner(config, False)
    rng = np.random.default_rng(10)
    meas = FEET0.copy()
    touchdowns = 0
    for k in range(7000):
        t = 0.001 * k
        a, b = fast.reference(t, meas, 0.001), ref.reference(t, meas, 0.001)
        for f in FIELDS:
            x, y = getattr(a, f), getattr(b, f)
            assert x.shape == y.shape and x.tobytes() == y.tobytes(), (k, f)
        # the feet follow their references with noise, standing on the plane z = slope·x
        meas = b.feet_W + rng.normal(0.0, 0.002, (4, 3)) * [1.0, 1.0, 0.5]
        ground = 0.02 + slope * meas[:, 0]
        swing = ~b.stance
        meas[:, 2] = np.where(swing, np.maximum(meas[:, 2] + lag, ground), ground)
        touchdowns = len(ref.touchdowns)
    assert touchdowns >= 8
    assert [(t, leg, p.tobytes()) for t, leg, p in fast.touchdowns] == [
        (t, leg, p.tobytes()) for t, leg, p in ref.touchdowns
    ]
    assert fast.terrain_log == ref.terrain_log and fast.steps == ref.steps
    for name in ("com", "com_vel", "feet", "_filt", "swing_feet", "_planned"):
        assert getattr(fast, name).tobytes() == getattr(ref, name).tobytes(), name
