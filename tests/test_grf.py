"""GRF QP (eqs. 5–6): KKT optimality, agreement with quadprog, constraints, fallback, config."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import ArrayLike

from grf_checks import check_constraints, check_kkt, solve_quadprog
from quadarm.control import grf
from quadarm.control.grf import (
    STATUS_EXCEPTION,
    STATUS_INVALID_INPUT,
    Contact,
    GrfConfig,
    GrfProblem,
    build_grf_qp,
    solve_grf,
    static_distribution,
)
from quadarm.errors import ConfigError

G = 9.81
MASS = 100.0
I_G = np.diag([4.0, 12.0, 13.0])
# CoM → feet (LF, RF, LH, RH) of a standing HyQ-sized robot [m], world frame.
FEET = np.array(
    [[0.37, 0.25, -0.55], [0.37, -0.25, -0.55], [-0.37, 0.25, -0.55], [-0.37, -0.25, -0.55]]
)


# ---------------------------------------------------------------------------- helpers


def contacts_at(feet: ArrayLike, normals: ArrayLike | None = None) -> list[Contact]:
    """One Contact per row of ``feet`` (world positions), named f0, f1, …"""
    feet = np.asarray(feet)
    n = [None] * len(feet) if normals is None else list(np.asarray(normals))
    return [Contact(f"f{i}", feet[i], n[i]) for i in range(len(feet))]


def random_problem(seed: int, n_feet: int) -> GrfProblem:
    """A random but physically plausible problem; the CoM may leave the support polygon and the
    demanded wrench may be unreachable, so constraints are often active."""
    rng = np.random.default_rng(seed)
    idx = rng.choice(4, size=n_feet, replace=False)
    feet = FEET[idx] + rng.uniform(-0.1, 0.1, size=(n_feet, 3))
    feet[:, :2] -= rng.uniform(-0.15, 0.15, size=2)  # CoM offset
    mass = rng.uniform(60.0, 150.0)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    I_G_W = Q @ np.diag(rng.uniform(2.0, 15.0, size=3)) @ Q.T
    config = GrfConfig(
        mu=rng.uniform(0.2, 1.2),
        f_min=rng.uniform(0.0, 30.0),
        f_max=rng.uniform(300.0, 1500.0),
        # Weight ranges around the defaults; far wider ones (α = 1e-6 with S spanning 1e-1…1e2)
        # give cond(H) ~ 1e8, where both solvers still agree on the optimum but x only to ~1e-5.
        alpha=10.0 ** rng.uniform(-4.5, -2.0),
        wrench_weights=tuple(10.0 ** rng.uniform(0.0, 1.5, size=6)),
        force_weights=tuple(rng.uniform(0.5, 2.0, size=3)),
    )
    normals = None
    if rng.random() < 0.3:  # sloped / uneven ground
        normals = np.array([0.0, 0.0, 1.0]) + rng.uniform(-0.5, 0.5, size=(n_feet, 3))
    com = rng.uniform(-1.0, 1.0, size=3)  # lever arms are position − CoM
    return build_grf_qp(
        contacts_at(feet + com, normals),
        com,
        mass,
        I_G_W,
        rng.uniform(-3.0, 3.0, size=3),
        rng.uniform(-10.0, 10.0, size=3),
        config,
    )


def standing_problem(config: GrfConfig, feet: np.ndarray = FEET) -> GrfProblem:
    return build_grf_qp(contacts_at(feet), np.zeros(3), MASS, I_G, np.zeros(3), np.zeros(3), config)


# ---------------------------------------------------------------------------- structure


def test_problem_structure_matches_equations() -> None:
    cfg = GrfConfig()
    xdd, wd = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.0, -0.4])
    pr = build_grf_qp(contacts_at(FEET), np.zeros(3), MASS, I_G, xdd, wd, cfg)
    k = 12
    assert pr.n_contacts == 4 and pr.H.shape == (k, k) and pr.C.shape == (20, k)
    # Eq. (5): A f = [Σf; Σ p×f] for any f.
    f = np.random.default_rng(0).normal(size=(4, 3))
    np.testing.assert_allclose(pr.A @ f.reshape(-1), np.r_[f.sum(0), np.cross(FEET, f).sum(0)])
    np.testing.assert_allclose(pr.b, np.r_[MASS * (xdd - np.array([0, 0, -G])), I_G @ wd])
    # Eq. (6): ½fᵀHf + gᵀf = (Af−b)ᵀS(Af−b) + α fᵀWf − bᵀSb.
    x = f.reshape(-1)
    S, W = cfg.S, cfg.W(4)
    e = pr.A @ x - pr.b
    lhs = 0.5 * x @ pr.H @ x + pr.g @ x
    rhs = e @ S @ e + cfg.alpha * x @ W @ x - pr.b @ S @ pr.b
    assert lhs == pytest.approx(rhs, rel=1e-10, abs=1e-8)
    np.testing.assert_array_equal(pr.H, pr.H.T)
    # Cached constraint data must not leak between problems.
    pr.C[:] = 0.0
    assert np.any(build_grf_qp(contacts_at(FEET), np.zeros(3), MASS, I_G, xdd, wd, cfg).C != 0.0)


# ---------------------------------------------------------------------------- optimality


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_feet=st.sampled_from([1, 2, 3, 4]))
def test_random_problems_kkt_and_quadprog(seed: int, n_feet: int) -> None:
    pr = random_problem(seed, n_feet)
    sol = solve_grf(pr)
    assert sol.ok and not sol.fallback_used and sol.status == 1, sol.message
    assert np.all(np.isfinite(sol.forces)) and sol.forces.shape == (n_feet, 3)
    check_constraints(pr, sol.forces)
    assert sol.min_cone_margin >= -1e-6 and sol.min_normal_margin >= -1e-6
    check_kkt(pr, sol)
    ref = solve_quadprog(pr)
    np.testing.assert_allclose(sol.forces.reshape(-1), ref, atol=1e-6, rtol=1e-9)
    np.testing.assert_allclose(sol.wrench_error, pr.A @ ref - pr.b, atol=1e-5)


def test_four_feet_standing_reaches_wrench() -> None:
    pr = standing_problem(GrfConfig(alpha=1e-9))
    sol = solve_grf(pr)
    assert sol.ok
    np.testing.assert_allclose(pr.A @ sol.forces.reshape(-1), pr.b, atol=1e-6)
    assert sol.residual < 1e-6
    # Symmetric stance: the weight is shared equally and vertically. (With α this tiny the
    # internal-force directions, which only α determines, are resolved to ~1e-5 N: H has a
    # condition number ~1e10.)
    expected = np.tile([0.0, 0.0, MASS * G / 4], (4, 1))
    np.testing.assert_allclose(sol.forces, expected, atol=1e-4)
    assert sol.min_cone_margin == pytest.approx(0.6 / math.sqrt(2) * MASS * G / 4, abs=1e-3)
    assert sol.min_normal_margin == pytest.approx(MASS * G / 4 - 10.0, abs=1e-3)
    # With the default α the minimum-norm split is sharp and the wrench bias tiny.
    sol = solve_grf(standing_problem(GrfConfig()))
    np.testing.assert_allclose(sol.forces, expected * (1.0 - 1e-4 / 4), atol=1e-7, rtol=1e-6)
    assert sol.residual < MASS * G * 1e-4


def test_four_feet_default_alpha_bias_is_small() -> None:
    # CoM shifted towards the front-left feet (as with the arm mounted), moving demand.
    feet = FEET - np.array([0.08, 0.05, 0.0])
    pr = build_grf_qp(
        contacts_at(feet),
        np.zeros(3),
        MASS,
        I_G,
        np.array([0.3, -0.2, 0.5]),
        np.array([1.0, -2.0, 0.5]),
        GrfConfig(),
    )
    sol = solve_grf(pr)
    assert sol.ok
    check_constraints(pr, sol.forces)
    assert sol.residual < 0.1  # [N, N·m] out of ≈ 1 kN
    # The load moves to the feet closer to the CoM.
    fz = sol.forces[:, 2]
    assert fz[0] > fz[3]


def test_two_feet_diagonal_pair_well_posed() -> None:
    # LF and RH, CoM above the middle of the diagonal.
    feet = FEET[[0, 3]]
    cfg = GrfConfig()
    pr = standing_problem(cfg, feet)
    assert np.all(np.linalg.eigvalsh(pr.H) > 0.0)  # α > 0 makes H positive definite
    assert np.linalg.matrix_rank(pr.A) < 6  # ... although A is rank deficient
    sol = solve_grf(pr)
    assert sol.ok and np.all(np.isfinite(sol.forces))
    check_constraints(pr, sol.forces)
    assert sol.residual < 0.1
    np.testing.assert_allclose(sol.forces[:, 2], MASS * G / 2, rtol=1e-4)
    check_kkt(pr, sol)


@pytest.mark.parametrize("n_feet", [1, 2, 3])
def test_few_feet_unreachable_wrench_still_constrained(n_feet: int) -> None:
    # Three feet with the CoM outside the support triangle: the moment cannot be met.
    feet = FEET[:n_feet] + np.array([0.5, 0.0, 0.0])
    pr = build_grf_qp(
        contacts_at(feet), np.zeros(3), MASS, I_G, np.array([4.0, 0.0, 0.0]), np.zeros(3),
        GrfConfig(mu=0.3),
    )  # fmt: skip
    sol = solve_grf(pr)
    assert sol.ok
    check_constraints(pr, sol.forces)
    check_kkt(pr, sol)
    assert sol.residual > 1.0
    assert min(sol.min_cone_margin, sol.min_normal_margin) == pytest.approx(sol.margin)


def test_sloped_ground_normals() -> None:
    # 15° slope about the world y axis: every foot's normal tilts towards +x.
    a = np.deg2rad(15.0)
    n = np.array([np.sin(a), 0.0, np.cos(a)])
    cfg = GrfConfig(mu=0.5)
    pr = build_grf_qp(
        contacts_at(FEET, np.tile(n, (4, 1))), np.zeros(3), MASS, I_G, np.zeros(3), np.zeros(3), cfg
    )
    np.testing.assert_allclose(pr.normals_W, np.tile(n, (4, 1)))
    np.testing.assert_allclose(
        np.einsum("ikj,ij->ik", pr.tangents_W, pr.normals_W), 0.0, atol=1e-15
    )
    sol = solve_grf(pr)
    assert sol.ok
    check_constraints(pr, sol.forces)
    np.testing.assert_allclose(pr.A @ sol.forces.reshape(-1), pr.b, atol=0.1)
    # Explicit vertical normals reproduce the flat-ground problem.
    pr_z = build_grf_qp(
        contacts_at(FEET, np.tile([0.0, 0.0, 2.0], (4, 1))),
        np.zeros(3),
        MASS,
        I_G,
        np.zeros(3),
        np.zeros(3),
        cfg,
    )
    np.testing.assert_allclose(pr_z.C, standing_problem(cfg).C, atol=1e-15)


def test_bad_inputs_raise_config_error() -> None:
    cfg = GrfConfig()
    z = np.zeros(3)
    with pytest.raises(ConfigError, match="position_W"):
        build_grf_qp(contacts_at(np.zeros((4, 2))), z, MASS, I_G, z, z, cfg)
    with pytest.raises(ConfigError, match="contacts is empty"):
        build_grf_qp([], z, MASS, I_G, z, z, cfg)
    with pytest.raises(ConfigError, match="mass"):
        build_grf_qp(contacts_at(FEET), z, -1.0, I_G, z, z, cfg)
    with pytest.raises(ConfigError, match="'f2': normal_W must be a non-zero vector"):
        normals = np.tile([0.0, 0.0, 1.0], (4, 1))
        normals[2] = 0.0
        build_grf_qp(contacts_at(FEET, normals), z, MASS, I_G, z, z, cfg)


# ---------------------------------------------------------------------------- fallback


def inconsistent(problem: GrfProblem) -> GrfProblem:
    """Same problem with foot 0's normal-force row made impossible (lower > upper)."""
    lower = problem.lower.copy()
    upper = problem.upper.copy()
    lower[4], upper[4] = 500.0, 100.0
    return dataclasses.replace(problem, lower=lower, upper=upper)


