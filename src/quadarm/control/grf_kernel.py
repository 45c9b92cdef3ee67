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
about a solution in one call after DAQP's; :func:`solve_direct` DAQP's C solver and those
diagnostics in one call (:mod:`quadarm.control.daqp_direct`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from quadarm import scratch
from quadarm.control.centroidal import _pd_law
from quadarm.control.daqp_direct import quadprog

#: Stance sets of up to this many feet keep their work arrays on the stack (quadarm.scratch);
#: larger ones (no registered robot has them) allocate them
MAX_STACK_FEET = 4
_K = 3 * MAX_STACK_FEET  # the most forces (the QP's variables) on the stack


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
    p_com = nb.carray(scratch.f8(_K), (_K,))[: 3 * c] if c <= MAX_STACK_FEET else np.empty(3 * c)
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
    """``b[3:] = I_G ω̇_d``, ``H = AᵀSA``, ``g = (SA)ᵀb``, then :func:`finish_cost` (the
    products through :func:`quadarm.scratch.dot_into`)."""
    scratch.dot_into(I_G, wd, b[3:])
    scratch.dot_into(A.T, SA, H)
    scratch.dot_into(SA.T, b, g)
    return finish_cost(H, reg, g)


#: :func:`build_problem`'s results: the problem is finite / not finite / the PD law's inputs
#: have other shapes than (3,) and (3, 3) (nothing written: the caller takes the NumPy path).
BUILD_OK, BUILD_NOT_FINITE, BUILD_BAD_SHAPES = 0, 1, 2

# A stance set's buffers live in two arrays, one of floats and one of indices
# (grf_fast._Buffers.pack); ``lay`` holds c, k, p, n0, then each float segment's start (and
# the end), then each index segment's start (and the end). The segments, in order:
F_ACC, F_GRAV, F_S, F_B, F_A, F_SA, F_H, F_REG, F_G, F_POS, F_C, F_LO, F_UP, F_R, F_BMIN = range(15)
F_ASIGN, F_NTM, F_TM = 15, 16, 17
N_F = 18
I_LEGS, I_ADST, I_ASRC, I_JSRC, I_JDST, I_BIAS, I_BLOCK = range(7)
N_I = 7
L_FO = 4  # lay[L_FO + i]: float segment i's start
L_IO = L_FO + N_F + 1  # lay[L_IO + i]: index segment i's start


@nb.njit(cache=True)
def _fseg(fa: np.ndarray, lay: np.ndarray, i: int) -> np.ndarray:
    return fa[lay[L_FO + i] : lay[L_FO + i + 1]]


@nb.njit(cache=True)
def _iseg(ia: np.ndarray, lay: np.ndarray, i: int) -> np.ndarray:
    return ia[lay[L_IO + i] : lay[L_IO + i + 1]]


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
    gains: np.ndarray,  # (4, 3): kp_com, kd_com, kp_base, kd_base (CentroidalGains._rows)
    feet_W: np.ndarray,
    com_W: np.ndarray,
    mass: float,
    I_G: np.ndarray,
    Jc_flat: np.ndarray,
    g_legs: np.ndarray,
    fa: np.ndarray,  # the stance set's buffers (see the segments above)
    ia: np.ndarray,
    lay: np.ndarray,
) -> int:
    """One tick's QP: with ``pd`` the desired accelerations of eqs. (3)–(4) first (the CoM's
    at ``com_W``; :func:`~quadarm.control.centroidal.desired_accelerations`' arithmetic, its
    ``R_d Rᵀ`` included) into the ``acc`` segment (else they are read from it), then eq. (5)'s
    ``A``, ``b`` and the cost, eq. (6)'s torque rows and bounds (:func:`fill_before_products`,
    :func:`problem_products`). Returns ``BUILD_OK``, ``BUILD_NOT_FINITE`` or
    ``BUILD_BAD_SHAPES``."""
    c, k, n0 = lay[0], lay[1], lay[3]
    acc = _fseg(fa, lay, F_ACC)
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
        R_err = nb.carray(scratch.f8(9), (3, 3))
        np.dot(R_des, R.T, R_err)
        _pd_law(
            com_des, com_W, vel_des, vel, R_err, w_des, w, gains[0], gains[1], gains[2],
            gains[3], acc[:3], acc[3:],
        )  # fmt: skip
    A_flat = _fseg(fa, lay, F_A)
    A = A_flat.reshape((6, k))
    SA = _fseg(fa, lay, F_SA).reshape((6, k))
    b = _fseg(fa, lay, F_B)
    fill_before_products(
        feet_W, _iseg(ia, lay, I_LEGS), com_W, _iseg(ia, lay, I_ADST), _iseg(ia, lay, I_ASRC),
        _fseg(fa, lay, F_ASIGN), A_flat, _fseg(fa, lay, F_POS).reshape((c, 3)), acc[:3],
        _fseg(fa, lay, F_GRAV), mass, b, _fseg(fa, lay, F_S), A, SA, Jc_flat,
        _iseg(ia, lay, I_JSRC), _iseg(ia, lay, I_JDST), _fseg(fa, lay, F_C), g_legs,
        _iseg(ia, lay, I_BIAS), _fseg(fa, lay, F_NTM), _fseg(fa, lay, F_TM),
        _fseg(fa, lay, F_LO), _fseg(fa, lay, F_UP), n0,
    )  # fmt: skip
    H = _fseg(fa, lay, F_H).reshape((k, k))
    if problem_products(A, SA, I_G, acc[3:], b, H, _fseg(fa, lay, F_REG), _fseg(fa, lay, F_G)):
        return BUILD_OK
    return BUILD_NOT_FINITE


@nb.njit(cache=True)
def solution_diagnostics(
    x: np.ndarray, Ax: np.ndarray, fa: np.ndarray, ia: np.ndarray, lay: np.ndarray
) -> float:
    """For DAQP's ``x``: ``r = C x``, each block's margin into the ``block_min`` segment,
    ``Ax = A x − b`` (:func:`block_margins`); returns ``‖A x − b‖₂``, or −1 when ``x`` is not
    finite (nothing else computed)."""
    if not finite_sum(x):
        return -1.0
    k, p = lay[1], lay[2]
    r = _fseg(fa, lay, F_R)
    scratch.dot_into(_fseg(fa, lay, F_C).reshape((p, k)), x, r)
    scratch.dot_into(_fseg(fa, lay, F_A).reshape((6, k)), x, Ax)
    return block_margins(
        r, _fseg(fa, lay, F_LO), _fseg(fa, lay, F_UP), _iseg(ia, lay, I_BLOCK),
        _fseg(fa, lay, F_BMIN), Ax, _fseg(fa, lay, F_B),
    )  # fmt: skip


@nb.njit(cache=True)
def solve_direct(
    ptrs: np.ndarray,
    words: np.ndarray,
    sense: np.ndarray,
    x: np.ndarray,
    Ax: np.ndarray,
    fa: np.ndarray,
    ia: np.ndarray,
    lay: np.ndarray,
) -> tuple[int, float]:
    """DAQP's ``daqp_quadprog`` on the QP of a :class:`~quadarm.control.daqp_direct.DaqpCall`
    (:func:`~quadarm.control.daqp_direct.quadprog`), then, for a solution (exit flag 1 or 2),
    :func:`solution_diagnostics`. Returns the exit flag and the residual (−1: no solution, or
    not finite)."""
    status = quadprog(ptrs, words, sense)
    if status == 1 or status == 2:
        return status, solution_diagnostics(x, Ax, fa, ia, lay)
    return status, -1.0
