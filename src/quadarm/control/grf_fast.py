"""The per-tick GRF QP of the stance feet, built in place (eqs. 5–6) and solved with DAQP.

:class:`GrfWorkspace` is the platform controller's path for the stance feet on flat ground
with the configuration's μ and bounds and, optionally, the legs' torque-limit rows
(:class:`~quadarm.control.grf_constraints.LegTorqueLimits`). It computes exactly what
:func:`~quadarm.control.grf.build_grf_qp` and :func:`~quadarm.control.grf.solve_grf` compute
(the same BLAS products, called from compiled code, and element-wise steps that round as
NumPy's, :mod:`quadarm.control.grf_kernel`: the same bits; tests/test_grf_fast.py checks it on
recorded and random problems), without their per-tick allocations and checks. The problem is
one compiled call (:meth:`GrfWorkspace.build`, or :meth:`GrfWorkspace.build_pd` with the
centroidal PD of eqs. 3–4 in it, the controller's call), the solve with DAQP's C solver and
its solution's diagnostics another (:mod:`quadarm.control.daqp_direct`):

* one set of buffers per stance set (at most ``2^n_feet``), made at its first use, as views
  into one float and one index array that the compiled calls take whole: ``A`` with
  its ``[I … I]`` rows, ``b``, ``SA``, ``H`` (with a view on its diagonal), ``g``, ``C`` with
  eq. (6)'s rows already in place, ``lower``/``upper`` with eq. (6)'s bounds, and the index
  maps that scatter the lever arms ``[p_i×]`` into ``A``, the stance legs' Jacobian entries
  ``−J_iᵀ`` straight from the stacked foot Jacobian into ``C``'s torque rows, and the leg
  gravity torques into their bounds (no Python loop over legs or joints);
* the solution's diagnostics (every one :class:`~quadarm.control.grf.GrfSolution` has: the
  per-block margins, of which ``cone_margin_N`` is logged, the wrench error and residual, the
  duals, the solve time) from ``C f`` into a preallocated row buffer in one compiled pass, and
  the solution object made without the frozen dataclass's per-field ``__setattr__``.

The reference path stays the definition: a fallback (DAQP failed, non-finite data) builds a
:class:`~quadarm.control.grf.GrfProblem` from copies of the buffers and takes
:func:`~quadarm.control.grf.solve_grf`'s fallback, unchanged. :meth:`GrfWorkspace.problem`
gives the current problem the same way (tests, benchmarks).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import daqp
import numpy as np
from numpy.typing import NDArray

from quadarm.control import grf_kernel as K
from quadarm.control.centroidal import CentroidalGains, desired_accelerations
from quadarm.control.contacts import flat_ground_contacts
from quadarm.control.daqp_direct import QUADPROG, DaqpCall
from quadarm.control.grf import (
    _DAQP_STATUS,
    _GRAVITY_W,
    STATUS_EXCEPTION,
    STATUS_INVALID_INPUT,
    GrfConfig,
    GrfProblem,
    GrfSolution,
    _a_template,
    _fallback,
)
from quadarm.control.grf_constraints import (
    EQ6_ROWS,
    LegTorqueLimits,
    RowLayout,
    _layout,
    _uniform_eq6_rows,
)
from quadarm.control.grf_kernel import (
    BUILD_BAD_SHAPES,
    BUILD_OK,
    build_problem,
    solution_diagnostics,
    solve_direct,
)
from quadarm.errors import ConfigError
from quadarm.interfaces import Reference

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

_MESSAGES = {1: _DAQP_STATUS[1], 2: _DAQP_STATUS[2]}
_EMPTY = np.zeros(0)
_EYE3 = np.eye(3)
_NO_GAINS = np.zeros((4, 3))  # build()'s: the PD law is not run


@dataclass(eq=False)
class _Buffers:
    """Everything one stance set's QP is written into (shapes for c stance feet, k = 3c)."""

    legs: IntArray  # stance legs, ascending (c,)
    names: tuple[str, ...]
    A: FloatArray  # (6, k)
    A_flat: FloatArray
    a_dst: IntArray  # A.flat targets of the lever arms
    a_src: IntArray  # their sources in p_com.flat
    a_sign: FloatArray
    pos: FloatArray  # (c, 3) stance feet
    b: FloatArray  # (6,)
    SA: FloatArray  # (6, k)
    H: FloatArray  # (k, k)
    reg: FloatArray  # 2αW's diagonal
    g: FloatArray  # (k,)
    C: FloatArray  # (p, k), eq. (6)'s rows in place
    C_flat: FloatArray
    lower: FloatArray  # (p,)
    upper: FloatArray  # (p,)
    layout: RowLayout
    n0: int  # eq. (6)'s rows
    jac_src: IntArray  # Jc.flat entries of −J_iᵀ, in C_flat[jac_dst]'s order
    jac_dst: IntArray
    bias_idx: IntArray  # the stance legs' joints in the leg gravity vector, contact-major
    neg_tau_max: FloatArray  # −τ_max, contact-major
    tau_max: FloatArray
    r: FloatArray  # (p,) C f
    row_block: IntArray  # (p,) the block of each row
    block_min: FloatArray  # (n_blocks,) each block's margin
    block_names: tuple[str, ...]
    acc: FloatArray  # this stance set's [ẍ_com^d, ω̇_b^d] (eqs. 3–4)
    grav: FloatArray
    s: FloatArray  # the wrench weights
    #: every array above is a view into one of these two (grf_kernel's segments), which the
    #: compiled calls take with ``lay`` (three arguments instead of thirty)
    fa: FloatArray
    ia: IntArray
    lay: IntArray
    #: ``block_min.tolist()`` → the solution's margins by block name
    margins_of: Callable[[list[float]], dict[str, float]]
    #: the compiled DAQP call's structs on these buffers (None: the installed DAQP has none)
    daqp_call: DaqpCall | None
    finite: bool = True  # H and g finite (set by build)


