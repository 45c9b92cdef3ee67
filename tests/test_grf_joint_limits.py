"""The GRF QP's optional joint-torque rows: τ = bias − J_legᵀ f stays within ±tau_max."""

from __future__ import annotations

import numpy as np
import pytest
import quadprog

from quadarm.control.grf import GrfConfig, build_grf_qp, solve_grf

FEET = np.array([[0.37, 0.32, -0.55], [0.37, -0.32, -0.55], [-0.37, 0.32, -0.55]])


def _problem(tau_max: float, seed: int = 0):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    J = rng.normal(scale=0.3, size=(3, 3, 3))
    bias = rng.normal(scale=5.0, size=(3, 3))
    tmax = np.full((3, 3), tau_max)
    cfg = GrfConfig()
    I_G = np.diag([4.0, 19.0, 20.0])
    p = build_grf_qp(FEET, 100.0, I_G, np.zeros(3), np.zeros(3), cfg, joint_limits=(J, bias, tmax))
    return p, J, bias, tmax


def test_torques_within_limits_and_same_as_quadprog() -> None:
    p, J, bias, tmax = _problem(tau_max=60.0)
    sol = solve_grf(p)
    assert sol.ok
    tau = bias - np.einsum("kij,ki->kj", J, sol.forces)
    assert np.all(np.abs(tau) <= tmax + 1e-6)
    # an active torque limit makes the solution differ from the unconstrained one
    free = solve_grf(
        build_grf_qp(FEET, 100.0, np.diag([4.0, 19.0, 20.0]), np.zeros(3), np.zeros(3), GrfConfig())
    )
    tau_free = bias - np.einsum("kij,ki->kj", J, free.forces)
    assert np.abs(tau_free).max() > 60.0
    # second solver: quadprog on the same problem (two-sided rows as two one-sided ones)
    finite_up = np.isfinite(p.upper)
    finite_lo = np.isfinite(p.lower)
    C = np.vstack([-p.C[finite_up], p.C[finite_lo]])
    d = np.concatenate([-p.upper[finite_up], p.lower[finite_lo]])
    x = quadprog.solve_qp(p.H, -p.g, C.T, d)[0]
    assert np.allclose(sol.forces.ravel(), x, atol=1e-6)


def test_loose_limits_change_nothing() -> None:
    p, *_ = _problem(tau_max=1e6)
    free = build_grf_qp(
        FEET, 100.0, np.diag([4.0, 19.0, 20.0]), np.zeros(3), np.zeros(3), GrfConfig()
    )
    assert np.allclose(solve_grf(p).forces, solve_grf(free).forces, atol=1e-8)


def test_wrong_shapes_are_refused() -> None:
    from quadarm.errors import ConfigError

    with pytest.raises(ConfigError, match="joint_limits"):
        build_grf_qp(
            FEET,
            100.0,
            np.eye(3),
            np.zeros(3),
            np.zeros(3),
            GrfConfig(),
            joint_limits=(np.zeros((2, 3, 3)), np.zeros((3, 3)), np.ones((3, 3))),
        )
