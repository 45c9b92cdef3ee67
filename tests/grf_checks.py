"""Checks shared by the GRF QP tests: constraints from scratch, KKT conditions, quadprog."""

from __future__ import annotations

import math

import numpy as np
import quadprog

from quadarm.control.grf import GrfProblem, GrfSolution

ACTIVE_TOL = 1e-7  # |Cx − bound| below which a row counts as active [N]


def check_constraints(problem: GrfProblem, forces: np.ndarray, tol: float = 1e-6) -> None:
    """Friction pyramid and normal-force bounds, recomputed from scratch (not from C): the
    pyramid of half-width μ/√2, so every force is also inside the Coulomb cone of μ."""
    ct = problem.contacts
    fn = np.einsum("ij,ij->i", forces, problem.normals_W)
    ft = np.abs(np.einsum("ikj,ij->ik", problem.tangents_W, forces))
    assert np.all(ft <= ct.mu[:, None] / math.sqrt(2.0) * fn[:, None] + tol), (ft, fn)
    assert np.all(np.linalg.norm(ft, axis=1) <= ct.mu * fn + tol), (ft, fn)
    assert np.all(fn >= ct.f_min - tol) and np.all(fn <= ct.f_max + tol), fn


def solve_quadprog(problem: GrfProblem) -> np.ndarray:
    """Reference solution: two-sided rows → one-sided ``Cᵀx ≥ b`` rows for quadprog."""
    rows, rhs = [], []
    for j in range(problem.C.shape[0]):
        if math.isfinite(problem.lower[j]):
            rows.append(problem.C[j])
            rhs.append(problem.lower[j])
        if math.isfinite(problem.upper[j]):
            rows.append(-problem.C[j])
            rhs.append(-problem.upper[j])
    x, *_ = quadprog.solve_qp(problem.H, -problem.g, np.array(rows).T, np.array(rhs), 0)
    return np.asarray(x)


def check_kkt(problem: GrfProblem, sol: GrfSolution) -> None:
    """Stationarity, primal/dual feasibility and complementarity, twice: with DAQP's duals and
    with multipliers recomputed here from the active set by least squares."""
    H, g, C, lo, up = problem.H, problem.g, problem.C, problem.lower, problem.upper
    x = sol.forces.reshape(-1)
    r = C @ x
    scale = 1.0 + np.linalg.norm(g) + np.linalg.norm(H @ x)
    # Primal feasibility.
    assert np.all(r >= lo - 1e-6) and np.all(r <= up + 1e-6)
    at_lo = np.abs(r - lo) < ACTIVE_TOL
    at_up = np.abs(r - up) < ACTIVE_TOL
    grad = H @ x + g

    # (a) DAQP's multipliers: Hx + g + Cᵀλ = 0, λ > 0 only on active upper, λ < 0 only on
    # active lower bounds (complementarity).
    lam = sol.duals
    assert np.linalg.norm(grad + C.T @ lam) <= 1e-8 * scale
    lam_tol = 1e-8 * scale
    assert np.all((lam <= lam_tol) | at_up), (lam, r, up)
    assert np.all((lam >= -lam_tol) | at_lo), (lam, r, lo)
    comp = np.where(lam > 0, lam * np.where(np.isfinite(up), up - r, 0.0), 0.0)
    comp += np.where(lam < 0, -lam * np.where(np.isfinite(lo), r - lo, 0.0), 0.0)
    assert np.all(np.abs(comp) <= 1e-6 * scale)

    # (b) Our own multipliers on the active set: Cₐᵀ λₐ = −(Hx + g), signs consistent.
    active = at_lo | at_up
    if not active.any():
        assert np.linalg.norm(grad) <= 1e-8 * scale
        return
    lam_a, *_ = np.linalg.lstsq(C[active].T, -grad, rcond=None)
    assert np.linalg.norm(C[active].T @ lam_a + grad) <= 1e-7 * scale
    only_lo = at_lo[active] & ~at_up[active]
    only_up = at_up[active] & ~at_lo[active]
    assert np.all(lam_a[only_lo] <= 1e-6 * scale)
    assert np.all(lam_a[only_up] >= -1e-6 * scale)
