"""The in-place GRF path (control/grf_fast.py) against the reference (build_grf_qp, solve_grf).

The reference is the definition: on random problems (stance subsets, torque-limit rows on and
off, active friction and torque rows) and on the problems of a recorded walk, the fast path's
problem data are the same bits and its solution the same forces (1e-9 N asked, equality found),
with every diagnostic equal; eqs. (3)–(4) computed in the same compiled call
(``GrfWorkspace.build_pd``) give desired_accelerations' bits; its fallbacks are the
reference's; a closed loop on the fast path moves the robot exactly as one on the reference
path. The compiled products are ``np.dot`` calls on SciPy's BLAS where NumPy calls its own:
checked to 1e-13 (relative) on random shapes, equal to the bit on the machines measured.
"""

from __future__ import annotations

import numpy as np
import pytest

from grf_checks import check_kkt, solve_quadprog
from quadarm.control.centroidal import CentroidalGains, desired_accelerations
from quadarm.control.contacts import flat_ground_contacts
from quadarm.control.grf import GrfConfig, GrfSolution, build_grf_qp, solve_grf
from quadarm.control.grf_constraints import LegTorqueLimits
from quadarm.control.grf_fast import GrfWorkspace
from quadarm.control.platform_kernel import grf_leg_torques
from quadarm.errors import ConfigError
from quadarm.interfaces import Reference

LEGS = ("LF", "RF", "LH", "RH")
NV = 18
# feet relative to the CoM of a standing HyQ-sized robot [m], W
FEET = np.array(
    [[0.37, 0.25, -0.55], [0.37, -0.25, -0.55], [-0.37, 0.25, -0.55], [-0.37, -0.25, -0.55]]
)
LEG_V = np.arange(6, 18)  # the legs' columns of the stacked foot Jacobian


def _inputs(rng: np.random.Generator) -> dict:
    com = rng.uniform(-0.5, 0.5, 3)
    feet = com + FEET + rng.uniform(-0.1, 0.1, (4, 3))
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return {
        "feet_W": feet,
        "com_W": com,
        "mass": float(rng.uniform(60.0, 150.0)),
        "I_G_W": Q @ np.diag(rng.uniform(2.0, 15.0, 3)) @ Q.T,
        "xdd_com_des": rng.normal(0.0, 3.0, 3),
        "wd_base_des": rng.normal(0.0, 10.0, 3),
        "Jc": rng.normal(0.0, 0.4, (12, NV)),
        "g_legs": rng.normal(0.0, 20.0, 12),
    }


def _reference(
    cfg: GrfConfig, tau_max: np.ndarray | None, stance: np.ndarray, x: dict, leg_v=LEG_V
):  # type: ignore[no-untyped-def]
    """The platform controller's reference path on the same inputs."""
    legs = np.flatnonzero(stance)
    n = legs.size
    J_legs, blocks = None, ()
    if tau_max is not None:
        J = x["Jc"].reshape(4, 3, -1)[legs][:, :, leg_v].reshape(n, 3, 4, 3)
        J_legs = J[np.arange(n), :, legs, :]
        blocks = (LegTorqueLimits(x["g_legs"].reshape(4, 3)[legs], tau_max[legs]),)
    names = tuple(LEGS[i] for i in legs)
    feet = flat_ground_contacts(names, x["feet_W"][legs], cfg, J_legs)
    return build_grf_qp(
        feet, x["com_W"], x["mass"], x["I_G_W"], x["xdd_com_des"], x["wd_base_des"], cfg,
        blocks=blocks,
    )  # fmt: skip