def solution(
    buf: _Buffers,
    x: FloatArray,
    duals: FloatArray,
    status: int,
    residual: float,
    wrench_error: FloatArray,
    t0: float,
    solve_time_s: float | None = None,
) -> GrfSolution:
    """The :class:`~quadarm.control.grf.GrfSolution` of DAQP's solution ``x`` (and its
    ``duals``, exit flag, residual and wrench error) on the problem in ``buf``, whose margins
    the diagnostics wrote; its solve time counted from ``t0`` (``time.perf_counter()``), or
    ``solve_time_s`` where the solve was timed where it ran."""
    sol = object.__new__(GrfSolution)  # the frozen dataclass's fields, set at once
    sol.__dict__.update(
        forces=x.reshape(-1, 3),
        status=status,
        ok=True,
        solve_time_s=time.perf_counter() - t0 if solve_time_s is None else solve_time_s,
        margins=buf.margins_of(buf.block_min.tolist()),
        fallback_used=False,
        residual=residual,
        wrench_error=wrench_error,
        duals=duals,
        message=_MESSAGES.get(status) or _DAQP_STATUS[status],
    )
    return sol


def _margins_maker(names: tuple[str, ...]) -> Callable[[list[float]], dict[str, float]]:
    """The margins dictionary of a stance set's blocks from their values, as a dict display
    for two or three blocks (the fast path's: ≈ 0.3 µs where ``dict(zip(…, strict=True))``
    takes 0.85, measured)."""
    if len(names) == 2:
        n0, n1 = names
        return lambda v: {n0: v[0], n1: v[1]}
    if len(names) == 3:
        n0, n1, n2 = names
        return lambda v: {n0: v[0], n1: v[1], n2: v[2]}
    return lambda v: dict(zip(names, v, strict=True))


def _pack(
    floats: list[FloatArray], ints: list[IntArray], head: tuple[int, ...]
) -> tuple[FloatArray, IntArray, IntArray, list[FloatArray], list[IntArray]]:
    """The arrays (in grf_kernel's segment order) copied into one float and one index array;
    the layout ``lay`` (``head`` = c, k, p, n0, then the segments' starts) and each array's
    view there, in its own shape."""
    fo = np.cumsum([0] + [a.size for a in floats])
    io = np.cumsum([0] + [a.size for a in ints])
    fa = np.zeros(int(fo[-1]))
    ia = np.zeros(int(io[-1]), dtype=np.intp)
    fviews: list[FloatArray] = []
    for a, lo, hi in zip(floats, fo[:-1], fo[1:], strict=True):
        fa[lo:hi] = a.ravel()
        fviews.append(fa[lo:hi].reshape(a.shape))
    iviews: list[IntArray] = []
    for b, lo, hi in zip(ints, io[:-1], io[1:], strict=True):
        ia[lo:hi] = b.ravel()
        iviews.append(ia[lo:hi].reshape(b.shape))
    lay = np.array([*head, *fo, *io], dtype=np.intp)
    assert lay.size == K.L_IO + K.N_I + 1
    return fa, ia, lay, fviews, iviews