def test_infeasible_problem_falls_back_to_static_distribution() -> None:
    pr = inconsistent(standing_problem(GrfConfig()))
    sol = solve_grf(pr)  # must not raise
    assert sol.status == -1 and "infeasible" in sol.message
    assert sol.fallback_used and not sol.ok
    np.testing.assert_allclose(sol.forces, static_distribution(pr))
    np.testing.assert_allclose(sol.forces, np.tile([0.0, 0.0, MASS * G / 4], (4, 1)))
    check_constraints(pr, sol.forces)
    np.testing.assert_array_equal(sol.duals, 0.0)


def fail_daqp(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make DAQP report an iteration limit (exit flag −4) on any problem."""

    def solve(H: np.ndarray, *args: object) -> tuple[np.ndarray, float, int, dict[str, object]]:
        x = np.full(H.shape[0], np.nan)
        return x, np.nan, -4, {"lam": x}

    monkeypatch.setattr(grf.daqp, "solve", solve)


def test_fallback_prefers_previous_solution_of_same_size(monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = GrfConfig()
    good = solve_grf(
        build_grf_qp(
            contacts_at(FEET), np.zeros(3), MASS, I_G, np.array([0.5, 0, 0]), np.zeros(3), cfg
        )
    )
    three = solve_grf(standing_problem(cfg, FEET[:3]))
    assert good.ok and three.ok
    fail_daqp(monkeypatch)
    sol = solve_grf(standing_problem(cfg), previous=good)
    assert sol.fallback_used and "previous" in sol.message
    np.testing.assert_array_equal(sol.forces, good.forces)
    assert sol.forces is not good.forces
    # A previous solution with another foot count is not used.
    sol = solve_grf(standing_problem(cfg), previous=three)
    assert sol.fallback_used and "static" in sol.message
    check_constraints(standing_problem(cfg), sol.forces)


def test_fallback_rejects_previous_that_violates_limits(monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = GrfConfig(f_max=200.0)
    pr = standing_problem(cfg)
    bad_prev = dataclasses.replace(solve_grf(pr), forces=np.tile([0.0, 0.0, 900.0], (4, 1)))
    fail_daqp(monkeypatch)
    sol = solve_grf(pr, previous=bad_prev)
    assert sol.fallback_used and "static" in sol.message
    np.testing.assert_allclose(sol.forces[:, 2], 200.0)  # clipped to f_max
    check_constraints(pr, sol.forces)


def test_fallback_rejects_previous_on_inconsistent_rows() -> None:
    # No force meets lower > upper, so neither does a previous solution.
    cfg = GrfConfig()
    good = solve_grf(standing_problem(cfg))
    sol = solve_grf(inconsistent(standing_problem(cfg)), previous=good)
    assert sol.status == -1 and "static" in sol.message
    # Margins are read against the problem's own bounds: foot 0 carries m‖g‖/4 < 500 N.
    assert sol.min_normal_margin == pytest.approx(MASS * G / 4 - 500.0)


def test_non_finite_inputs_fall_back_without_calling_solver() -> None:
    cfg = GrfConfig()
    z = np.zeros(3)
    pr = build_grf_qp(contacts_at(FEET), z, MASS, I_G, np.array([np.nan, 0.0, 0.0]), z, cfg)
    sol = solve_grf(pr)
    assert sol.status == STATUS_INVALID_INPUT and sol.fallback_used
    check_constraints(pr, sol.forces)
    inf_feet = FEET * np.array([1.0, np.inf, 1.0])
    pr = build_grf_qp(contacts_at(inf_feet), z, MASS, I_G, z, z, cfg)
    assert solve_grf(pr).status == STATUS_INVALID_INPUT


def test_solver_exception_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    def boom(*args: object, **kwargs: object) -> None:
        raise RuntimeError("solver crashed")

    monkeypatch.setattr(grf.daqp, "solve", boom)
    pr = standing_problem(GrfConfig())
    sol = solve_grf(pr)
    assert sol.status == STATUS_EXCEPTION and sol.fallback_used
    check_constraints(pr, sol.forces)


def test_iteration_limit_failure_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    x = np.full(12, np.nan)
    monkeypatch.setattr(grf.daqp, "solve", lambda *a, **k: (x, np.nan, -4, {"lam": x}))
    sol = solve_grf(standing_problem(GrfConfig()))
    assert sol.status == -4 and sol.fallback_used and "iteration limit" in sol.message


# ---------------------------------------------------------------------------- config


@pytest.mark.parametrize("mu", [0.0, -0.1, 2.5, float("nan"), float("inf")])
def test_bad_mu_names_field_and_range(mu: float) -> None:
    with pytest.raises(ConfigError) as exc:
        GrfConfig(mu=mu)
    msg = str(exc.value)
    assert "mu=" in msg and "0 < mu ≤ 2" in msg


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"f_min": -1.0}, "f_min=-1.0"),
        ({"f_min": 50.0, "f_max": 50.0}, "f_max=50.0"),
        ({"f_max": float("inf")}, "f_max=inf"),
        ({"alpha": 0.0}, "alpha=0.0"),
        ({"wrench_weights": (1.0,) * 5}, "wrench_weights"),
        ({"wrench_weights": (1.0, 1.0, 1.0, 1.0, 1.0, -1.0)}, "wrench_weights[5]"),
        ({"force_weights": (1.0, 0.0, 1.0)}, "force_weights[1]"),
    ],
)
def test_config_validation(kwargs: dict[str, object], needle: str) -> None:
    with pytest.raises(ConfigError) as exc:
        GrfConfig(**kwargs)  # type: ignore[arg-type]
    assert needle in str(exc.value)


def test_config_defaults_and_hashable() -> None:
    cfg = GrfConfig()
    assert (cfg.mu, cfg.f_min, cfg.f_max, cfg.alpha) == (0.6, 10.0, 1000.0, 1e-4)
    np.testing.assert_array_equal(np.diag(cfg.S), [1, 1, 1, 10, 10, 10])
    np.testing.assert_array_equal(cfg.W(2), np.eye(6))
    assert hash(cfg) == hash(GrfConfig(wrench_weights=np.array([1, 1, 1, 10, 10, 10])))  # type: ignore[arg-type]
    assert isinstance(ConfigError("x"), ValueError)