def _same_solution(a: GrfSolution, b: GrfSolution) -> None:
    np.testing.assert_allclose(a.forces, b.forces, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(a.forces, b.forces)  # in fact the same bits
    assert a.margins == b.margins  # cone_margin_N among them
    assert (a.status, a.ok, a.fallback_used, a.message) == (
        b.status, b.ok, b.fallback_used, b.message,
    )  # fmt: skip
    # ‖A f − b‖₂ (not logged) sums its 6 squares in order, BLAS's ddot in its own: an ulp
    assert a.residual == pytest.approx(b.residual, rel=1e-14, abs=1e-12)
    np.testing.assert_array_equal(a.wrench_error, b.wrench_error)
    np.testing.assert_array_equal(a.duals, b.duals)
    assert a.min_cone_margin == b.min_cone_margin


@pytest.mark.parametrize("torque", [True, False], ids=["torque-rows", "eq6-only"])
def test_random_problems_equal_the_reference(torque: bool) -> None:
    rng = np.random.default_rng(7)
    cfg = GrfConfig(mu=0.6, f_min=10.0, f_max=1000.0)
    # tight limits on some draws so that torque rows are active
    effort = np.full((4, 3), 150.0)
    ws = GrfWorkspace(cfg, LEGS, LEG_V, 0.9 * effort if torque else None)
    active_torque = 0
    for trial in range(120):
        stance = rng.random(4) < 0.75
        if stance.sum() < 2:
            stance[:2] = True
        x = _inputs(rng)
        tau_max = 0.9 * effort if torque else None
        ref = _reference(cfg, tau_max, stance, x)
        buf = ws.build(stance, **x)
        for name in ("A", "b", "H", "g", "C", "lower", "upper"):
            np.testing.assert_array_equal(getattr(buf, name), getattr(ref, name), err_msg=name)
        sol_ref = solve_grf(ref)
        sol = ws.solve(buf)
        _same_solution(sol, sol_ref)
        check_kkt(ws.problem(), sol)  # the fast path's own solution is optimal
        if sol.ok and trial % 10 == 0:  # and quadprog, a second solver, finds it
            np.testing.assert_allclose(
                sol.forces.ravel(), solve_quadprog(ref), rtol=0, atol=1e-6
            )  # fmt: skip
        active_torque += torque and sol.margins.get("leg_torque_limits", 1.0) < 1e-7
    assert not torque or active_torque > 0  # the torque rows were exercised


def test_fallbacks_equal_the_reference() -> None:
    """Non-finite data and an infeasible QP (torque limits no force meets): the reference's
    fallback, with and without a usable previous solution."""
    rng = np.random.default_rng(3)
    cfg = GrfConfig()
    tau_max = np.full((4, 3), 1e-3)  # with g_legs ≠ 0 no force keeps |τ| this small
    ws = GrfWorkspace(cfg, LEGS, LEG_V, tau_max)
    stance = np.ones(4, dtype=bool)
    x = _inputs(rng)
    ref = _reference(cfg, tau_max, stance, x)
    sol_ref = solve_grf(ref)
    sol = ws.solve(ws.build(stance, **x))
    assert sol.fallback_used and sol_ref.fallback_used
    _same_solution(sol, sol_ref)
    x["com_W"] = np.array([np.nan, 0.0, 0.0])
    ref = _reference(cfg, tau_max, stance, x)
    for previous in (None, sol_ref):
        a = ws.solve(ws.build(stance, **x), previous)
        b = solve_grf(ref, previous)
        assert a.status == b.status and a.message == b.message and a.fallback_used
        np.testing.assert_array_equal(a.forces, b.forces)


def test_no_stance_foot_is_refused() -> None:
    ws = GrfWorkspace(GrfConfig(), LEGS, LEG_V, None)
    x = _inputs(np.random.default_rng(0))
    with pytest.raises(ConfigError, match="at least one contact"):
        ws.build(np.zeros(4, dtype=bool), **x)


def test_recorded_walk_problems_equal_the_reference() -> None:
    """Every GRF problem of a short walk (oracle world; crawl started, feet lifting): the
    fast path as the controller ran it, the reference rebuilt from the same inputs."""
    from quadarm.bench import walk_scenario

    sc = walk_scenario("hyq-hyarm", "oracle")
    platform = sc.controller.platform
    platform.fused_tick = False  # build_pd and solve called one by one (the fused tick's
    ws = platform.grf  # bits are the same: tests/test_platform_tick.py)
    seen: list[tuple] = []
    build, solve = ws.build_pd, ws.solve

    def record_build(stance, gains, ref, *args):  # type: ignore[no-untyped-def]
        seen.append((stance.copy(), gains, ref, *(np.array(a, copy=True) for a in args)))
        return build(stance, gains, ref, *args)

    def record_solve(buf, previous=None):  # type: ignore[no-untyped-def]
        sol = solve(buf, previous)
        seen[-1] = (*seen[-1], sol)
        return sol

    ws.build_pd, ws.solve = record_build, record_solve  # type: ignore[method-assign]
    plant, ctrl = sc.plant, sc.controller
    ctrl.reset(plant.measure())
    swing_ticks = 0
    while swing_ticks < 150 and len(seen) < 6000:  # into the first swings
        meas = plant.measure()
        ref = sc.reference(plant.time, meas)
        plant.apply(ctrl.compute(meas, ref).tau)
        plant.step()
        swing_ticks += int(not ref.stance.all())
    cfg = platform.config
    tau_max = cfg.torque_limit_ratio * platform.effort_legs
    swing = 0
    for stance, gains, r, feet, com, vel, R, w, mass, I_G, Jc, g_legs, sol in seen[sc.start :: 2]:
        xdd, wd = desired_accelerations(
            gains, r.com_W, com, r.com_vel_W, vel, r.R_base_W, R, r.w_base_W, w
        )
        x = {
            "feet_W": feet, "com_W": com, "mass": float(mass), "I_G_W": I_G, "xdd_com_des": xdd,
            "wd_base_des": wd, "Jc": Jc, "g_legs": g_legs,
        }  # fmt: skip
        ref = _reference(cfg.grf, tau_max, stance, x, platform.leg_v)
        _same_solution(sol, solve_grf(ref))
        swing += int(not stance.all())
    assert swing >= 70  # three-foot stances were among them


def test_closed_loop_on_either_path_is_the_same() -> None:
    """Walking (oracle world) with the fast path and with the reference path: same states."""
    from quadarm.bench import walk_scenario

    runs = []
    for fast in (True, False):
        sc = walk_scenario("hyq-hyarm", "oracle")
        sc.controller.platform.fast_grf = fast
        plant, ctrl = sc.plant, sc.controller
        ctrl.reset(plant.measure())
        for _ in range(sc.start + 300):
            meas = plant.measure()
            plant.apply(ctrl.compute(meas, sc.reference(plant.time, meas)).tau)
            plant.step()
        runs.append(plant.data.qpos.copy())
    np.testing.assert_array_equal(runs[0], runs[1])


def _pd_reference(rng: np.random.Generator) -> tuple[Reference, dict]:
    """A random reference and model state for eqs. (3)–(4)."""
    Qd, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    ref = Reference(
        com_W=rng.normal(0.0, 0.3, 3), com_vel_W=rng.normal(0.0, 0.2, 3), R_base_W=Qd * np.sign(
            np.linalg.det(Qd)), w_base_W=rng.normal(0.0, 0.5, 3), arm_q=np.zeros(6),
        arm_qd=np.zeros(6), arm_qdd=np.zeros(6),
    )  # fmt: skip
    state = {
        "com_vel_W": rng.normal(0.0, 0.2, 3),
        "R": Q * np.sign(np.linalg.det(Q)),
        "w_W": rng.normal(0.0, 0.5, 3),
    }
    return ref, state


def test_build_with_the_pd_law_equals_the_reference() -> None:
    """build_pd (eqs. 3–6 in one compiled call) against desired_accelerations + build_grf_qp:
    the accelerations and every problem matrix to the bit, the solution the reference's."""
    rng = np.random.default_rng(11)
    cfg = GrfConfig(mu=0.6, f_min=10.0, f_max=1000.0)
    effort = np.full((4, 3), 150.0)
    ws = GrfWorkspace(cfg, LEGS, LEG_V, 0.9 * effort)
    gains = CentroidalGains(kp_com=(90.0, 110.0, 100.0), kd_com=19.0, kp_base=80.0, kd_base=21.0)
    for _ in range(60):
        stance = rng.random(4) < 0.75
        stance[rng.integers(4)] = True
        x = _inputs(rng)
        ref, st = _pd_reference(rng)
        xdd, wd = desired_accelerations(
            gains, ref.com_W, x["com_W"], ref.com_vel_W, st["com_vel_W"], ref.R_base_W, st["R"],
            ref.w_base_W, st["w_W"],
        )  # fmt: skip
        buf = ws.build_pd(
            stance, gains, ref, x["feet_W"], x["com_W"], st["com_vel_W"], st["R"], st["w_W"],
            x["mass"], x["I_G_W"], x["Jc"], x["g_legs"],
        )  # fmt: skip
        np.testing.assert_array_equal(ws.acc, np.concatenate([xdd, wd]))
        x.update(xdd_com_des=xdd, wd_base_des=wd)
        problem = _reference(cfg, 0.9 * effort, stance, x)
        for name in ("A", "b", "H", "g", "C", "lower", "upper"):
            np.testing.assert_array_equal(getattr(buf, name), getattr(problem, name), err_msg=name)
        _same_solution(ws.solve(buf), solve_grf(problem))


def test_build_with_a_reference_of_other_shapes_takes_numpys_law() -> None:
    """A reference whose vectors are not (3,) (here a custom planner's 6-vector): the compiled
    law refuses it and NumPy's desired_accelerations decides (here it raises, as on the
    reference path)."""
    rng = np.random.default_rng(5)
    ws = GrfWorkspace(GrfConfig(), LEGS, LEG_V, None)
    gains = CentroidalGains()
    x = _inputs(rng)
    ref, st = _pd_reference(rng)
    ref.com_vel_W = np.zeros(6)  # wrong length
    stance = np.ones(4, dtype=bool)
    with pytest.raises(ValueError):
        desired_accelerations(
            gains, ref.com_W, x["com_W"], ref.com_vel_W, st["com_vel_W"], ref.R_base_W, st["R"],
            ref.w_base_W, st["w_W"],
        )  # fmt: skip
    with pytest.raises(ValueError):
        ws.build_pd(
            stance, gains, ref, x["feet_W"], x["com_W"], st["com_vel_W"], st["R"], st["w_W"],
            x["mass"], x["I_G_W"],
        )  # fmt: skip


def test_compiled_products_match_numpys() -> None:
    """The products the compiled calls make with np.dot (SciPy's BLAS) against NumPy's matmul
    (its own BLAS), on the shapes of the tick: to 1e-13 relative (equal here; another pair of
    BLAS builds may pick other kernels), and the leg torques of eq. (7)."""
    import numba as nb

    @nb.njit(cache=False)
    def products(A, SA, b, C, x, Jc, f, Rd, R):  # type: ignore[no-untyped-def]
        return np.dot(A.T, SA), np.dot(SA.T, b), np.dot(C, x), np.dot(Jc.T, f), np.dot(Rd, R.T)

    rng = np.random.default_rng(2)
    for _ in range(200):
        k = 3 * int(rng.integers(1, 5))
        A, SA = rng.normal(size=(6, k)), rng.normal(size=(6, k))
        b, C, x = rng.normal(size=6), rng.normal(size=(32, k)), rng.normal(size=k)
        Jc, f = rng.normal(size=(12, 24)), rng.normal(size=12)
        Rd, R = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        got = products(A, SA, b, C, x, Jc, f, Rd, R)
        want = (A.T @ SA, SA.T @ b, C @ x, Jc.T @ f, Rd @ R.T)
        for g_, w_ in zip(got, want, strict=True):
            np.testing.assert_allclose(g_, w_, rtol=1e-13, atol=1e-13)
    # eq. (7) with the joint PD: the platform's compiled sum against NumPy's expression
    legs = np.array([0, 2, 3])
    fc = rng.normal(0.0, 100.0, (3, 3))
    Jc = rng.normal(size=(12, 24))
    g, tau_pd = rng.normal(size=12), rng.normal(size=12)
    forces, tau = np.zeros((4, 3)), np.empty(12)
    grf_leg_torques(fc, legs, Jc, LEG_V, g, tau_pd, forces, tau)
    want_f = np.zeros((4, 3))
    want_f[legs] = fc
    np.testing.assert_array_equal(forces, want_f)
    np.testing.assert_allclose(
        tau, (-(Jc.T @ want_f.ravel())[LEG_V] + g) + tau_pd, rtol=1e-13, atol=1e-12
    )


def test_buffers_are_views_into_the_packed_arrays() -> None:
    """Every buffer the compiled calls write is a view into the stance set's two packed
    arrays, at the segment the layout names (what the kernel writes, DAQP and the reference's
    copies read)."""
    from quadarm.control import grf_kernel as K

    ws = GrfWorkspace(GrfConfig(), LEGS, LEG_V, np.full((4, 3), 100.0))
    for stance in (np.ones(4, dtype=bool), np.array([True, False, True, True])):
        buf = ws.buffers(stance, NV)
        floats = {
            K.F_ACC: buf.acc, K.F_B: buf.b, K.F_A: buf.A, K.F_SA: buf.SA, K.F_H: buf.H,
            K.F_REG: buf.reg, K.F_G: buf.g, K.F_POS: buf.pos, K.F_C: buf.C, K.F_LO: buf.lower,
            K.F_UP: buf.upper, K.F_R: buf.r, K.F_BMIN: buf.block_min, K.F_ASIGN: buf.a_sign,
            K.F_NTM: buf.neg_tau_max, K.F_TM: buf.tau_max,
        }  # fmt: skip
        for seg, arr in floats.items():
            lo, hi = buf.lay[K.L_FO + seg], buf.lay[K.L_FO + seg + 1]
            assert arr.size == hi - lo and np.shares_memory(arr, buf.fa[lo:hi]), seg
            assert arr.flags.c_contiguous
        ints = {
            K.I_LEGS: buf.legs, K.I_ADST: buf.a_dst, K.I_ASRC: buf.a_src, K.I_JSRC: buf.jac_src,
            K.I_JDST: buf.jac_dst, K.I_BIAS: buf.bias_idx, K.I_BLOCK: buf.row_block,
        }  # fmt: skip
        for seg, arr in ints.items():
            lo, hi = buf.lay[K.L_IO + seg], buf.lay[K.L_IO + seg + 1]
            assert arr.size == hi - lo and (arr.size == 0 or np.shares_memory(arr, buf.ia)), seg
        np.testing.assert_array_equal(buf.legs, np.flatnonzero(stance))
        assert tuple(buf.lay[:4]) == (stance.sum(), 3 * stance.sum(), buf.C.shape[0], buf.n0)
