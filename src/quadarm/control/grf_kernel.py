"""Compiled (Numba) parts of the in-place GRF QP (:mod:`quadarm.control.grf_fast`).

The element-wise work runs as loops: copies, negations, one subtraction or multiplication per
entry, the symmetrisation ``H + Hᵀ``, the diagonal's regulariser, minima and the finite checks.
Numba compiles without fast-math (no reassociation, no fused multiply-add), so each entry is
the one IEEE operation NumPy does. The products that sum (``R_d Rᵀ``, ``I_G ω̇``, ``AᵀSA``,
``(SA)ᵀb``, ``C f``, ``A f``) are ``np.dot`` calls, which Numba hands to BLAS (SciPy's
OpenBLAS, through ``scipy.linalg.cython_blas``) with the shapes and transpose flags NumPy's
``matmul`` gives its own OpenBLAS: on the machine measured (docs/architecture.md) the two
builds return the same bits
(tests/test_grf_fast.py checks the products on random shapes to 1e-13 and the whole problem
against :func:`~quadarm.control.grf.build_grf_qp`); a machine whose two BLAS builds pick
different kernels would differ in last bits only. One sum is made in a loop: the residual
``‖A f − b‖₂`` (a diagnostic nobody logs), its six squares added in order where
``solve_grf``'s ``ddot`` may pair them (≤ 1 ulp apart, the test's 1e-14).

:func:`build_problem` is one tick's QP in one call (eqs. 3–4's PD law, eqs. 5–6's matrices);
:func:`solution_diagnostics` everything :class:`~quadarm.control.grf.GrfSolution` reports
about a solution in one call after DAQP's.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from quadarm.control.centroidal import _pd_law


@nb.njit(cache=True)
def fill_before_products(
    feet_W: np.ndarray,  # (n_feet, 3)
    legs: np.ndarray,  # (c,)
    com_W: np.ndarray,  # (3,)
    a_dst: np.ndarray,
    a_src: np.ndarray,
    a_sign: np.ndarray,
    A_flat: np.ndarray,
    pos: np.ndarray,  # (c, 3) out
    xdd: np.ndarray,
    grav: np.ndarray,
    mass: float,
    b: np.ndarray,  # (6,) out: b[:3]
    s: np.ndarray,  # (6,) wrench weights
    A: np.ndarray,  # (6, k)
    SA: np.ndarray,  # (6, k) out
    Jc_flat: np.ndarray,
    jac_src: np.ndarray,
    jac_dst: np.ndarray,
    C_flat: np.ndarray,
    g_legs: np.ndarray,
    bias_idx: np.ndarray,
    neg_tau_max: np.ndarray,
    tau_max: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    n0: int,
) -> None:
    """Lever arms into A (eq. 5), ``b[:3] = m(ẍ_d − g_W)``, ``SA = diag(s) A``, the torque
    rows ``−J_iᵀ`` into C and their bounds ``∓τ_max − τ_bias``."""
    c = legs.shape[0]
    p_com = np.empty(3 * c)
    for i in range(c):
        leg = legs[i]
        for a in range(3):
            pos[i, a] = feet_W[leg, a]
            p_com[3 * i + a] = feet_W[leg, a] - com_W[a]
    for n in range(a_dst.shape[0]):
        A_flat[a_dst[n]] = a_sign[n] * p_com[a_src[n]]
    for a in range(3):
        b[a] = mass * (xdd[a] - grav[a])
    k = A.shape[1]
    for r in range(6):
        for j in range(k):
            SA[r, j] = s[r] * A[r, j]
    for n in range(jac_src.shape[0]):
        C_flat[jac_dst[n]] = -Jc_flat[jac_src[n]]
    for n in range(bias_idx.shape[0]):
        bias = g_legs[bias_idx[n]]
        lower[n0 + n] = neg_tau_max[n] - bias
        upper[n0 + n] = tau_max[n] - bias


@nb.njit(cache=True)
def finish_cost(H: np.ndarray, reg: np.ndarray, g: np.ndarray) -> bool:
    """``H ← H + Hᵀ + diag(reg)``, ``g ← −2 g`` in place; whether both are finite (the
    reference's test: the sum of their entries is finite)."""
    k = H.shape[0]
    for i in range(k):
        for j in range(i + 1, k):
            v = H[i, j] + H[j, i]
            H[i, j] = v
            H[j, i] = v
        H[i, i] = (H[i, i] + H[i, i]) + reg[i]
    total = 0.0
    for i in range(k):
        for j in range(k):
            total += H[i, j]
    for i in range(k):
        g[i] = -2.0 * g[i]
        total += g[i]
    return math.isfinite(total)


@nb.njit(cache=True)
def finite_sum(x: np.ndarray) -> bool:
    """Whether the sum of ``x``'s entries is finite (any NaN or inf shows)."""
    total = 0.0
    for i in range(x.shape[0]):
        total += x[i]
    return math.isfinite(total)


@nb.njit(cache=True)
def block_margins(
    r: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    block: np.ndarray,  # block index of each row
    out: np.ndarray,  # (n_blocks,)
    Ax: np.ndarray,  # (6,) A f, in place → A f − b
    b: np.ndarray,
) -> float:
    """Per block the smallest slack ``min(r − lower, upper − r)`` into ``out``; ``Ax ← Ax − b``;
    returns ``‖A f − b‖₂``."""
    out[:] = np.inf
    for j in range(r.shape[0]):
        s = r[j] - lower[j]
        t = upper[j] - r[j]
        if t < s or math.isnan(t):  # np.minimum: NaN wins
            s = t
        q = block[j]
        if s < out[q] or math.isnan(s):
            out[q] = s
    ss = 0.0
    for i in range(6):
        e = Ax[i] - b[i]
        Ax[i] = e
        ss += e * e
    return math.sqrt(ss)


@nb.njit(cache=True)
def problem_products(
    A: np.ndarray,
    SA: np.ndarray,
    I_G: np.ndarray,
    wd: np.ndarray,
    b: np.ndarray,
    H: np.ndarray,
    reg: np.ndarray,
    g: np.ndarray,
) -> bool:
    """``b[3:] = I_G ω̇_d``, ``H = AᵀSA``, ``g = (SA)ᵀb``, then :func:`finish_cost`."""
    b[3:] = np.dot(I_G, wd)
    H[:, :] = np.dot(A.T, SA)
    g[:] = np.dot(SA.T, b)
    return finish_cost(H, reg, g)


#: :func:`build_problem`'s results: the problem is finite / not finite / the PD law's inputs
#: have other shapes than (3,) and (3, 3) (nothing written: the caller takes the NumPy path).
BUILD_OK, BUILD_NOT_FINITE, BUILD_BAD_SHAPES = 0, 1, 2


@nb.njit(cache=True)
def build_problem(
    pd: bool,
    com_des: np.ndarray,
    vel_des: np.ndarray,
    vel: np.ndarray,
    R_des: np.ndarray,
    R: np.ndarray,
    w_des: np.ndarray,
    w: np.ndarray,
    kp_com: np.ndarray,
    kd_com: np.ndarray,
    kp_base: np.ndarray,
    kd_base: np.ndarray,
    feet_W: np.ndarray,
    com_W: np.ndarray,
    mass: float,
    I_G: np.ndarray,
    Jc_flat: np.ndarray,
    g_legs: np.ndarray,
    # the stance set's buffers (grf_fast._Buffers.build_args, in this order):
    acc: np.ndarray,  # (6,): [ẍ_com^d, ω̇_b^d], out when pd, else in
    legs: np.ndarray,
    a_dst: np.ndarray,
    a_src: np.ndarray,
    a_sign: np.ndarray,
    A_flat: np.ndarray,
    pos: np.ndarray,
    grav: np.ndarray,
    b: np.ndarray,
    s: np.ndarray,
    A: np.ndarray,
    SA: np.ndarray,
    H: np.ndarray,
    reg: np.ndarray,
    g: np.ndarray,
    jac_src: np.ndarray,
    jac_dst: np.ndarray,
    C_flat: np.ndarray,
    bias_idx: np.ndarray,
    neg_tau_max: np.ndarray,
    tau_max: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    n0: int,
) -> int:
    """One tick's QP: with ``pd`` the desired accelerations of eqs. (3)–(4) first (the CoM's
    at ``com_W``; :func:`~quadarm.control.centroidal.desired_accelerations`' arithmetic, its
    ``R_d Rᵀ`` included) into ``acc``, then eq. (5)'s ``A``, ``b`` and the cost, eq. (6)'s
    torque rows and bounds (:func:`fill_before_products`, :func:`problem_products`). Returns
    ``BUILD_OK``, ``BUILD_NOT_FINITE`` or ``BUILD_BAD_SHAPES``."""
    if pd:
        n = com_des.size + vel_des.size + vel.size + w_des.size + w.size + com_W.size
        if (
            n != 18
            or com_des.shape[0] != 3
            or vel_des.shape[0] != 3
            or vel.shape[0] != 3
            or w_des.shape[0] != 3
            or w.shape[0] != 3
            or com_W.shape[0] != 3
            or R_des.shape != (3, 3)
            or R.shape != (3, 3)
        ):
            return BUILD_BAD_SHAPES
        _pd_law(
            com_des, com_W, vel_des, vel, np.dot(R_des, R.T), w_des, w, kp_com, kd_com,
            kp_base, kd_base, acc[:3], acc[3:],
        )  # fmt: skip
    fill_before_products(
        feet_W, legs, com_W, a_dst, a_src, a_sign, A_flat, pos, acc[:3], grav, mass, b, s, A,
        SA, Jc_flat, jac_src, jac_dst, C_flat, g_legs, bias_idx, neg_tau_max, tau_max, lower,
        upper, n0,
    )  # fmt: skip
    if problem_products(A, SA, I_G, acc[3:], b, H, reg, g):
        return BUILD_OK
    return BUILD_NOT_FINITE


@nb.njit(cache=True)
def solution_diagnostics(
    x: np.ndarray,
    Ax: np.ndarray,
    # the stance set's buffers (grf_fast._Buffers.diagnostics_args, in this order):
    C: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    block: np.ndarray,
    out: np.ndarray,
    r: np.ndarray,
) -> float:
    """For DAQP's ``x``: ``r = C x``, each block's margin into ``out``, ``Ax = A x − b``
    (:func:`block_margins`); returns ``‖A x − b‖₂``, or −1 when ``x`` is not finite (nothing
    else computed)."""
    if not finite_sum(x):
        return -1.0
    r[:] = np.dot(C, x)
    Ax[:] = np.dot(A, x)
    return block_margins(r, lower, upper, block, out, Ax, b)
