"""Crawl planner unit tests: sequence, footholds, CoM inside the support triangle with the
margin before each lift-off, swing trajectories continuous with the clearance."""

from __future__ import annotations

import numpy as np
import pytest

from quadarm.errors import ConfigError, SolverError
from quadarm.planning.crawl import LEG_INDEX, CrawlConfig, CrawlPlanner, min_jerk, swing_point
from quadarm.planning.support import convex_hull_2d, project_into, stability_margin

FEET = np.array([[0.37, 0.32, 0.0], [0.37, -0.32, 0.0], [-0.37, 0.32, 0.0], [-0.37, -0.32, 0.0]])
R_FOOT = 0.02


def _arm(t: float):  # type: ignore[no-untyped-def]
    return np.zeros(6), np.zeros(6), np.zeros(6)


def _simulate(config: CrawlConfig, seconds: float, com0=(0.14, 0.01, 0.55)):  # type: ignore[no-untyped-def]
    """Run the planner open loop: the measured feet follow the reference exactly."""
    planner = CrawlPlanner(config, np.array(com0), FEET, 0.0, R_FOOT, _arm)
    dt = 1e-3
    feet = FEET.copy()
    feet[:, 2] = R_FOOT
    refs = []
    for k in range(round(seconds / dt)):
        ref = planner.reference(k * dt, feet, dt)
        refs.append(ref)
        feet = ref.feet_W.copy()
    return planner, refs


def test_sequence_and_one_swing_at_a_time() -> None:
    planner, refs = _simulate(CrawlConfig(), 6.0)
    order = [leg for _, leg, _ in planner.touchdowns]
    expected = [LEG_INDEX[n] for n in ("LH", "LF", "RH", "RF")]
    assert order[:8] == expected * 2
    assert all(r.stance.sum() >= 3 for r in refs)


def test_footholds_advance_one_step_per_cycle() -> None:
    cfg = CrawlConfig()
    planner, _ = _simulate(cfg, 12.0)
    by_leg: dict[int, list[np.ndarray]] = {}
    for _, leg, p in planner.touchdowns:
        by_leg.setdefault(leg, []).append(p)
    for leg, pts in by_leg.items():
        steps = np.diff(np.array(pts)[:, 0])
        first = cfg.step_length_m * (0.5 if leg in (2, 0) else 1.0)  # left pair: half step
        assert steps[0] == pytest.approx(cfg.step_length_m, abs=1e-5)
        assert np.allclose(steps, cfg.step_length_m, atol=1e-5)
        assert pts[0][0] - FEET[leg, 0] == pytest.approx(first, abs=1e-5)
        assert np.allclose(np.array(pts)[:, 1], FEET[leg, 1], atol=1e-6)  # no lateral drift


def test_com_inside_support_triangle_with_margin_before_each_liftoff() -> None:
    cfg = CrawlConfig(margin_m=0.04)
    planner, refs = _simulate(cfg, 8.0)
    dt = 1e-3
    for t, _leg, stance_feet, _ in planner.liftoffs:
        ref = refs[round(t / dt)]
        margin = stability_margin(ref.com_W[:2], stance_feet[:, :2])
        assert margin >= cfg.margin_m - 1e-6
    # and throughout every swing (the CoM holds still while a leg is in the air)
    for r in refs:
        if r.stance.sum() == 3:
            assert stability_margin(r.com_W[:2], r.feet_W[r.stance, :2]) >= cfg.margin_m - 1e-6


def test_swing_trajectory_continuity_and_clearance() -> None:
    p0, p1 = np.array([0.0, 0.3, 0.02]), np.array([0.2, 0.3, 0.02])
    T, h = 0.2, 0.08
    taus = np.linspace(0, 1, 2001)
    pos = np.array([swing_point(p0, p1, h, tau, T)[0] for tau in taus])
    vel = np.array([swing_point(p0, p1, h, tau, T)[1] for tau in taus])
    assert np.allclose(pos[0], p0) and np.allclose(pos[-1], p1)
    assert np.allclose(vel[0], 0) and np.allclose(vel[-1], 0)  # zero lift-off/touchdown speed
    assert pos[:, 2].max() == pytest.approx(p0[2] + h, abs=1e-6)
    # velocity is the derivative of position (finite differences)
    fd = np.gradient(pos, taus * T, axis=0)
    assert np.allclose(fd[5:-5], vel[5:-5], atol=2e-3)
    assert np.abs(np.diff(vel, axis=0)).max() < 0.01  # continuous velocity
    s, ds, _ = min_jerk(0.5)
    assert s == pytest.approx(0.5) and ds == pytest.approx(1.875)


