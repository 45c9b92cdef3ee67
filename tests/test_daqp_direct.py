"""DAQP's C solver called from compiled code (control/daqp_direct.py) against ``daqp.solve``.

The direct call hands ``daqp_quadprog`` the structs ``daqp.solve`` builds, so it must return
the same bits: on random QPs (general rows, simple bounds, one-sided rows, infeasible ones) the
solution, the duals, the cost and the exit flag are equal, and the GRF workspace gives the
same solutions with either call. The structs' layouts are DAQP 0.11's headers (types.h,
api.h), written out here field by field; another DAQP version takes ``daqp.solve``.
"""

from __future__ import annotations

import ctypes

import daqp
import numpy as np
import pytest

from quadarm.control import daqp_direct as D
from quadarm.control.grf import GrfConfig
from quadarm.control.grf_fast import GrfWorkspace

pytestmark = pytest.mark.skipif(D.QUADPROG is None, reason="no supported direct DAQP call")


def _offsets(struct: type[ctypes.Structure]) -> dict[str, int]:
    return {name: getattr(struct, name).offset for name, _ in struct._fields_}


def test_struct_layouts_are_daqps() -> None:
    """Byte offsets as a C compiler lays out DAQP 0.11's structs on an LP64 machine."""
    assert _offsets(D.Problem) == {
        "n": 0, "m": 4, "ms": 8, "H": 16, "f": 24, "A": 32, "bupper": 40, "blower": 48,
        "sense": 56, "break_points": 64, "nh": 72, "problem_type": 76,
    }  # fmt: skip
    assert ctypes.sizeof(D.Problem) == 80
    doubles = ["primal_tol", "dual_tol", "zero_tol", "pivot_tol", "progress_tol"]
    expected = {name: 8 * i for i, name in enumerate(doubles)}
    expected |= {"cycle_tol": 40, "iter_limit": 44, "fval_bound": 48}
    rest = ["eps_prox", "eta_prox", "rho_soft", "rel_subopt", "abs_subopt", "sing_tol",
            "refactor_tol", "time_limit", "w_soft"]  # fmt: skip
    expected |= {name: 56 + 8 * i for i, name in enumerate(rest)}
    expected |= {"eq_reduction": 128, "presolve": 132}
    assert _offsets(D.Settings) == expected
    assert ctypes.sizeof(D.Settings) == 136
    assert _offsets(D.Result) == {
        "x": 0, "lam": 8, "fval": 16, "soft_slack": 24, "exitflag": 32, "iter": 36,
        "nodes": 40, "solve_time": 48, "setup_time": 56,
    }  # fmt: skip


def test_default_settings_are_daqp_solves() -> None:
    """DAQP's own defaults, the constants ``daqp.solve``'s keyword defaults are (constants.h)."""
    s = D.DEFAULT_SETTINGS
    assert s is not None
    got = {name: getattr(s, name) for name, _ in D.Settings._fields_}
    assert got == {
        "primal_tol": 1e-6, "dual_tol": 1e-12, "zero_tol": 1e-11, "pivot_tol": 1e-8,
        "progress_tol": 1e-14, "cycle_tol": 10, "iter_limit": 10000, "fval_bound": 1e30,
        "eps_prox": -1e-6, "eta_prox": -1.0, "rho_soft": 1e-6, "rel_subopt": 0.0,
        "abs_subopt": 0.0, "sing_tol": 3.7e-11, "refactor_tol": 1e-9, "time_limit": 0.0,
        "w_soft": 0.0, "eq_reduction": 0, "presolve": 1,
    }  # fmt: skip


def _qp(rng: np.random.Generator, n: int, p_general: int, p_bounds: int, infeasible: bool):
    M = rng.normal(size=(n, n))
    H = M @ M.T + 0.1 * np.eye(n)
    f = rng.normal(size=n)
    A = rng.normal(size=(p_general, n))
    p = p_bounds + p_general
    upper = rng.uniform(0.05, 2.0, p)
    lower = -rng.uniform(0.05, 2.0, p)
    lower[rng.random(p) < 0.3] = -1e30  # one-sided rows, as eq. (6)'s
    if infeasible:
        upper[-1], lower[-1] = -1.0, 1.0  # lower > upper: no x
    return H, f, A, upper, lower


@pytest.mark.parametrize("p_bounds", [0, 4], ids=["rows", "bounds+rows"])
def test_random_qps_give_daqp_solves_bits(p_bounds: int) -> None:
    rng = np.random.default_rng(11)
    flags = set()
    for trial in range(300):
        n = int(rng.integers(3, 16))
        H, f, A, upper, lower = _qp(rng, n, int(rng.integers(1, 40)), min(p_bounds, n),
                                    infeasible=trial % 25 == 0)  # fmt: skip
        x0, f0, e0, info = daqp.solve(H, f, A, upper, lower)
        call = D.DaqpCall(H, f, A, upper, lower)
        for _ in range(2):  # a second call on the same structs: the same again
            x, fval, flag, lam = call.solve()
            assert flag == e0
            if e0 in (1, 2):
                np.testing.assert_array_equal(x, x0)
                np.testing.assert_array_equal(lam, info["lam"])
                assert fval == f0
        flags.add(e0)
    assert 1 in flags and any(e < 0 for e in flags)  # solved and infeasible ones were met


def test_bad_arrays_are_refused() -> None:
    H, f, A, upper, lower = _qp(np.random.default_rng(0), 4, 6, 0, infeasible=False)
    with pytest.raises(ValueError, match="C-contiguous float64"):
        D.DaqpCall(np.asfortranarray(np.ones((4, 3)))[:, :2], f, A, upper, lower)
    with pytest.raises(ValueError, match="shapes"):
        D.DaqpCall(H, f, A[:, :3].copy(), upper, lower)


def test_an_unsupported_version_takes_daqp_solve(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(D.metadata, "version", lambda name: "0.10.0")
    assert D._find_quadprog() == (None, None)


@pytest.mark.parametrize("torque", [True, False], ids=["torque-rows", "eq6-only"])
def test_grf_workspace_gives_the_same_solutions_on_either_call(torque: bool) -> None:
    """The GRF QP of random stances, feasible and not (torque limits no force meets: the
    fallback), solved by the compiled call and by ``daqp.solve``: every field equal."""
    from test_grf_fast import LEG_V, LEGS, _inputs, _same_solution

    rng = np.random.default_rng(5)
    cfg = GrfConfig(mu=0.6, f_min=10.0, f_max=1000.0)
    for trial in range(80):
        effort = np.full((4, 3), 1e-3 if trial % 20 == 0 else 150.0)
        ws = GrfWorkspace(cfg, LEGS, LEG_V, 0.9 * effort if torque else None)
        stance = rng.random(4) < 0.75
        stance[: 2 - min(2, int(stance.sum()))] = True
        x = _inputs(rng)
        buf = ws.build(stance, **x)
        assert buf.daqp_call is not None
        ws.direct_daqp = True
        a = ws.solve(buf)
        ws.direct_daqp = False
        b = ws.solve(buf)
        _same_solution(a, b)
        assert a.duals is not buf.daqp_call.lam  # a copy: the next solve cannot change it
