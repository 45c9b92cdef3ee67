"""Compiled (Numba) element-wise parts of the in-place GRF QP (:mod:`quadarm.control.grf_fast`).

Only operations whose result does not depend on an order of summation run here: copies,
negations, one subtraction or multiplication per entry, the symmetrisation ``H + Hᵀ``, the
diagonal's regulariser, minima and the finite checks. The products that sum (``I_G ω̇``,
``AᵀSA``, ``(SA)ᵀb``, ``C f``, ``A f``) stay NumPy's BLAS calls, as in
:func:`~quadarm.control.grf.build_grf_qp`, so the problem and its solution are the reference's
bits. One sum is made here: the residual ``‖A f − b‖₂`` (a diagnostic nobody logs), its six
squares added in order where ``solve_grf``'s ``ddot`` may pair them (≤ 1 ulp apart, the
test's 1e-14). Numba compiles without fast-math (no reassociation, no fused multiply-add), so each
entry below is the one IEEE operation NumPy does.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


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