def test_early_and_late_touchdown() -> None:
    cfg = CrawlConfig(blocked_touchdown_m=0.0)  # the height test and the wait alone
    planner = CrawlPlanner(cfg, np.array([0.14, 0.01, 0.55]), FEET, 0.0, R_FOOT, _arm)
    dt = 1e-3
    feet = FEET.copy()
    feet[:, 2] = R_FOOT
    t = 0.0
    while planner.stance.all():  # stand + shift
        ref = planner.reference(t, feet, dt)
        t += dt
    leg = int(np.flatnonzero(~planner.stance)[0])
    t_lift = t
    # early: the ground is higher than planned → the foot reads contact at 70 % of the swing
    while t - t_lift < 0.7 * cfg.swing_s:
        ref = planner.reference(t, feet, dt)
        feet[leg] = ref.feet_W[leg]  # the foot follows its swing in the air
        t += dt
    assert not planner.stance[leg]
    feet[leg, 2] = R_FOOT + 0.002
    planner.reference(t, feet, dt)
    assert planner.stance[leg] and planner.steps == 1
    # late: the next foot never reads contact; the schedule waits max_late_s, then goes on
    leg2 = int(np.flatnonzero(~planner.stance)[0])
    t_lift = t
    feet_air = feet.copy()
    feet_air[leg2, 2] = 0.5
    while not planner.stance[leg2]:
        planner.reference(t, feet_air, dt)
        t += dt
        assert t - t_lift < cfg.swing_s + cfg.max_late_s + 0.01
    assert t - t_lift >= cfg.swing_s + cfg.max_late_s - 0.01


def test_blocked_foot_touches_down() -> None:
    """A descending swing foot held above its reference (ground the plane does not predict)
    lands once it is ``blocked_touchdown_m`` above it, not before (the late rule's wait not
    needed); its measured position becomes the stance foot."""
    cfg = CrawlConfig()
    planner = CrawlPlanner(cfg, np.array([0.14, 0.01, 0.55]), FEET, 0.0, R_FOOT, _arm)
    dt = 1e-3
    feet = FEET.copy()
    feet[:, 2] = R_FOOT
    t = 0.0
    while planner.stance.all():
        planner.reference(t, feet, dt)
        t += dt
    leg = int(np.flatnonzero(~planner.stance)[0])
    t_lift = t
    held = None
    swing_z = np.nan  # the last swing reference height
    while not planner.stance[leg]:
        ref = planner.reference(t, feet, dt)
        if not ref.stance[leg]:
            swing_z = ref.feet_W[leg, 2]
        tau = (t - t_lift) / cfg.swing_s
        if held is None and tau > 0.62 and ref.feet_vel_W[leg, 2] < 0:
            held = ref.feet_W[leg, 2] + 0.01  # the foot stops 1 cm above its path (a step)
        feet[leg] = ref.feet_W[leg]
        if held is not None:
            feet[leg, 2] = max(held, ref.feet_W[leg, 2])
        t += dt
        assert t - t_lift < cfg.swing_s, "landed by the late rule, not as blocked"
    tau = (t - t_lift) / cfg.swing_s
    assert 0.6 < tau < 1.0
    foot = planner.feet[leg]
    assert foot[2] == pytest.approx(held)
    assert foot[2] - swing_z == pytest.approx(cfg.blocked_touchdown_m, abs=2e-3)


def test_bad_gait_parameters() -> None:
    with pytest.raises(ConfigError, match="speed_mps"):
        CrawlConfig(speed_mps=0.3)  # no time left to shift the CoM
    with pytest.raises(ConfigError, match="sequence"):
        CrawlConfig(sequence=("LH", "RF", "RH", "LF"))


def test_support_geometry() -> None:
    hull = convex_hull_2d(FEET[:, :2])
    assert len(hull) == 4
    assert stability_margin(np.zeros(2), FEET[:, :2]) == pytest.approx(0.32)
    assert stability_margin(np.array([1.0, 0.0]), FEET[:, :2]) == pytest.approx(-0.63)
    tri = FEET[[0, 1, 3], :2]
    q = project_into(np.zeros(2), [tri], 0.05)
    assert stability_margin(q, tri) == pytest.approx(0.05, abs=1e-9)
    with pytest.raises(SolverError):
        project_into(np.zeros(2), [tri, FEET[[0, 2, 3], :2]], 0.5)
