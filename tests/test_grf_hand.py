"""The hand as a fifth contact of the GRF QP: KKT and quadprog as for the feet, the blocks'
rows recomputed from scratch, vertical force balance, the hand's Jacobian against finite
differences on the manifold, and the support margin with the hand against a closed form."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from grf_checks import check_constraints, check_kkt, solve_quadprog
from quadarm.control.contacts import Contact, append_contact, flat_ground_contacts, stack_contacts
from quadarm.control.grf import GrfConfig, build_grf_qp, solve_grf
from quadarm.control.grf_constraints import ArmTorqueLimits, LegTorqueLimits
from quadarm.control.hand_contact import HandContactConfig, hand_jacobian
from quadarm.errors import ConfigError
from quadarm.planning.support import stability_margin, support_margin

MASS = 100.0
G = 9.81
I_G = np.diag([4.0, 12.0, 13.0])
COM = np.array([0.1, -0.05, 0.6])
FEET_W = COM + np.array(
    [[0.37, 0.32, -0.58], [0.37, -0.32, -0.58], [-0.37, 0.32, -0.58], [-0.37, -0.32, -0.58]]
)
HAND_W = np.array([0.85, -0.15, 0.0])
LEGS = ("LF", "RF", "LH", "RH")
Z = np.zeros(3)


def hand_problem(
    seed: int,
    stance: tuple[int, ...] = (0, 1, 2, 3),
    hand: dict[str, float] | None = None,
    xdd: np.ndarray = Z,
    wd: np.ndarray = Z,
    arm_limit: float = 100.0,
):  # type: ignore[no-untyped-def]
    """Stance feet + hand, leg torque rows on the feet, arm torque rows (6 joints) on the hand."""
    rng = np.random.default_rng(seed)
    n = len(stance)
    J_legs = rng.normal(scale=0.3, size=(n, 3, 3))
    bias_legs = rng.normal(scale=5.0, size=(n, 3))
    J_hand = rng.normal(scale=0.4, size=(1, 3, 6))
    bias_arm = rng.normal(scale=10.0, size=(1, 6))
    cfg = GrfConfig()
    feet = flat_ground_contacts(tuple(LEGS[i] for i in stance), FEET_W[list(stance)], cfg)
    limits = {"mu": 0.5, "f_min": 0.0, "f_max": 300.0} if hand is None else hand
    frames = append_contact(feet, Contact("hand", HAND_W, **limits))
    blocks = (
        LegTorqueLimits(bias_legs, np.full((n, 3), 150.0), J_legs, contacts=range(n)),
        ArmTorqueLimits(bias_arm, np.full((1, 6), arm_limit), J_hand, contacts=(n,)),
    )
    problem = build_grf_qp(frames, COM, MASS, I_G, xdd, wd, cfg, blocks=blocks)
    return problem, (J_legs, bias_legs, J_hand, bias_arm)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("stance", [(0, 1, 2, 3), (1, 2, 3), (0, 2, 3)])
def test_hand_qp_kkt_and_quadprog(seed: int, stance: tuple[int, ...]) -> None:
    """With feet and hand (and both torque blocks), DAQP's optimum meets the KKT conditions
    and equals quadprog's to 1e-6 N; every row holds, recomputed from scratch."""
    rng = np.random.default_rng(100 + seed)
    xdd = rng.normal(scale=0.5, size=3)
    wd = rng.normal(scale=0.5, size=3)
    problem, (J_legs, bias_legs, J_hand, bias_arm) = hand_problem(seed, stance, xdd=xdd, wd=wd)
    sol = solve_grf(problem)
    assert sol.ok, sol.message
    check_kkt(problem, sol)
    ref = solve_quadprog(problem).reshape(-1, 3)
    assert np.allclose(sol.forces, ref, atol=1e-6), np.abs(sol.forces - ref).max()
    check_constraints(problem, sol.forces)
    n = len(stance)
    tau_legs = bias_legs - np.einsum("cij,ci->cj", J_legs, sol.forces[:n])
    tau_arm = bias_arm[0] - J_hand[0].T @ sol.forces[n]
    assert np.all(np.abs(tau_legs) <= 150.0 + 1e-6)
    assert np.all(np.abs(tau_arm) <= 100.0 + 1e-6)
    margins = sol.margins
    assert margins["arm_torque_limits"] == pytest.approx(100.0 - np.abs(tau_arm).max(), abs=1e-9)
    assert margins["leg_torque_limits"] == pytest.approx(150.0 - np.abs(tau_legs).max(), abs=1e-9)
    fn = sol.forces[n, 2]
    assert margins["normal_force_bounds"] <= min(fn, 300.0 - fn) + 1e-9


