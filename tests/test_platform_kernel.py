"""The platform controller's compiled joint-PD pieces (control/platform_kernel.py) against the
NumPy lines they replaced (control/platform.py's reference expressions, written out here).

Each is checked to 1e-13 (relative) on random inputs: the products are ``np.dot`` on SciPy's
BLAS where NumPy calls its own, and the swing inertia's sums follow ``np.einsum``'s order; on
the machine measured every value was the same bits (eight short runs of every experiment kind
gave identical logs and metrics before and after).
"""

from __future__ import annotations

import numpy as np
import pytest

from quadarm.control.leg_ik_kernel import rates
from quadarm.control.platform_kernel import swing_feedforward, swing_rates, trunk_frame_targets

TOL = {"rtol": 1e-13, "atol": 1e-13}


def _rotation(rng: np.random.Generator) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q * np.sign(np.linalg.det(Q))


@pytest.mark.parametrize("measured", [True, False])
@pytest.mark.parametrize("fixed", [False, True])
def test_trunk_frame_targets_equal_numpys(measured: bool, fixed: bool) -> None:
    rng = np.random.default_rng(1)
    for _ in range(300):
        R, R_des = _rotation(rng), _rotation(rng)
        com, base, ref_com = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        feet = rng.normal(size=(4, 3))
        stance = rng.random(4) < 0.7
        held = rng.normal(size=3)
        # platform.py's reference lines
        com_B = held if fixed else R.T @ (com - base)
        p_base_des = ref_com - R_des @ com_B
        want = (feet - p_base_des) @ R_des
        swing = ~stance
        if measured and swing.any():
            want[swing] = (feet[swing] - base) @ R
        got, cb = np.empty((4, 3)), held.copy() if fixed else np.empty(3)
        trunk_frame_targets(R, com, base, cb, fixed, ref_com, R_des, feet, stance, measured, got)
        np.testing.assert_allclose(got, want, **TOL)
        np.testing.assert_allclose(cb, com_B, **TOL)
        if fixed:
            np.testing.assert_array_equal(cb, held)  # a held offset is read, not written


def test_swing_rates_and_feedforward_equal_numpys() -> None:
    rng = np.random.default_rng(2)
    damping = 1e-6
    for _ in range(300):
        J = rng.normal(size=(4, 3, 3))
        R_des = _rotation(rng)
        vel, acc = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
        M = rng.normal(size=(4, 3, 3))
        stance = rng.random(4) < 0.7
        tau = rng.normal(size=12)
        # LegIK.joint_rates on the compiled chain, then platform.py's reference lines
        qd = np.empty((4, 3))
        rates(J, np.ascontiguousarray(vel @ R_des), damping, qd)
        qdd = np.empty((4, 3))
        rates(J, np.ascontiguousarray(acc @ R_des), damping, qdd)
        qdd[stance] = 0.0
        want = tau + np.einsum("kij,kj->ki", M, qdd).ravel()
        got_qd = np.empty(12)
        swing_rates(J, vel, R_des, damping, got_qd)
        np.testing.assert_allclose(got_qd, qd.ravel(), **TOL)
        got = tau.copy()
        swing_feedforward(J, acc, R_des, damping, M, stance, got)
        np.testing.assert_allclose(got, want, **TOL)


def test_a_reference_of_other_shapes_is_an_error() -> None:
    """A desired CoM of another length: Numba's broadcasting refuses it (no garbage)."""
    rng = np.random.default_rng(3)
    out = np.empty((4, 3))
    with pytest.raises(ValueError):
        trunk_frame_targets(
            _rotation(rng), np.zeros(3), np.zeros(3), np.empty(3), False, np.zeros(6),
            _rotation(rng), np.zeros((4, 3)), np.ones(4, dtype=bool), False, out,
        )  # fmt: skip


@pytest.mark.parametrize("world", ["realistic", "oracle"])
def test_fused_joint_pd_equals_call_by_call(world: str) -> None:
    """PlatformController._joint_pd as one compiled call (platform_kernel.joint_pd) against the
    same controller's call-by-call path, to the bit, on a walk's ticks (stance, swing, the
    swing rates and feed-forward, the IK's guess carried from tick to tick)."""
    from quadarm.bench import walk_scenario

    sc = walk_scenario("hyq-hyarm", world)
    pc = sc.controller.platform
    assert pc.ik.chain is not None and pc.fused_joint_pd
    pc.fused_tick = False  # the call-by-call path, where _joint_pd is a call of its own
    captured = []
    original = pc._joint_pd

    def both(*args):  # type: ignore[no-untyped-def]
        q_guess = pc._q_des.copy()
        com_B0 = None if pc._com_B0 is None else pc._com_B0.copy()
        pc.fused_joint_pd = False
        ref_out = original(*args)
        ref_state = (pc._q_des.copy(), pc._com_B.copy(), pc.ik._J.copy())
        pc._q_des, pc._com_B0 = q_guess, com_B0
        pc.fused_joint_pd = True
        out = original(*args)
        state = (pc._q_des.copy(), pc._com_B.copy(), pc.ik._J.copy())
        captured.append((out, ref_out, state, ref_state, bool(args[2].all())))
        return out

    pc._joint_pd = both
    from quadarm.bench import run_scenario

    run_scenario(sc, 300, 100)  # the crawl's wait, then 100 + 3 × 300 ticks
    for out, ref_out, state, ref_state, _ in captured:
        for a, b in zip((*out, *state), (*ref_out, *ref_state), strict=True):
            np.testing.assert_array_equal(a, b)
    swing_ticks = sum(not all_stance for *_, all_stance in captured)
    assert 250 < swing_ticks < len(captured) - 250  # both kinds of tick were compared
