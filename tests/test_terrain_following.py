"""Terrain following of the crawl planner (planning/crawl.py, ``follow_terrain``): the ground
plane fitted to the feet, the trunk's attitude, the planner on a slope open loop, and the
closed-loop goal of the reliability issue — hyq-hyarm walks up a 10° slope in the realistic
world."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quadarm.planning.crawl import CrawlConfig, CrawlPlanner, GroundPlane, attitude

FEET = np.array([[0.37, 0.32, 0.0], [0.37, -0.32, 0.0], [-0.37, 0.32, 0.0], [-0.37, -0.32, 0.0]])
R_FOOT = 0.02
SLOPE_DEG = 10.0
SLOPE_START = 0.6


def test_plane_fit_recovers_a_plane_and_clips_a_steep_one() -> None:
    rng = np.random.default_rng(3)
    xy = rng.uniform(-1.0, 1.0, (4, 2))
    plane = GroundPlane(0.0)
    plane.fit(np.c_[xy, 0.1 + 0.17 * xy[:, 0] - 0.05 * xy[:, 1]])
    np.testing.assert_allclose([plane.h, *plane.g], [0.1, 0.17, -0.05], atol=1e-12)
    assert plane.height(np.array([0.5, 2.0])) == pytest.approx(0.1 + 0.085 - 0.1, abs=1e-12)
    steep = GroundPlane(0.0, max_deg=20.0)
    steep.fit(np.c_[xy, 2.0 * xy[:, 0]])  # 63°: clipped to 20° in the same direction
    assert steep.slope_deg() == pytest.approx(20.0, abs=1e-9)
    assert steep.g[1] == pytest.approx(0.0, abs=1e-12)


def test_attitude_is_yaw_pitch_roll() -> None:
    for yaw, pitch, roll in [(0.3, -0.17, 0.05), (-2.0, 0.4, -0.3)]:
        expected = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
        np.testing.assert_allclose(attitude(yaw, pitch, roll), expected, atol=1e-12)


def _ground(xy: np.ndarray) -> np.ndarray:
    """The slope of the stress campaign: flat, then rising along +x from SLOPE_START."""
    return np.tan(np.radians(SLOPE_DEG)) * np.maximum(xy[..., 0] - SLOPE_START, 0.0)


def _walk_open_loop(config: CrawlConfig, seconds: float):  # type: ignore[no-untyped-def]
    """The planner open loop: swing feet follow the reference but never enter the ground;
    stance feet are pressed onto it (as the GRF keeps them on the real robot)."""

    def arm(t: float):  # type: ignore[no-untyped-def]
        return np.zeros(6), np.zeros(6), np.zeros(6)

    planner = CrawlPlanner(config, np.array([0.0, 0.0, 0.55]), FEET, 0.0, R_FOOT, arm)
    dt = 1e-3
    feet = FEET.copy()
    feet[:, 2] = R_FOOT
    refs = []
    for k in range(round(seconds / dt)):
        ref = planner.reference(k * dt, feet, dt)
        refs.append(ref)
        feet = ref.feet_W.copy()
        on_ground = _ground(feet) + R_FOOT
        feet[:, 2] = np.where(ref.stance, on_ground, np.maximum(feet[:, 2], on_ground))
    return planner, refs


def test_planner_follows_a_slope_and_the_flat_planner_does_not() -> None:
    """After 20 s at 0.12 m/s every foot is on the slope: footholds on the ground, the CoM
    its initial height above the ground under it, the trunk pitched nose-up by the slope."""
    planner, refs = _walk_open_loop(CrawlConfig(), 20.0)
    ref = refs[-1]
    assert (ref.feet_W[:, 0] > SLOPE_START + 0.2).all()
    stance = ref.stance
    heights = ref.feet_W[stance, 2] - _ground(ref.feet_W[stance]) - R_FOOT
    # stance feet held where they touched down: within the touchdown threshold of the ground
    assert np.abs(heights).max() <= CrawlConfig().touchdown_threshold_m + 1e-9, heights
    assert planner.ground.slope_deg() == pytest.approx(SLOPE_DEG, abs=0.2)
    com_height = ref.com_W[2] - _ground(ref.com_W) - R_FOOT
    assert com_height == pytest.approx(0.55 - R_FOOT, abs=0.01)
    pitch = -np.arcsin(ref.R_base_W[2, 0])
    assert np.degrees(pitch) == pytest.approx(-SLOPE_DEG, abs=1.0)  # nose up
    # every foot of the last two cycles landed on the ground
    for t, _leg, p in planner.touchdowns[-8:]:
        assert abs(p[2] - _ground(p) - R_FOOT) <= CrawlConfig().touchdown_threshold_m + 1e-9, t
    # the first release's planner keeps the floor: its CoM reference stays at z = 0.55
    _, flat_refs = _walk_open_loop(replace(CrawlConfig(), follow_terrain=False), 20.0)
    assert flat_refs[-1].com_W[2] == pytest.approx(0.55, abs=1e-9)
    assert np.degrees(-np.arcsin(flat_refs[-1].R_base_W[2, 0])) == pytest.approx(0.0, abs=1e-9)


def test_references_stay_smooth_when_the_plane_changes() -> None:
    """A new fit moves the CoM height and the attitude through the second-order filter: no
    step in the height's or the pitch's rate reference between ticks."""
    _, refs = _walk_open_loop(CrawlConfig(), 14.0)
    z_rate = np.array([r.com_vel_W[2] for r in refs])
    pitch_rate = np.array([r.w_base_W[1] for r in refs])
    assert np.abs(np.diff(z_rate)).max() < 1e-3  # m/s per tick
    assert np.abs(np.diff(pitch_rate)).max() < 5e-3  # rad/s per tick
    assert np.abs(z_rate).max() > 0.005  # it did climb


def test_walks_up_a_ten_degree_slope_in_the_realistic_world() -> None:
    """The reliability issue's goal, at its threshold: the stress campaign's slope probe at 10°
    (quick search: 20 s, realistic world, seed 0) passes — no fall, at least 40 % of the
    commanded distance and the trunk past the slope's start with every foot on it."""
    from quadarm.stress.figures import BY_NAME, probe_for
    from quadarm.stress.probes import Conditions, walking

    figure = BY_NAME["slope_walk_max_deg"]
    assert figure.goal == (">=", 10.0)
    c = Conditions()
    trial = walking(probe_for(figure.name, 10.0, "", figure.quick, c), c)
    assert trial.passed, trial.detail
    assert trial.detail["height_gain_m"] > 0.1, trial.detail
