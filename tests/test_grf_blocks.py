"""GRF constraint blocks: rows by name, margins against direct formulas (with and without the
torque-limit rows), KKT and quadprog on block-built problems, fallback against every block."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grf_checks import check_constraints, check_kkt, solve_quadprog
from quadarm.control import grf
from quadarm.control.contacts import Contact, flat_ground_contacts
from quadarm.control.grf import GrfConfig, GrfProblem, GrfSolution, build_grf_qp, solve_grf
from quadarm.control.grf_constraints import (
    FrictionPyramid,
    LegTorqueLimits,
    NormalForceBounds,
)
from quadarm.errors import ConfigError

MASS = 100.0
I_G = np.diag([4.0, 12.0, 13.0])
COM = np.array([0.1, -0.05, 0.6])
FEET_W = COM + np.array(
    [[0.37, 0.25, -0.55], [0.37, -0.25, -0.55], [-0.37, 0.25, -0.55], [-0.37, -0.25, -0.55]]
)
LEGS = ("LF", "RF", "LH", "RH")
Z = np.zeros(3)


def leg_data(seed: int, c: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Leg Jacobians (c, 3, 3) [m/rad] and gravity-like torque biases (c, 3) [N·m]."""
    rng = np.random.default_rng(seed)
    return rng.normal(scale=0.3, size=(c, 3, 3)), rng.normal(scale=5.0, size=(c, 3))


def problem(
    tau_max: float | None, seed: int = 0, xdd: np.ndarray = Z, cfg: GrfConfig | None = None
) -> tuple[GrfProblem, np.ndarray, np.ndarray]:
    """Four flat stance feet, with LegTorqueLimits(±tau_max) unless tau_max is None."""
    J, bias = leg_data(seed)
    contacts = [Contact(LEGS[i], FEET_W[i], jacobian=J[i]) for i in range(4)]
    blocks = () if tau_max is None else (LegTorqueLimits(bias, np.full((4, 3), tau_max)),)
    cfg = GrfConfig() if cfg is None else cfg
    return build_grf_qp(contacts, COM, MASS, I_G, xdd, Z, cfg, blocks=blocks), J, bias


def direct_flat_margins(
    forces: np.ndarray, mu: float, f_min: float, f_max: float
) -> tuple[float, float]:
    """Flat ground: friction μ/√2 f_z − max(|f_x|, |f_y|) (the pyramid inscribed in the cone of
    μ) and normal bounds, min over feet [N]."""
    fx, fy, fz = np.abs(forces[:, 0]), np.abs(forces[:, 1]), forces[:, 2]
    cone = float(np.min(mu / math.sqrt(2.0) * fz - np.maximum(fx, fy)))
    normal = float(np.min(np.minimum(fz - f_min, f_max - fz)))
    return cone, normal


# ---------------------------------------------------------------------------- margins


@pytest.mark.parametrize("tau_max", [None, 1e4, 40.0])
def test_solution_margins_match_direct_formulas(tau_max: float | None) -> None:
    # xdd: a push forwards and up loads the friction pyramid; 40 N·m makes torque rows active.
    cfg = GrfConfig(mu=0.5)
    pr, J, bias = problem(tau_max, xdd=np.array([2.5, -1.0, 1.0]), cfg=cfg)
    sol = solve_grf(pr)
    assert sol.ok
    cone, normal = direct_flat_margins(sol.forces, cfg.mu, cfg.f_min, cfg.f_max)
    assert sol.min_cone_margin == pytest.approx(cone, abs=1e-9)
    assert sol.min_normal_margin == pytest.approx(normal, abs=1e-9)
    assert set(sol.margins) == {"friction_pyramid", "normal_force_bounds"} | (
        set() if tau_max is None else {"leg_torque_limits"}
    )
    if tau_max is not None:
        tau = bias - np.einsum("kij,ki->kj", J, sol.forces)  # eq. (7) + bias
        torque = float(np.min(tau_max - np.abs(tau)))
        assert sol.margins["leg_torque_limits"] == pytest.approx(torque, abs=1e-9)
    assert sol.margin == pytest.approx(min(sol.margins.values()))
    if tau_max == 40.0:  # the torque rows bind
        assert sol.margins["leg_torque_limits"] == pytest.approx(0.0, abs=1e-6)