class GrfWorkspace:
    """The stance feet's GRF QP with preallocated buffers per stance set (module docstring).

    Args:
        config: the QP's weights and limits (μ, f_min, f_max for every foot).
        leg_names: the robot's legs, in the order of the stacked foot Jacobian.
        leg_v: the legs' joint columns in that Jacobian, leg-major (n_feet · 3,).
        tau_max: the legs' torque limits of the QP rows, (n_feet, 3) [N·m]; ``None``: no
            torque-limit rows (the paper's QP).
    """

    #: solve through DAQP's C function from compiled code where the installed DAQP allows it
    #: (:mod:`~quadarm.control.daqp_direct`; the same bits as ``daqp.solve``, which False
    #: calls instead)
    direct_daqp: bool = True

    def __init__(
        self,
        config: GrfConfig,
        leg_names: tuple[str, ...],
        leg_v: IntArray,
        tau_max: FloatArray | None,
    ) -> None:
        self.config = config
        self.leg_names = tuple(leg_names)
        self.n_feet = len(self.leg_names)
        self.leg_v = np.asarray(leg_v, dtype=np.intp).reshape(self.n_feet, 3)
        self.tau_max = None if tau_max is None else np.array(tau_max, dtype=np.float64)
        #: per Jacobian width, per stance set (its bytes): the buffers
        self._buffers: dict[int, dict[bytes, _Buffers]] = {}
        self._s = config._s
        self.last: _Buffers | None = None

    @property
    def acc(self) -> FloatArray:
        """The last build's ``[ẍ_com^d, ω̇_b^d]`` (eqs. 3–4; :meth:`build_pd` computes them,
        :meth:`build` copies them in)."""
        return np.zeros(6) if self.last is None else self.last.acc

    # ------------------------------------------------------------------ buffers

    def buffers(self, stance: NDArray[np.bool_], nv: int, key: bytes | None = None) -> _Buffers:
        """The buffers of ``stance`` (made at its first use) for a Jacobian of ``nv`` columns;
        ``key``: ``stance.tobytes()`` where the caller has it."""
        sets = self._buffers.get(nv)
        if sets is None:
            sets = self._buffers[nv] = {}
        if key is None:
            key = stance.tobytes()
        buf = sets.get(key)
        if buf is None:
            buf = sets[key] = self._make(np.flatnonzero(stance), nv)
        return buf

    def _make(self, legs: IntArray, nv: int) -> _Buffers:
        cfg = self.config
        c = int(legs.size)
        if c < 1:
            raise ConfigError("stance has no foot; valid: at least one contact")
        k = 3 * c
        A0, a_dst, a_src, a_sign = _a_template(c)
        A = A0.copy()
        C0, lo0, up0 = _uniform_eq6_rows(cfg.mu, cfg.f_min, cfg.f_max, c)
        n0 = c * EQ6_ROWS
        torque = self.tau_max is not None
        extra = ((LegTorqueLimits.name, 3, None),) if torque else ()
        layout = _layout(c, extra)
        p = layout.n_rows
        C = np.zeros((p, k))
        C[:n0] = C0
        lower = np.empty(p)
        upper = np.empty(p)
        lower[:n0] = lo0
        upper[:n0] = up0
        empty_i = np.zeros(0, dtype=np.intp)
        jac_src = jac_dst = bias_idx = empty_i
        neg_tau_max = tau_max = np.zeros(0)
        if torque:
            assert self.tau_max is not None
            # C[n0 + 3i + j, 3i + a] = −J_i[a, j] = −Jc[3 legs[i] + a, leg_v[legs[i], j]]
            i, j, a = np.meshgrid(np.arange(c), np.arange(3), np.arange(3), indexing="ij")
            jac_dst = layout._scatter[0][2]  # the same (i, j, a) order (grf_constraints)
            jac_src = ((3 * legs[i] + a) * nv + self.leg_v[legs[i], j]).ravel()
            bias_idx = (3 * legs[:, None] + np.arange(3)).ravel()
            tau_max = self.tau_max[legs].reshape(-1).copy()
            neg_tau_max = -tau_max
        names = tuple(self.leg_names[int(i)] for i in legs)
        row_block = np.empty(p, dtype=np.intp)
        for q, rows in enumerate(layout.rows):  # once per stance set
            row_block[rows] = q
        floats = [np.zeros(6), _GRAVITY_W, self._s, np.zeros(6), A, np.zeros((6, k)),
                  np.zeros((k, k)), cfg._reg_diag(c), np.zeros(k), np.zeros((c, 3)), C, lower,
                  upper, np.zeros(p), np.zeros(len(layout.names)), a_sign, neg_tau_max,
                  tau_max]  # fmt: skip
        ints = [legs, a_dst, a_src, jac_src, jac_dst, bias_idx, row_block]
        assert len(floats) == K.N_F and len(ints) == K.N_I
        fa, ia, lay, fv, iv = _pack(floats, ints, (c, k, p, n0))
        return _Buffers(
            legs=iv[K.I_LEGS], names=names, A=fv[K.F_A], A_flat=fv[K.F_A].reshape(-1),
            a_dst=iv[K.I_ADST], a_src=iv[K.I_ASRC], a_sign=fv[K.F_ASIGN], pos=fv[K.F_POS],
            b=fv[K.F_B], SA=fv[K.F_SA], H=fv[K.F_H], reg=fv[K.F_REG], g=fv[K.F_G], C=fv[K.F_C],
            C_flat=fv[K.F_C].reshape(-1), lower=fv[K.F_LO], upper=fv[K.F_UP], layout=layout,
            n0=n0, jac_src=iv[K.I_JSRC], jac_dst=iv[K.I_JDST], bias_idx=iv[K.I_BIAS],
            neg_tau_max=fv[K.F_NTM], tau_max=fv[K.F_TM], r=fv[K.F_R], row_block=iv[K.I_BLOCK],
            block_min=fv[K.F_BMIN], block_names=layout.names, acc=fv[K.F_ACC],
            grav=fv[K.F_GRAV], s=fv[K.F_S], fa=fa, ia=ia, lay=lay,
            margins_of=_margins_maker(layout.names),
            daqp_call=(None if QUADPROG is None
                       else DaqpCall(fv[K.F_H], fv[K.F_G], fv[K.F_C], fv[K.F_UP], fv[K.F_LO])),
        )  # fmt: skip

    # ------------------------------------------------------------------ one tick

    def build(
        self,
        stance: NDArray[np.bool_],
        feet_W: FloatArray,
        com_W: FloatArray,
        mass: float,
        I_G_W: FloatArray,
        xdd_com_des: FloatArray,
        wd_base_des: FloatArray,
        Jc: FloatArray | None = None,
        g_legs: FloatArray | None = None,
    ) -> _Buffers:
        """Write this tick's QP into the stance set's buffers (and return them).

        Args:
            stance: stance flags (n_feet,), at least one.
            feet_W: every foot's position (n_feet, 3) [m], W.
            com_W, mass, I_G_W, xdd_com_des, wd_base_des: as
                :func:`~quadarm.control.grf.build_grf_qp` takes them.
            Jc: the stacked foot Jacobians (3 n_feet, nv), world-aligned rows [m/rad]; needed
                with torque-limit rows.
            g_legs: the legs' torque bias (their gravity torques), (3 n_feet,) [N·m]; needed
                with torque-limit rows.
        """
        nv = 0 if Jc is None else Jc.shape[1]
        buf = self.buffers(stance, nv)
        self.last = buf
        jac, bias = self._torque_inputs(buf, Jc, g_legs)
        buf.acc[:3] = xdd_com_des
        buf.acc[3:] = wd_base_des
        code = build_problem(
            False, _EMPTY, _EMPTY, _EMPTY, _EYE3, _EYE3, _EMPTY, _EMPTY, _NO_GAINS, feet_W,
            com_W, float(mass), I_G_W, jac, bias, buf.fa, buf.ia, buf.lay,
        )  # fmt: skip
        buf.finite = code == BUILD_OK
        self._mass = float(mass)
        return buf

    def build_pd(
        self,
        stance: NDArray[np.bool_],
        gains: CentroidalGains,
        ref: Reference,
        feet_W: FloatArray,
        com_W: FloatArray,
        com_vel_W: FloatArray,
        R: FloatArray,
        w_W: FloatArray,
        mass: float,
        I_G_W: FloatArray,
        Jc: FloatArray | None = None,
        g_legs: FloatArray | None = None,
    ) -> _Buffers:
        """:meth:`build` with the desired accelerations of eqs. (3)–(4) computed in the same
        compiled call (:func:`~quadarm.control.centroidal.desired_accelerations`' arithmetic;
        into :attr:`acc`) from the reference and the model state (CoM, its velocity, trunk
        rotation, angular velocity)."""
        nv = 0 if Jc is None else Jc.shape[1]
        buf = self.buffers(stance, nv)
        self.last = buf
        jac, bias = self._torque_inputs(buf, Jc, g_legs)
        code = build_problem(
            True, ref.com_W, ref.com_vel_W, com_vel_W, ref.R_base_W, R, ref.w_base_W, w_W,
            gains._rows, feet_W, com_W, float(mass), I_G_W, jac, bias, buf.fa, buf.ia, buf.lay,
        )  # fmt: skip
        if code == BUILD_BAD_SHAPES:  # a reference of other shapes: NumPy's law, then build
            xdd, wd = desired_accelerations(
                gains, ref.com_W, com_W, ref.com_vel_W, com_vel_W, ref.R_base_W, R,
                ref.w_base_W, w_W,
            )  # fmt: skip
            return self.build(stance, feet_W, com_W, mass, I_G_W, xdd, wd, Jc, g_legs)
        buf.finite = code == BUILD_OK
        self._mass = float(mass)
        return buf

    @staticmethod
    def _torque_inputs(
        buf: _Buffers, Jc: FloatArray | None, g_legs: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """The flat foot Jacobian and the torque bias the torque-limit rows read (empty
        without them)."""
        if not buf.jac_src.size:
            return _EMPTY, _EMPTY
        if Jc is None or g_legs is None:
            raise ConfigError("torque-limit rows need the foot Jacobian Jc and g_legs")
        return Jc.reshape(-1), g_legs

    def solve(self, buf: _Buffers, previous: GrfSolution | None = None) -> GrfSolution:
        """:func:`~quadarm.control.grf.solve_grf` of the problem in ``buf`` (never raises)."""
        t0 = time.perf_counter()
        x: FloatArray | None = None
        call = buf.daqp_call
        if not buf.finite:
            status = STATUS_INVALID_INPUT
        elif call is not None and self.direct_daqp:
            # daqp_quadprog and the diagnostics in one compiled call (daqp_direct's module doc)
            wrench_error = np.empty(6)
            status, residual = solve_direct(
                call.ptrs, call.words, call.sense, call.x, wrench_error, buf.fa, buf.ia, buf.lay
            )
            if residual != -1.0:  # a finite solution
                x = call.x.copy()
                duals = call.lam.copy()
        else:
            try:
                x_raw, _fval, exitflag, info = daqp.solve(buf.H, buf.g, buf.C, buf.upper, buf.lower)
                status = int(exitflag)
                if status == 1 or status == 2:
                    wrench_error = np.empty(6)
                    residual = solution_diagnostics(x_raw, wrench_error, buf.fa, buf.ia, buf.lay)
                    if residual != -1.0:  # finite
                        x = x_raw
                        duals = info["lam"]
            except Exception:  # a 1 kHz loop must never die in the solver
                status = STATUS_EXCEPTION
        if x is None:
            with np.errstate(all="ignore"):
                return _fallback(self.problem(buf), previous, status, t0)
        return solution(buf, x, duals, status, residual, wrench_error, t0)

    def problem(self, buf: _Buffers | None = None) -> GrfProblem:
        """The problem in ``buf`` (default: the last built) as a
        :class:`~quadarm.control.grf.GrfProblem` of copies."""
        buf = self.last if buf is None else buf
        if buf is None:
            raise ValueError("no GRF problem was built yet")
        frames = flat_ground_contacts(buf.names, buf.pos.copy(), self.config)
        return GrfProblem(
            H=buf.H.copy(), g=buf.g.copy(), C=buf.C.copy(), lower=buf.lower.copy(),
            upper=buf.upper.copy(), A=buf.A.copy(), b=buf.b.copy(), contacts=frames,
            layout=buf.layout, mass=self._mass, gravity_W=_GRAVITY_W, config=self.config,
            finite=buf.finite,
        )  # fmt: skip


__all__ = ["GrfWorkspace", "solution"]