def test_arm_rows_touch_only_the_hand_columns() -> None:
    """The arm block's rows are zero outside the hand's three columns, the leg block's outside
    the feet's; the hand owns eq. (6)'s rows 5c … 5c+4 after the feet."""
    problem, _ = hand_problem(0)
    names = dict(problem.blocks)
    arm = problem.C[names["arm_torque_limits"]]
    legs = problem.C[names["leg_torque_limits"]]
    assert arm.shape == (6, 15) and legs.shape == (12, 15)
    assert np.all(arm[:, :12] == 0.0) and np.any(arm[:, 12:] != 0.0)
    assert np.all(legs[:, 12:] == 0.0)
    np.testing.assert_array_equal(names["normal_force_bounds"], [4, 9, 14, 19, 24])


def test_hand_force_unloads_the_feet_by_the_same_total() -> None:
    """Vertical force balance: a hand pushing down on the ground with f_z (held in a band by its
    bounds) takes exactly f_z off the feet's total, which stays m g without it."""
    cfg = GrfConfig()
    feet = flat_ground_contacts(LEGS, FEET_W, cfg)
    alone = solve_grf(build_grf_qp(feet, COM, MASS, I_G, Z, Z, cfg))
    # the regulariser's bias on the wrench is ≈ α/λ(AᵀSA) ≈ 3e-5 relative (GrfConfig.alpha)
    assert alone.forces[:, 2].sum() == pytest.approx(MASS * G, rel=1e-4)
    for band in ((50.0, 50.5), (150.0, 150.5), (0.0, 300.0)):
        hand = Contact("hand", HAND_W, mu=0.5, f_min=band[0], f_max=band[1])
        sol = solve_grf(build_grf_qp(append_contact(feet, hand), COM, MASS, I_G, Z, Z, cfg))
        assert sol.ok
        f_hand = sol.forces[4, 2]
        assert band[0] - 1e-6 <= f_hand <= band[1] + 1e-6
        unloaded = alone.forces[:, 2].sum() - sol.forces[:4, 2].sum()
        assert unloaded == pytest.approx(f_hand, abs=0.05), (unloaded, f_hand)
        assert sol.forces[:, :2].sum(axis=0) == pytest.approx(np.zeros(2), abs=0.05)
    assert f_hand > 50.0  # free within [0, 300] N, the QP shares the weight with the hand


def test_append_contact_equals_stacking_all() -> None:
    cfg = GrfConfig()
    hand = Contact("hand", HAND_W, normal_W=(0.1, 0.0, 1.0), mu=0.4, f_min=1.0, f_max=200.0)
    a = append_contact(flat_ground_contacts(LEGS, FEET_W, cfg), hand)
    b = stack_contacts([*(Contact(n, p) for n, p in zip(LEGS, FEET_W, strict=True)), hand], cfg)
    assert a.names == b.names and not a.uniform
    for field in ("positions_W", "normals_W", "tangents_W", "mu", "f_min", "f_max"):
        np.testing.assert_allclose(getattr(a, field), getattr(b, field), atol=1e-15)


def test_block_contact_indices_are_checked() -> None:
    cfg = GrfConfig()
    frames = append_contact(flat_ground_contacts(LEGS, FEET_W, cfg), Contact("hand", HAND_W))
    bad = ArmTorqueLimits(np.zeros((1, 6)), np.ones((1, 6)), np.zeros((1, 3, 6)), contacts=(7,))
    with pytest.raises(ConfigError, match="constrains contacts"):
        build_grf_qp(frames, COM, MASS, I_G, Z, Z, cfg, blocks=(bad,))
    wide = ArmTorqueLimits(np.zeros((1, 6)), np.ones((1, 6)), np.zeros((2, 3, 6)), contacts=(4,))
    with pytest.raises(ConfigError, match="jacobians must have shape"):
        build_grf_qp(frames, COM, MASS, I_G, Z, Z, cfg, blocks=(wide,))