def test_margins_of_any_force_ignore_other_blocks() -> None:
    # Forces that violate the pyramid on one foot and the torque limits on others: each block's
    # margin is its own, whichever rows the problem also has.
    with_rows, J, bias = problem(tau_max=50.0)
    without, *_ = problem(tau_max=None)
    rng = np.random.default_rng(3)
    cfg = with_rows.config
    for _ in range(20):
        f = rng.uniform([-150, -150, -50], [150, 150, 600], size=(4, 3))
        m_with, m_without = with_rows.margins(f), without.margins(f)
        cone, normal = direct_flat_margins(f, cfg.mu, cfg.f_min, cfg.f_max)
        for m in (m_with, m_without):
            assert m["friction_pyramid"] == pytest.approx(cone, abs=1e-9)
            assert m["normal_force_bounds"] == pytest.approx(normal, abs=1e-9)
        tau = bias - np.einsum("kij,ki->kj", J, f)
        assert m_with["leg_torque_limits"] == pytest.approx(np.min(50.0 - np.abs(tau)), abs=1e-9)


def test_margins_on_sloped_ground_with_per_contact_limits() -> None:
    # A hand contact on a wall (normal +x) with its own μ and bounds, next to three feet on a
    # 10° slope; margins from the contact frames, computed here from scratch.
    a = np.deg2rad(10.0)
    n_slope = np.array([np.sin(a), 0.0, np.cos(a)])
    contacts = [Contact(LEGS[i], FEET_W[i], n_slope) for i in range(3)]
    contacts.append(
        Contact("hand", COM + np.array([0.9, 0.0, 0.1]), (1.0, 0.0, 0.0), None, 0.3, 0.0, 60.0)
    )
    cfg = GrfConfig()
    pr = build_grf_qp(contacts, COM, MASS, I_G, np.array([1.0, 0, 0]), Z, cfg)
    sol = solve_grf(pr)
    assert sol.ok
    check_constraints(pr, sol.forces)
    check_kkt(pr, sol)
    np.testing.assert_allclose(sol.forces.ravel(), solve_quadprog(pr), atol=1e-6)
    mu = np.array([cfg.mu] * 3 + [0.3])
    lo, up = np.array([cfg.f_min] * 3 + [0.0]), np.array([cfg.f_max] * 3 + [60.0])
    for f in (sol.forces, np.random.default_rng(0).normal(scale=100.0, size=(4, 3))):
        n = np.einsum("ij,ij->i", f, pr.normals_W)
        t = np.abs(np.einsum("ikj,ij->ik", pr.tangents_W, f)).max(axis=1)
        m = pr.margins(f)
        assert m["friction_pyramid"] == pytest.approx(np.min(mu / math.sqrt(2) * n - t), abs=1e-9)
        assert m["normal_force_bounds"] == pytest.approx(np.min(np.minimum(n - lo, up - n)))
    # the frames are orthonormal and right-handed, the wall's normal is +x
    np.testing.assert_allclose(pr.normals_W[3], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(np.cross(pr.tangents_W[:, 0], pr.tangents_W[:, 1]), pr.normals_W)


# ---------------------------------------------------------------------------- rows by name


def test_rows_by_name_keep_the_paper_layout() -> None:
    pr, J, bias = problem(tau_max=100.0)
    c, mu = 4, (1.0 / math.sqrt(2.0)) * pr.config.mu  # the inscribed pyramid's half-width
    names = [name for name, _ in pr.blocks]
    assert names == ["friction_pyramid", "normal_force_bounds", "leg_torque_limits"]
    rows = dict(pr.blocks)
    feet = np.arange(c)[:, None]
    np.testing.assert_array_equal(rows["friction_pyramid"], (5 * feet + np.arange(4)).ravel())
    np.testing.assert_array_equal(rows["normal_force_bounds"], 5 * np.arange(c) + 4)
    np.testing.assert_array_equal(rows["leg_torque_limits"], np.arange(5 * c, 8 * c))
    assert pr.C.shape == (8 * c, 3 * c)
    # Foot i's rows, written out: pyramid (t ∓ μn), normal n, torque −J_iᵀ; zero elsewhere.
    x, y, z = np.eye(3)
    expected = np.zeros_like(pr.C)
    for i in range(c):
        cols = slice(3 * i, 3 * i + 3)
        expected[5 * i : 5 * i + 5, cols] = [x - mu * z, x + mu * z, y - mu * z, y + mu * z, z]
        expected[5 * c + 3 * i : 5 * c + 3 * i + 3, cols] = -J[i].T
    np.testing.assert_allclose(pr.C, expected, rtol=0, atol=1e-15)
    inf = np.inf
    lo_foot, up_foot = [-inf, 0, -inf, 0, pr.config.f_min], [0, inf, 0, inf, pr.config.f_max]
    np.testing.assert_array_equal(pr.lower, np.r_[np.tile(lo_foot, c), (-100.0 - bias).ravel()])
    np.testing.assert_array_equal(pr.upper, np.r_[np.tile(up_foot, c), (100.0 - bias).ravel()])


def test_block_rows_are_per_contact() -> None:
    pr, *_ = problem(tau_max=100.0)
    frames = pr.contacts
    for blk, m in ((FrictionPyramid(), 4), (NormalForceBounds(), 1)):
        coef, lower, upper = blk.rows(frames)
        assert coef.shape == (4, m, 3) and lower.shape == upper.shape == (4, m)
        rows = dict(pr.blocks)[blk.name].reshape(4, m)
        for i in range(4):
            np.testing.assert_array_equal(pr.C[rows[i], 3 * i : 3 * i + 3], coef[i])


def test_stacked_path_builds_the_same_problem() -> None:
    # flat_ground_contacts (the platform's per-tick path) = stack_contacts of Contact objects.
    J, bias = leg_data(1)
    blocks = (LegTorqueLimits(bias, np.full((4, 3), 60.0)),)
    cfg = GrfConfig()
    objects = [Contact(LEGS[i], FEET_W[i], jacobian=J[i]) for i in range(4)]
    stacked = flat_ground_contacts(LEGS, FEET_W, cfg, J)
    xdd = np.array([1.0, 0.5, 0.0])
    a = build_grf_qp(objects, COM, MASS, I_G, xdd, Z, cfg, blocks=blocks)
    b = build_grf_qp(stacked, COM, MASS, I_G, xdd, Z, cfg, blocks=blocks)
    for name in ("H", "g", "C", "lower", "upper", "A", "b"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.blocks[2][0] == b.blocks[2][0] and a.contacts.names == b.contacts.names
    np.testing.assert_array_equal(solve_grf(a).forces, solve_grf(b).forces)
    with pytest.raises(ConfigError, match="contacts were stacked with"):
        build_grf_qp(stacked, COM, MASS, I_G, xdd, Z, GrfConfig(mu=0.8))
    with pytest.raises(ConfigError, match=r"positions_W must have shape \(4, 3\)"):
        flat_ground_contacts(LEGS, FEET_W[:3], cfg)
    with pytest.raises(ConfigError, match="jacobians must have shape"):
        flat_ground_contacts(LEGS, FEET_W, cfg, J[:3])


def test_duplicate_block_names_are_refused() -> None:
    J, bias = leg_data(0)
    contacts = [Contact(LEGS[i], FEET_W[i], jacobian=J[i]) for i in range(4)]
    lim = LegTorqueLimits(bias, np.full((4, 3), 100.0))
    with pytest.raises(ConfigError, match="names must be unique"):
        build_grf_qp(contacts, COM, MASS, I_G, Z, Z, GrfConfig(), blocks=(lim, lim))


@pytest.mark.parametrize(
    ("override", "needle"),
    [
        ({"mu": 3.0}, "Contact 'hand': mu=3.0"),
        ({"f_min": 50.0, "f_max": 20.0}, "Contact 'hand': f_min=50.0 N, f_max=20.0 N"),
        ({"f_min": -1.0}, "Contact 'hand': f_min=-1.0 N"),
    ],
)
def test_bad_contact_limits_name_the_contact(override: dict[str, float], needle: str) -> None:
    hand = Contact("hand", COM + np.array([0.9, 0.0, 0.0]), (1.0, 0.0, 0.0))._replace(**override)
    with pytest.raises(ConfigError) as exc:
        build_grf_qp([hand], COM, MASS, I_G, Z, Z, GrfConfig())
    assert needle in str(exc.value)


# ---------------------------------------------------------------------------- optimality


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), c=st.sampled_from([1, 2, 3, 4]))
def test_block_built_problems_kkt_and_quadprog(seed: int, c: int) -> None:
    rng = np.random.default_rng(seed)
    J, bias = leg_data(seed, c)
    tau_max = rng.uniform(20.0, 200.0, size=(c, 3))  # often active
    normals = [None] * c
    if rng.random() < 0.5:
        normals = list(np.array([0.0, 0.0, 1.0]) + rng.uniform(-0.4, 0.4, size=(c, 3)))
    mu = [None] * c if rng.random() < 0.5 else list(rng.uniform(0.2, 1.2, size=c))
    contacts = [
        Contact(f"c{i}", FEET_W[i] + rng.uniform(-0.1, 0.1, 3), normals[i], J[i], mu[i])
        for i in range(c)
    ]
    cfg = GrfConfig(mu=rng.uniform(0.3, 1.0), f_min=rng.uniform(0.0, 20.0))
    xdd, wd = rng.uniform(-3.0, 3.0, 3), rng.uniform(-10.0, 10.0, 3)
    pr = build_grf_qp(
        contacts, COM, MASS, I_G, xdd, wd, cfg, blocks=(LegTorqueLimits(bias, tau_max),)
    )
    sol = solve_grf(pr)
    if not sol.ok:  # torque limits can make the problem infeasible (1–2 feet)
        assert sol.status == -1, sol.message
        return
    check_constraints(pr, sol.forces)
    check_kkt(pr, sol)
    np.testing.assert_allclose(sol.forces.ravel(), solve_quadprog(pr), atol=1e-6, rtol=1e-9)
    tau = bias - np.einsum("kij,ki->kj", J, sol.forces)
    assert np.all(np.abs(tau) <= tau_max + 1e-6)
    assert sol.margin >= -1e-6


