"""Time-delay controller, eqs. (17)–(19), on a perfect fixed-base HyArm plant (Pinocchio ABA)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from quadarm.control.tde import (
    DEFAULT_M_BAR,
    TdeConfig,
    TimeDelayController,
    choose_m_bar,
    stability_margin,
    stability_norm,
    weighted_stability_norm,
)
from quadarm.errors import ConfigError
from quadarm.robots.hyarm import JOINTS, arm_urdf

DT = 1e-3
LOWER = np.array([j.lower for j in JOINTS])
UPPER = np.array([j.upper for j in JOINTS])
#: A non-singular pose inside the limits (elbow bent, wrist off its singularity).
Q0 = np.array([-0.5, 0.3, -0.8, 1.2, 0.3, 0.5])

Traj = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


@pytest.fixture(scope="module")
def arm() -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromXML(arm_urdf())
    return model, model.createData()


def _inertia(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    m = pin.crba(model, data, q)
    return np.triu(m) + np.triu(m, 1).T


@pytest.fixture(scope="module")
def inertia_samples(arm: tuple[pin.Model, pin.Data]) -> np.ndarray:
    model, data = arm
    rng = np.random.default_rng(42)
    return np.array([_inertia(model, data, rng.uniform(LOWER, UPPER)) for _ in range(300)])


def simulate(
    model: pin.Model,
    data: pin.Data,
    cfg: TdeConfig,
    traj: Traj,
    seconds: float,
    q0: np.ndarray = Q0,
) -> np.ndarray:
    """Closed loop at 1 kHz, semi-implicit Euler on ``pinocchio.aba`` (gravity on, no friction).

    The "measured torque" is the torque applied over the previous tick. The arm starts at rest
    at ``q0``, held there before t = 0 (so the previous torque is the gravity torque). Returns
    the error ``q_d − q`` per tick, shape (N+1, 6). Stops early (returning the rows so far) if
    the state leaves a sane range.
    """
    ctrl = TimeDelayController(cfg)
    q = q0.copy()
    v = np.zeros(6)
    tau_prev = pin.rnea(model, data, q, v, np.zeros(6)).copy()
    ctrl.reset(q, tau_prev)
    n = round(seconds / DT)
    err = np.zeros((n + 1, 6))
    for k in range(n + 1):
        q_d, qd_d, qdd_d = traj(k * DT)
        err[k] = q_d - q
        tau = ctrl.compute(q, v, tau_prev, q_d, qd_d, qdd_d)
        a = pin.aba(model, data, q, v, tau)
        v = v + DT * a
        q = q + DT * v
        tau_prev = tau
        if not (np.all(np.abs(q) < 20.0) and np.all(np.abs(v) < 1e3)):
            return err[: k + 1]
    return err


E0 = np.array([0.05, 0.05, 0.05, 0.0, 0.0, 0.0])  # step on SAA, SFE, HR [rad]


def _step(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return Q0 + E0, np.zeros(6), np.zeros(6)


def _closed_form(omega: float, t: np.ndarray) -> np.ndarray:
    """Critically damped error: e(t) = e0 (1 + ω t) e^{−ω t}."""
    return E0[None, :] * ((1 + omega * t) * np.exp(-omega * t))[:, None]


def test_step_unfiltered_matches_closed_form(arm: tuple[pin.Model, pin.Data]) -> None:
    """Raw second difference: Ĥ is H one tick late, exact up to that tick.

    Measured: max deviation 3.4 % of the step (HR/EFE coupling transient). Budget: 0.8 % is the
    semi-implicit Euler discretisation of the error ODE at ω_n T = 0.025 (measured on the ideal
    discrete loop q̈ = v), the rest the one-tick TDE error, which decays per tick by the factor
    ‖I − M̄^{1/2}M⁻¹M̄^{1/2}‖ ≤ 0.88 while q̈ jumps by ω_n² e0 at the step. Bound: 5 %.
    """
    model, data = arm
    cfg = TdeConfig(accel_cutoff_hz=None)
    err = simulate(model, data, cfg, _step, 2.0)
    t = np.arange(len(err)) * DT
    dev = np.abs(err - _closed_form(cfg.omega_n, t)).max()
    assert dev < 0.05 * 0.05
    assert np.abs(err[-1]).max() < 1e-9  # no steady-state error despite gravity, no model


def test_step_default_filter_close_to_closed_form(arm: tuple[pin.Model, pin.Data]) -> None:
    """Default TDE (2nd-order 50 Hz filter on q̈ and τ).

    The filter delays Ĥ by its group delay τ_f ≈ 4.5 ms on top of T. For a joint with
    m̄/m = r the acceleration then follows v with an extra lag ≈ (1/r − 1)(T + τ_f); at this
    pose r ≈ 0.19 (HR) … 0.29 (SAA), i.e. 13–24 ms against 1/ω_n = 40 ms, so tens of percent of
    deviation are expected during the first ~0.1 s after the step (whose infinite jerk is the
    worst case; smooth references track to ~1e-3 rad, see the sinusoid test).
    Measured: max 19.3 % of the step (on EFE, a coupled joint not stepped), RMS over 2 s 3.8 %.
    Bounds: 25 % max, 5 % RMS, and exact convergence.
    """
    model, data = arm
    cfg = TdeConfig()
    err = simulate(model, data, cfg, _step, 2.0)
    t = np.arange(len(err)) * DT
    dev = np.abs(err - _closed_form(cfg.omega_n, t)) / 0.05
    assert len(err) == 2001
    assert dev.max() < 0.25
    assert np.sqrt((dev**2).mean(axis=0)).max() < 0.05
    assert np.abs(err[-1]).max() < 1e-6


A_SINE = np.array([0.3, 0.3, 0.3, 0.0, 0.0, 0.0])
W_SINE = 2 * math.pi * np.array([0.5, 0.4, 0.3, 0.0, 0.0, 0.0])


def _sine(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s, c = np.sin(W_SINE * t), np.cos(W_SINE * t)
    return Q0 + A_SINE * s, A_SINE * W_SINE * c, -A_SINE * W_SINE**2 * s


def test_sinusoid_tde_much_better_than_pd(arm: tuple[pin.Model, pin.Data]) -> None:
    """Fig. 9 style: shoulder sinusoids, gravity on, no gravity compensation anywhere.

    Measured (max |e| after 0.5 s): TDE 1.3e-3 rad, PD-only 0.33 rad (≈ 250×).
    """
    model, data = arm
    e_tde = simulate(model, data, TdeConfig(), _sine, 3.0)
    e_pd = simulate(model, data, TdeConfig(pd_only=True), _sine, 3.0)
    tde = np.abs(e_tde[500:]).max()
    pd = np.abs(e_pd[500:]).max()
    assert tde < 5e-3
    assert tde * 5 < pd
    assert tde * 50 < pd  # in fact ≫ 5×


def test_unfiltered_torque_with_filtered_acceleration_is_worse(
    arm: tuple[pin.Model, pin.Data],
) -> None:
    """Eq. (19) with raw τ(t − T) but low-passed q̈: the loop of the module docstring.

    Its poles z² − (1+p)z + p + r(1−p) reach |z| = 1 as r → 1; on the coupled arm it diverges
    or rings. Filtering τ with the same low-pass (the default) removes the problem.
    """
    model, data = arm
    good = simulate(model, data, TdeConfig(), _step, 1.0)
    naive = simulate(model, data, TdeConfig(filter_torque=False), _step, 1.0)
    # measured: the naive loop leaves the sane range after 106 ticks (diverges); the default
    # tracks the step to 6e-5 rad over its last 0.2 s
    assert len(good) == round(1.0 / DT) + 1 and np.abs(good[-200:]).max() < 1e-3
    assert len(naive) < len(good), f"the naive loop ran {len(naive)} ticks without diverging"


def test_pd_only_has_no_disturbance_estimate() -> None:
    c = TimeDelayController(TdeConfig(pd_only=True))
    q = np.zeros(6)
    c.reset(q, np.full(6, 10.0))
    tau = c.compute(q, q, np.full(6, 10.0), q + 0.1, q, q)
    np.testing.assert_allclose(c.h_hat, 0.0)
    np.testing.assert_allclose(tau, np.array(DEFAULT_M_BAR) * 25.0**2 * 0.1)


def test_first_tick_after_reset_uses_tau0() -> None:
    """At rest, on target: τ = τ0 (the holding torque), eq. (17) with v = 0."""
    c = TimeDelayController()
    q = Q0.copy()
    tau0 = np.array([1.0, -30.0, 5.0, 12.0, 0.5, -0.2])
    c.reset(q, tau0)
    z = np.zeros(6)
    np.testing.assert_allclose(c.compute(q, z, tau0, q, z, z), tau0, atol=1e-12)
    # compute() without reset() initialises itself the same way
    c2 = TimeDelayController()
    np.testing.assert_allclose(c2.compute(q, z, tau0, q, z, z), tau0, atol=1e-12)


def test_torque_limit_clips_output() -> None:
    lim = tuple(j.effort for j in JOINTS)
    c = TimeDelayController(TdeConfig(tau_limit=lim))
    z = np.zeros(6)
    tau = c.compute(z, z, z, np.full(6, 100.0), z, z)
    np.testing.assert_allclose(np.abs(tau), np.array(lim))


def test_gains() -> None:
    cfg = TdeConfig(omega_n=20.0, zeta=0.8)
    assert cfg.kp == pytest.approx(400.0)
    assert cfg.kd == pytest.approx(32.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"m_bar": ()}, "m_bar"),
        ({"m_bar": (1.0, 1.0, -1.0, 1.0, 1.0, 1.0)}, "m_bar"),
        ({"omega_n": 0.0}, "omega_n"),
        ({"omega_n": 1000.0}, "omega_n"),
        ({"zeta": 0.0}, "zeta"),
        ({"dt": 1.0}, "dt"),
        ({"accel_cutoff_hz": 700.0}, "cutoff_hz"),
        ({"accel_filter_order": 4}, "accel_filter_order"),
        ({"tau_limit": (1.0,) * 3}, "tau_limit"),
        ({"tau_limit": (1.0, 1.0, 1.0, 0.0, 1.0, 1.0)}, "tau_limit"),
    ],
)
def test_bad_config_names_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        TdeConfig(**kwargs)  # type: ignore[arg-type]


# --- stability condition ----------------------------------------------------------------------


def test_default_m_bar_satisfies_weighted_condition(inertia_samples: np.ndarray) -> None:
    """‖I − M̄^{1/2}M⁻¹M̄^{1/2}‖₂ < 1 on 300 random configurations (measured max 0.88)."""
    sm = stability_margin(inertia_samples, DEFAULT_M_BAR)
    assert sm.weighted_norm_max < 0.92
    assert sm.margin > 0.08
    # the matrix form of 0 < m̄_i < 2 m_ii holds per joint too
    assert np.all(sm.ratio_max < 2.0) and np.all(sm.ratio_min > 0.1)


def test_paper_spectral_norm_for_default_and_for_a_tiny_diagonal(
    inertia_samples: np.ndarray,
) -> None:
    """The unweighted spectral norm, literally: > 1 for every useful diagonal on the HyArm.

    A diagonal that satisfies it exists (found by minimising the max norm), but its shoulder
    entries are ~0.09 kg·m² against 0.4–2.5 kg·m² of inertia; the norm is then 0.98.
    """
    assert stability_norm(inertia_samples, DEFAULT_M_BAR) > 1.0
    tiny = np.array([0.0911, 0.0946, 0.0516, 0.0615, 0.0196, 0.0086])
    assert stability_norm(inertia_samples, tiny) < 1.0
    assert weighted_stability_norm(inertia_samples, tiny) < 1.0


def test_too_large_m_bar_violates_both_norms(inertia_samples: np.ndarray) -> None:
    diag = np.diagonal(inertia_samples, axis1=1, axis2=2)
    big = 3.0 * diag.max(axis=0)
    assert stability_norm(inertia_samples, big) > 1.0
    assert weighted_stability_norm(inertia_samples, big) > 1.0


def test_weighted_norm_is_spectral_radius_and_unit_independent(
    inertia_samples: np.ndarray,
) -> None:
    mb = np.array(DEFAULT_M_BAR)
    s = np.array([1.0, 57.3, 0.1, 3.0, 1.0, 10.0])  # joint unit scalings
    for m in inertia_samples[:20]:
        a = np.eye(6) - np.linalg.solve(m, np.diag(mb))
        rho = np.abs(np.linalg.eigvals(a)).max()
        assert weighted_stability_norm(m, mb) == pytest.approx(rho, rel=1e-9)
        # q → S q: M → S⁻¹ M S⁻¹, M̄ → S⁻¹ M̄ S⁻¹; weighted norm unchanged, spectral norm not
        m_s = m / np.outer(s, s)
        assert weighted_stability_norm(m_s, mb / s**2) == pytest.approx(
            weighted_stability_norm(m, mb), rel=1e-9
        )
    assert stability_norm(inertia_samples[0] / np.outer(s, s), mb / s**2) != pytest.approx(
        stability_norm(inertia_samples[0], mb), rel=1e-3
    )


def test_choose_m_bar_rules(arm: tuple[pin.Model, pin.Data], inertia_samples: np.ndarray) -> None:
    model, data = arm
    rng = np.random.default_rng(7)
    held_out = np.array([_inertia(model, data, rng.uniform(LOWER, UPPER)) for _ in range(300)])
    diag_rule = choose_m_bar(inertia_samples, rule="diagonal")
    minimax = choose_m_bar(inertia_samples)
    d_min = np.diagonal(inertia_samples, axis1=1, axis2=2).min(axis=0)
    alpha = diag_rule / d_min
    np.testing.assert_allclose(alpha, alpha[0])  # one common fraction of the minima
    assert 0.3 < alpha[0] < 0.7
    w_diag = weighted_stability_norm(inertia_samples, diag_rule)
    w_mm = weighted_stability_norm(inertia_samples, minimax)
    assert w_diag < 1.0
    assert w_mm <= w_diag
    assert weighted_stability_norm(held_out, 0.9 * minimax) < 1.0
    # explicit α; out of the stable range is refused
    np.testing.assert_allclose(choose_m_bar(inertia_samples, "diagonal", alpha=0.2), 0.2 * d_min)
    with pytest.raises(ConfigError, match="alpha"):
        choose_m_bar(inertia_samples, "diagonal", alpha=1.5)
    with pytest.raises(ConfigError, match="rule"):
        choose_m_bar(inertia_samples, "nope")


def test_stability_norm_single_matrix_matches_definition() -> None:
    rng = np.random.default_rng(1)
    a = rng.standard_normal((6, 6))
    m = a @ a.T + 6 * np.eye(6)
    mb = rng.uniform(0.5, 2.0, 6)
    expected = np.linalg.norm(np.eye(6) - np.linalg.inv(m) @ np.diag(mb), 2)
    assert stability_norm(m, mb) == pytest.approx(expected, rel=1e-12)


def test_m_bar_length_must_match_the_arm() -> None:
    """A 5-value M̄ is a valid config (a 5-joint arm) but is refused on the 6-joint HyArm."""
    from conftest import fresh_model
    from quadarm.control.platform import PlatformController
    from quadarm.control.wholebody import WholeBodyController

    robot = fresh_model()
    arm = TimeDelayController(TdeConfig(m_bar=(1.0,) * 5))
    with pytest.raises(ConfigError, match="m_bar"):
        WholeBodyController(robot, PlatformController(robot), arm)


@pytest.mark.parametrize("pd_only", [False, True])
@pytest.mark.parametrize("limited", [False, True])
def test_compiled_law_gives_the_numpy_expressions_bits(pd_only: bool, limited: bool) -> None:
    """Eqs. (17)–(19) of one compiled call against the NumPy expressions they replaced (the
    differentiator and torque filter as the controller runs them), to the bit."""
    from dataclasses import replace

    from quadarm.estimation.filters import FilteredDifferentiator, make_lowpass

    base = TdeConfig()
    cfg = replace(base, pd_only=pd_only, tau_limit=tuple(np.full(6, 20.0)) if limited else None)
    c = TimeDelayController(cfg)
    diff = FilteredDifferentiator(cfg.differentiator(), 6)
    lp = cfg.differentiator().lowpass()
    tau_filter = make_lowpass(cfg.accel_filter_order, lp, 6) if lp and cfg.filter_torque else None
    rng = np.random.default_rng(6)
    q0, tau0 = rng.standard_normal(6), rng.standard_normal(6) * 10.0
    c.reset(q0, tau0)
    diff.reset(q0)
    if tau_filter is not None:
        tau_filter.reset(tau0)
    m_bar = np.array(cfg.m_bar)
    q = q0.copy()
    for _ in range(500):
        q = q + rng.standard_normal(6) * 1e-3
        qd, tau_prev, q_d, qd_d, qdd_d = rng.standard_normal((5, 6)) * [[1], [30], [1], [1], [10]]
        out = c.compute(q, qd, tau_prev, q_d, qd_d, qdd_d)
        _, qdd_prev = diff.update(q)
        if pd_only:
            h = np.zeros(6)
        else:
            tau_f = tau_prev if tau_filter is None else tau_filter.update(tau_prev)
            h = tau_f - m_bar * qdd_prev
        v = qdd_d + c._kd * (qd_d - qd) + c._kp * (q_d - q)
        tau = m_bar * v + h
        if limited:
            tau = np.clip(tau, -20.0, 20.0)
        assert np.array_equal(out, tau) and np.array_equal(c.h_hat, h)


@pytest.mark.parametrize(
    "config",
    [
        TdeConfig(),
        TdeConfig(pd_only=True),
        TdeConfig(accel_cutoff_hz=None),
        TdeConfig(filter_torque=False),
        TdeConfig(accel_filter_order=1),
        TdeConfig(tau_limit=(5.0,) * 6),
    ],
    ids=["default", "pd-only", "unfiltered", "raw-torque", "first-order", "limited"],
)
def test_the_compiled_step_gives_the_python_paths_bits(config: TdeConfig) -> None:
    """``TimeDelayController.compute`` as one compiled call (``fused``) against its call-by-call
    path on the same inputs, 2000 ticks of random walks of q and the torques: the same torques,
    disturbance estimates and filter states to the bit; an input of another shape (a scalar
    reference, which the Python path broadcasts) takes the Python path and gives its result."""
    rng = np.random.default_rng(7)
    ctrls = [TimeDelayController(config) for _ in range(2)]
    ctrls[1].fused = False
    q, tau = Q0.copy(), rng.normal(0.0, 20.0, 6)
    for c in ctrls:
        c.reset(q, tau)
    python_steps = 0  # the fused controller's calls of the Python path's differentiator step
    update = ctrls[0]._diff.update

    def counted(x):  # type: ignore[no-untyped-def]
        nonlocal python_steps
        python_steps += 1
        return update(x)

    ctrls[0]._diff.update = counted  # type: ignore[method-assign]
    for k in range(2000):
        q = q + rng.normal(0.0, 1e-3, 6)
        tau = tau + rng.normal(0.0, 0.5, 6)
        qd, q_des, qd_des, qdd_des = (rng.normal(size=6) for _ in range(4))
        if k % 500 == 249:
            q_des = np.float64(0.3)  # type: ignore[assignment]  # not an array
        if k % 500 == 499:
            q_des = np.full(1, 0.3)  # an array of another length: refused by the kernel
        got, want = (c.compute(q, qd, tau, q_des, qd_des, qdd_des) for c in ctrls)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(ctrls[0].h_hat, ctrls[1].h_hat)
        np.testing.assert_array_equal(ctrls[0].qdd_estimate, ctrls[1].qdd_estimate)
    assert python_steps == 8  # the eight odd references; every other tick was compiled
    if config.tau_limit is not None:
        assert np.abs(got).max() == 5.0  # the limit was reached and applied


def test_a_replaced_m_bar_is_used_by_the_compiled_step() -> None:
    """The compiled step reads M̄ from its pack; a new ``m_bar`` array (a user retuning the
    controller between ticks) is packed at the next tick, as the Python path reads it."""
    fused, ref = TimeDelayController(), TimeDelayController()
    ref.fused = False
    q = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.1])
    for c in (fused, ref):
        c.reset(q, np.zeros(6))
    zero = np.zeros(6)
    for k in range(5):
        if k == 2:
            for c in (fused, ref):
                c.m_bar = 2.0 * c.m_bar
        qk = q + 0.01 * k
        a = fused.compute(qk, zero, zero + 0.3, q, zero, zero)
        b = ref.compute(qk, zero, zero + 0.3, q, zero, zero)
        assert np.array_equal(a, b), k