def test_hand_jacobian_against_finite_differences() -> None:
    """The contact point (tip sphere's centre less its radius) and the Jacobian of the
    hand-fixed point there, against ``pin.integrate`` central differences along every velocity
    direction (floating base included): 1e-6 m/rad."""
    from quadarm.model.robot_model import RobotModel
    from quadarm.robots.description import build_description

    robot = RobotModel(build_description())
    cfg = HandContactConfig(tip_E=(0.03, 0.0, 0.0), tip_radius_m=0.03)
    rng = np.random.default_rng(3)
    q = robot.home_q()
    q[7:] += rng.uniform(-0.2, 0.2, robot.nv - 6)
    m, d = robot.model, robot.data
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    T0 = d.oMf[robot.ee_frame_id].copy()
    p_contact, J = hand_jacobian(robot, cfg)
    tip = T0.translation + T0.rotation @ np.array(cfg.tip_E)
    np.testing.assert_allclose(p_contact, tip - [0.0, 0.0, 0.03], atol=1e-12)
    c_E = T0.rotation.T @ (p_contact - T0.translation)  # the point, fixed in the hand

    def point(qq: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(m, d, qq)
        T = d.oMf[robot.ee_frame_id]
        return T.translation + T.rotation @ c_E

    h = 1e-6
    J_fd = np.empty_like(J)
    for i in range(robot.nv):
        e = np.zeros(robot.nv)
        e[i] = h
        J_fd[:, i] = (point(pin.integrate(m, q, e)) - point(pin.integrate(m, q, -e))) / (2 * h)
    np.testing.assert_allclose(J, J_fd, atol=1e-6)


def test_support_margin_counts_the_hand() -> None:
    """Feet at (±1, ±1) m, LF lifted, CoM (0.2, 0.2): −0.4/√2 m outside the triangle; with the
    hand at (2, 0) the polygon's nearest edge is hand → LH, 1.2/√10 m inside (closed forms)."""
    feet = np.array([[1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
    com = np.array([0.2, 0.2])
    assert support_margin(com, feet) == pytest.approx(-0.4 / math.sqrt(2), abs=1e-12)
    assert stability_margin(com, feet) == support_margin(com, feet, None)
    with_hand = support_margin(com, feet, np.array([2.0, 0.0]))
    assert with_hand == pytest.approx(1.2 / math.sqrt(10), abs=1e-12)
    # a hand inside the feet's polygon adds nothing
    four = np.array([[1.0, 1.0], *feet])
    assert support_margin(com, four, np.array([0.5, 0.0])) == pytest.approx(0.8, abs=1e-12)


def test_eq6_rows_reused_for_a_hand_are_the_built_ones() -> None:
    """Eq. (6)'s rows of frames with a hand, reused from the cache of their coefficients while
    the hand's bounds change, are the rows built from scratch (to the bit), and a hand normal
    that moves gets its own rows."""
    from quadarm.control.grf_constraints import _EQ6_C_CACHE, _eq6_rows, _eq6_rows_reused

    _EQ6_C_CACHE.clear()
    feet = flat_ground_contacts(LEGS, FEET_W, GrfConfig())
    rng = np.random.default_rng(5)
    for k in range(40):
        normal = (0.0, 0.0, 1.0) if k < 20 else tuple(rng.normal(size=3))
        hand = Contact("hand", HAND_W, normal_W=normal, mu=0.5, f_min=1.0,
                       f_max=float(rng.uniform(20.0, 200.0)))  # fmt: skip
        frames = append_contact(feet, hand)
        built = _eq6_rows(frames)
        reused = _eq6_rows_reused(frames)
        for a, b in zip(reused, built, strict=True):
            np.testing.assert_array_equal(a, b)
    assert len(_EQ6_C_CACHE) == 21  # one frame for the first 20 ticks, then one per normal