# ---------------------------------------------------------------------------- fallback


def fail_daqp(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make DAQP report an iteration limit (exit flag −4) on any problem."""

    def solve(H: np.ndarray, *args: object) -> tuple[np.ndarray, float, int, dict[str, object]]:
        x = np.full(H.shape[0], np.nan)
        return x, np.nan, -4, {"lam": x}

    monkeypatch.setattr(grf.daqp, "solve", solve)


def test_fallback_accepts_feasible_previous_with_torque_rows(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    pr, *_ = problem(tau_max=100.0, xdd=np.array([0.5, 0.0, 0.0]))
    previous = solve_grf(pr)
    assert previous.ok and previous.margin >= -1e-9
    nxt, *_ = problem(tau_max=100.0, xdd=np.array([0.6, 0.0, 0.0]))
    fail_daqp(monkeypatch)
    sol = solve_grf(nxt, previous)
    assert sol.fallback_used and not sol.ok and "previous" in sol.message
    np.testing.assert_array_equal(sol.forces, previous.forces)
    assert sol.margins == nxt.margins(previous.forces)


def test_fallback_refuses_previous_that_breaks_only_the_torque_limits(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    loose, *_ = problem(tau_max=None, xdd=np.array([2.0, 0.0, 0.0]))
    previous = solve_grf(loose)
    tight, *_ = problem(tau_max=30.0)
    m = tight.margins(previous.forces)
    assert m["friction_pyramid"] >= 0.0 and m["normal_force_bounds"] >= 0.0
    assert m["leg_torque_limits"] < -1.0
    fail_daqp(monkeypatch)
    sol = solve_grf(tight, previous)
    assert sol.fallback_used and "static" in sol.message


def test_solution_margins_are_a_dict_by_block_name() -> None:
    sol = solve_grf(problem(tau_max=100.0)[0])
    assert isinstance(sol, GrfSolution)
    assert list(sol.margins) == ["friction_pyramid", "normal_force_bounds", "leg_torque_limits"]
