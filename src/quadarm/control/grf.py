"""Ground-reaction-force (GRF) distribution as a QP (paper Section IV-C, eqs. 1–2, 5–6).

Building the problem is kept apart from solving it:

* :func:`build_grf_qp` writes eq. (5) ``A f = b`` and the QP of eq. (6) in the solver form
  ``min ½ fᵀ H f + gᵀ f  s.t.  lower ≤ C f ≤ upper``, for a sequence of
  :class:`~quadarm.control.contacts.Contact` (the stance feet; a hand contact can join) or
  contacts stacked already (:func:`~quadarm.control.contacts.flat_ground_contacts`, the
  per-tick path of the stance feet);
* :func:`solve_grf` solves it with DAQP and **never raises**: on any solver failure it returns a
  documented fallback (:func:`solve_grf` docstring) with ``fallback_used=True``.

Conventions: ``f_i`` [N] is the force the environment exerts **on the robot** at contact ``i``,
world frame W, stacked ``f = (f_1, …, f_c)`` with ``k = 3c`` entries. Contacts are point
contacts (no contact moments). Newton–Euler about the CoM with ``g_W = (0, 0, −9.81)`` m/s²:

* eq. (1): ``Σ f_i = m (ẍ_com − g_W)`` — the paper writes ``m(ẍ + g)`` with ``g`` the
  *upward* gravity-acceleration vector; written with ``g_W`` pointing down this is the same;
* eq. (2): ``Σ p_com,i × f_i ≈ I_G ω̇_b`` (the ``İ_G ω`` term is neglected, as in the paper).

The rows of ``C`` come from named constraint blocks (:mod:`quadarm.control.grf_constraints`):
eq. (6)'s friction pyramid and normal-force bounds on every contact, then optional blocks such
as :class:`~quadarm.control.grf_constraints.LegTorqueLimits`. Each block's margin is reported
by name (:attr:`GrfSolution.margins`). Eq. (6)'s rows alone are never empty (``f = f_min n``
satisfies them), so without further blocks the QP is always feasible for well-formed inputs; a
wrench that the contacts cannot produce only leaves a residual in ``‖A f − b‖_S``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import daqp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from quadarm.control.contacts import Contact, ContactFrames, flat_ground_contacts, stack_contacts
from quadarm.control.grf_constraints import (
    ConstraintBlock,
    FrictionPyramid,
    NormalForceBounds,
    RowLayout,
    assemble,
)
from quadarm.errors import ConfigError, check_positive, check_range

__all__ = [
    "STATUS_EXCEPTION",
    "STATUS_INVALID_INPUT",
    "Contact",
    "ContactFrames",
    "GrfConfig",
    "GrfProblem",
    "GrfSolution",
    "build_grf_qp",
    "flat_ground_contacts",
    "solve_grf",
    "static_distribution",
]

FloatArray = NDArray[np.float64]

GRAVITY_W: tuple[float, float, float] = (0.0, 0.0, -9.81)
"""Default gravity acceleration in the world frame [m/s²] (points down)."""
_GRAVITY_W = np.array(GRAVITY_W)
_GRAVITY_W.flags.writeable = False

#: ``GrfSolution.status`` when the problem data are not finite (DAQP was not called).
STATUS_INVALID_INPUT = -100
#: ``GrfSolution.status`` when the DAQP call raised.
STATUS_EXCEPTION = -101

_DAQP_STATUS = {
    2: "soft optimal",
    1: "optimal",
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "nonconvex",
    -6: "overdetermined initial active set",
    -7: "time limit",
    -8: "unsupported",
    STATUS_INVALID_INPUT: "non-finite problem data",
    STATUS_EXCEPTION: "solver raised",
}

# Tolerance [N] for accepting a previous solution as fallback (DAQP's primal_tol is 1e-6).
_FALLBACK_TOL = 1e-6


def _positive_tuple(name: str, value: ArrayLike, size: int) -> tuple[float, ...]:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (size,):
        raise ConfigError(f"{name}={value!r} must have {size} entries, got {arr.size}")
    for i in range(size):
        check_positive(f"{name}[{i}]", float(arr[i]))
    return tuple(float(x) for x in arr)


@dataclass(frozen=True)
class GrfConfig:
    """Weights and limits of the GRF QP, eq. (6).

    Attributes:
        mu: Coulomb friction coefficient the QP assumes [-], valid ``0 < mu ≤ 2``. Eq. (6)'s
            square pyramid is inscribed in its cone: ``|f_t1|, |f_t2| ≤ μ/√2 · f_n``, so every
            admitted force has ``|f_t| ≤ μ f_n`` (the paper's pyramid of half-width μ
            circumscribes the cone; pass ``√2·μ`` for it; see
            :class:`~quadarm.control.grf_constraints.FrictionPyramid` for why). Default 0.6 is
            conservative for rubber feet (μ ≈ 0.8–1.0 on concrete or wood).
        f_min: Lower bound on each contact's normal force [N], ``≥ 0``. Default 10 N keeps
            every stance foot loaded, so none is commanded to unload (lift off or slip).
        f_max: Upper bound on each normal force [N], ``> f_min``. Default 1000 N, about the
            full weight of HyQ + HyArm (~100 kg) on one foot: it only guards against outliers.
            ``mu``, ``f_min`` and ``f_max`` are defaults: a :class:`Contact` may set its own.
        alpha: Weight α of the regulariser ``α fᵀ W f`` [-] (both cost terms are in N²).
            Default 1e-4: it makes ``H`` positive definite also with 2 or 3 feet (A rank
            deficient) and picks the minimum-norm force among the many that realise the
            wrench, while its bias on the wrench is ≈ α/λ(AᵀSA) ≈ 1e-4/4 relative (≈ 0.03 N of
            a 1 kN weight).
        wrench_weights: Diagonal of S (6 entries) weighting the rows of ``A f − b``: three
            force rows then three moment rows [-]. Default ``(1, 1, 1, 10, 10, 10)``:
            moment residuals [N·m] are numerically ≈ a lever arm (0.3–0.5 m) smaller than force
            residuals [N] for the same physical error, and tracking the base orientation is
            favoured over the CoM when the wrench cannot be met exactly.
        force_weights: Diagonal of W per force component (x, y, z) [-], applied to every contact:
            ``W = diag(tile(force_weights, c))``. Default (1, 1, 1) (W = I).
    """

    mu: float = 0.6
    f_min: float = 10.0
    f_max: float = 1000.0
    alpha: float = 1e-4
    wrench_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 10.0, 10.0, 10.0)
    force_weights: tuple[float, ...] = (1.0, 1.0, 1.0)
    _s: FloatArray = field(init=False, repr=False, compare=False)
    _w: FloatArray = field(init=False, repr=False, compare=False)
    _reg: dict[int, FloatArray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        mu = float(self.mu)
        if not (0.0 < mu <= 2.0):
            raise ConfigError(f"mu={self.mu!r} is out of range; valid: 0 < mu ≤ 2 (friction, -)")
        check_range("f_min", float(self.f_min), 0.0, math.inf, "N")
        f_max = float(self.f_max)
        if not (self.f_min < f_max < math.inf):
            raise ConfigError(
                f"f_max={self.f_max!r} N is out of range; valid: f_min={self.f_min} N < f_max < inf"
            )
        check_positive("alpha", float(self.alpha))
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "f_min", float(self.f_min))
        object.__setattr__(self, "f_max", f_max)
        object.__setattr__(self, "alpha", float(self.alpha))
        s = _positive_tuple("wrench_weights", self.wrench_weights, 6)
        w = _positive_tuple("force_weights", self.force_weights, 3)
        object.__setattr__(self, "wrench_weights", s)
        object.__setattr__(self, "force_weights", w)
        object.__setattr__(self, "_s", np.array(s))
        object.__setattr__(self, "_w", np.array(w))
        object.__setattr__(self, "_reg", {})

    def _reg_diag(self, n_contacts: int) -> FloatArray:
        """Diagonal ``2αW`` of the regularisation part of H, cached per contact count."""
        d = self._reg.get(n_contacts)
        if d is None:
            d = (2.0 * self.alpha) * np.tile(self._w, n_contacts)
            d.flags.writeable = False
            self._reg[n_contacts] = d
        return d

    @property
    def S(self) -> FloatArray:
        """The 6×6 wrench weight matrix S of eq. (6)."""
        return np.diag(self._s)

    def W(self, n_contacts: int) -> FloatArray:
        """The 3c×3c force weight matrix W of eq. (6) for ``n_contacts`` contacts."""
        return np.diag(np.tile(self._w, n_contacts))


@dataclass(frozen=True, eq=False)
class GrfProblem:
    """One GRF QP: ``min ½ fᵀHf + gᵀf  s.t.  lower ≤ C f ≤ upper`` (eq. 6), plus eq. (5) data.

    ``½ fᵀHf + gᵀf`` equals ``(Af − b)ᵀ S (Af − b) + α fᵀ W f`` up to the constant ``bᵀSb``.
    The rows of C belong to named blocks, :attr:`blocks`: contact ``i`` owns rows
    ``5i … 5i+4`` (its four friction-pyramid rows, then its normal-force row), further blocks
    follow (:mod:`quadarm.control.grf_constraints`). One-sided rows have an infinite bound.

    Attributes:
        H: Hessian ``2(AᵀSA + αW)``, shape (k, k) [-], k = 3c.
        g: Linear term ``−2AᵀSb``, shape (k,) [N].
        C: Constraint matrix, shape (p, k) [-].
        lower, upper: Row bounds, shape (p,) [N or N·m] (±inf on one-sided rows).
        A: Eq. (5) matrix ``[[I … I], [[p_1×] … [p_c×]]]``, shape (6, k) [-, m].
        b: Eq. (5) desired wrench ``[m(ẍ_d − g_W); I_G ω̇_d]``, shape (6,) [N, N·m].
        contacts: The contacts as stacked arrays (names, normals, tangents, limits), W.
        layout: The rows of C per block, by name.
        mass: Total mass m [kg].
        gravity_W: Gravity acceleration, shape (3,) [m/s²], W.
        config: The configuration the problem was built with.
        finite: Whether H and g are finite; :func:`solve_grf` falls back when not.
    """

    H: FloatArray
    g: FloatArray
    C: FloatArray
    lower: FloatArray
    upper: FloatArray
    A: FloatArray
    b: FloatArray
    contacts: ContactFrames
    layout: RowLayout
    mass: float
    gravity_W: FloatArray
    config: GrfConfig
    finite: bool

    @property
    def n_contacts(self) -> int:
        """Number of contacts c."""
        return self.contacts.n

    @property
    def normals_W(self) -> FloatArray:
        """Unit normal per contact, shape (c, 3), W."""
        return self.contacts.normals_W

    @property
    def tangents_W(self) -> FloatArray:
        """Tangents ``(t1, t2)`` per contact, shape (c, 2, 3), W."""
        return self.contacts.tangents_W

    @property
    def blocks(self) -> tuple[tuple[str, NDArray[np.intp]], ...]:
        """(block name, indices of its rows in C), in stacking order."""
        return tuple(zip(self.layout.names, self.layout.rows, strict=True))

    def margins(self, forces: ArrayLike) -> dict[str, float]:
        """Per block name, its margin at ``forces`` (c, 3) [N]: the smallest slack of its rows,
        in the block's unit (N for the friction pyramid and the normal-force bounds, N·m for
        torque limits); ≥ 0 ⇔ the block holds."""
        r = self.C @ np.asarray(forces, dtype=np.float64).reshape(-1)
        return self.layout.margins(r, self.lower, self.upper)


@dataclass(frozen=True, eq=False)
class GrfSolution:
    """Result of :func:`solve_grf`.

    Attributes:
        forces: GRF per contact, on the robot, shape (c, 3) [N], W.
        status: DAQP exit flag (1 optimal; < 0 failure, see DAQP docs), or
            :data:`STATUS_INVALID_INPUT` / :data:`STATUS_EXCEPTION`.
        ok: True when DAQP reported an optimum and the solution is finite.
        solve_time_s: Wall time of the solve, fallback included [s].
        margins: Per constraint block name, its margin at ``forces`` (:meth:`GrfProblem.margins`).
        fallback_used: True when ``forces`` is the fallback, not DAQP's optimum.
        residual: ``‖A f − b‖₂`` [mixed N and N·m, unweighted].
        wrench_error: ``A f − b``, shape (6,) [N, N·m].
        duals: DAQP's multipliers λ, shape (p,), with ``H f + g + Cᵀλ = 0``, ``λ_j > 0`` on an
            active upper bound, ``λ_j < 0`` on an active lower bound; zeros on fallback.
        message: Human-readable status.
    """

    forces: FloatArray
    status: int
    ok: bool
    solve_time_s: float
    margins: dict[str, float]
    fallback_used: bool
    residual: float
    wrench_error: FloatArray
    duals: FloatArray
    message: str

    @property
    def min_cone_margin(self) -> float:
        """``min_i min_t (μ_i n·f_i − |t·f_i|)`` over contacts and both tangents [N]: the
        friction pyramid's margin (≥ 0 ⇔ every force inside its pyramid), whatever other blocks
        the problem has. Logged as ``cone_margin_N``."""
        return self.margins[FrictionPyramid.name]

    @property
    def min_normal_margin(self) -> float:
        """``min_i min(n·f_i − f_min,i, f_max,i − n·f_i)`` [N]: the normal-force bounds' margin
        (≥ 0 ⇔ within bounds)."""
        return self.margins[NormalForceBounds.name]

    @property
    def margin(self) -> float:
        """Smallest margin over all blocks [N or N·m]; ≥ 0 ⇔ every constraint holds."""
        return min(self.margins.values())


# --------------------------------------------------------------------------------------------


@lru_cache(maxsize=8)
def _a_template(n: int) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray]:
    """A with the ``[I … I]`` rows filled and zero moment rows (copied per call), plus the
    scatter map ``A.flat[dst] = sign * p.flat[src]`` that writes the ``[p_i×]`` blocks."""
    k = 3 * n
    A = np.zeros((6, k))
    A[:3] = np.tile(np.eye(3), n)
    # [p×] = [[0, −z, y], [z, 0, −x], [−y, x, 0]]: (row, col, component of p, sign).
    pattern = (
        (0, 1, 2, -1.0),
        (0, 2, 1, 1.0),
        (1, 0, 2, 1.0),
        (1, 2, 0, -1.0),
        (2, 0, 1, -1.0),
        (2, 1, 0, 1.0),
    )
    idx = np.arange(n)
    dst = np.concatenate([(3 + r) * k + 3 * idx + col for r, col, _, _ in pattern])
    src = np.concatenate([3 * idx + comp for _, _, comp, _ in pattern])
    sign = np.concatenate([np.full(n, sg) for _, _, _, sg in pattern])
    return A, dst, src, sign


def build_grf_qp(
    contacts: Sequence[Contact] | ContactFrames,
    com_W: ArrayLike,
    mass: float,
    I_G_W: ArrayLike,
    xdd_com_des: ArrayLike,
    wd_base_des: ArrayLike,
    config: GrfConfig,
    gravity: ArrayLike = GRAVITY_W,
    blocks: Sequence[ConstraintBlock] = (),
) -> GrfProblem:
    """Build the GRF QP of eqs. (5)–(6) for ``c ≥ 1`` contacts (2–4 stance feet in practice).

    Eq. (6)'s friction pyramid and normal-force bounds apply to every contact; ``blocks`` adds
    further constraint blocks after them, e.g.
    ``LegTorqueLimits(tau_bias, tau_max)`` to keep the stance legs' torques (eq. 7 plus a bias)
    within limits. On flat ground with the configuration's μ and bounds on every contact the
    eq. (6) rows are cached per configuration and contact count.

    Args:
        contacts: The contacts, in the order of the force vector: :class:`Contact` objects,
            or frames stacked already (:func:`~quadarm.control.contacts.flat_ground_contacts`,
            the per-tick path; their μ and bounds must be this ``config``'s).
        com_W: Whole-body CoM, shape (3,) [m], W; eq. (2)'s lever arms are ``position_W − com_W``.
        mass: Total robot mass m [kg].
        I_G_W: Centroidal rotational inertia, shape (3, 3) [kg·m²], W.
        xdd_com_des: Desired CoM acceleration, shape (3,) [m/s²], W (eq. 3).
        wd_base_des: Desired base angular acceleration, shape (3,) [rad/s²], W (eq. 4).
        config: Weights and default limits.
        gravity: Gravity acceleration ``g_W``, shape (3,) [m/s²], W; default (0, 0, −9.81).
        blocks: Constraint blocks beyond eq. (6), stacked in this order; names must be unique.

    Returns:
        The problem; solve it with :func:`solve_grf`.

    Raises:
        ConfigError: On no contacts, wrong shapes, a non-positive mass, or a block whose data do
            not fit the contacts.
    """
    check_positive("mass", float(mass), "kg")
    if isinstance(contacts, ContactFrames):
        frames = contacts
        if frames.defaults != (config.mu, config.f_min, config.f_max):
            raise ConfigError(
                f"contacts were stacked with (mu, f_min, f_max)={frames.defaults}; valid: the "
                f"config's {(config.mu, config.f_min, config.f_max)}"
            )
    else:
        frames = stack_contacts(contacts, config)
    c = frames.n
    g_W = _GRAVITY_W if gravity is GRAVITY_W else np.asarray(gravity, dtype=np.float64)

    # Non-finite inputs must not warn here: solve_grf reports them and falls back.
    with np.errstate(invalid="ignore", over="ignore"):
        # Eq. (5): A = [[I … I], [[p_1×] … [p_c×]]].
        A0, dst, src, sign = _a_template(c)
        A = A0.copy()
        p_com = frames.positions_W - np.asarray(com_W, dtype=np.float64)  # eq. (2)'s p_com,i
        A.flat[dst] = sign * p_com.reshape(-1)[src]
        # b = [m(ẍ_d − g_W); I_G ω̇_d] (eqs. 1, 2 with g_W pointing down).
        b = np.empty(6)
        b[:3] = mass * (np.asarray(xdd_com_des, dtype=np.float64) - g_W)
        b[3:] = np.asarray(I_G_W, dtype=np.float64) @ np.asarray(wd_base_des, dtype=np.float64)

        # Eq. (6): (Af − b)ᵀS(Af − b) + α fᵀWf = ½ fᵀHf + gᵀf + const.
        s = config._s
        SA = s[:, None] * A
        H = A.T @ SA
        H += H.T  # 2 AᵀSA, exactly symmetric
        H.flat[:: 3 * c + 1] += config._reg_diag(c)
        g = -2.0 * (SA.T @ b)
        finite = math.isfinite(float(H.sum()) + float(g.sum()))  # any NaN/inf shows in the sums

    C, lower, upper, layout = assemble(frames, blocks)
    return GrfProblem(
        H=H,
        g=g,
        C=C,
        lower=lower,
        upper=upper,
        A=A,
        b=b,
        contacts=frames,
        layout=layout,
        mass=float(mass),
        gravity_W=g_W,
        config=config,
        finite=finite,
    )


def static_distribution(problem: GrfProblem) -> FloatArray:
    """Weight shared equally over the contacts along their normals, clipped to their bounds.

    ``f_i = clip(m‖g‖/c, f_min,i, f_max,i) n_i`` [N], shape (c, 3). A pure normal force within
    the normal-force bounds satisfies eq. (6)'s blocks (friction pyramid and normal-force
    bounds); further blocks such as torque limits are not guaranteed.
    """
    frames = problem.contacts
    weight = problem.mass * float(np.linalg.norm(problem.gravity_W))
    share = weight / frames.n if math.isfinite(weight) else frames.f_min
    f_n = np.minimum(np.maximum(share, frames.f_min), frames.f_max)
    out: FloatArray = f_n[:, None] * frames.normals_W
    return out


def solve_grf(problem: GrfProblem, previous: GrfSolution | None = None) -> GrfSolution:
    """Solve the GRF QP with DAQP; never raises on solver failure.

    Fallback (``fallback_used=True``, ``ok=False``), used when DAQP does not report an optimum
    (infeasible, iteration limit, …), when the data are not finite, or when the call raises:

    1. ``previous.forces`` if ``previous`` is given, has the same contact count, is finite and
       satisfies every constraint block of this problem (to 1e-6 N or N·m);
    2. otherwise :func:`static_distribution` (the weight shared equally, along the normals,
       clipped to ``[f_min, f_max]``), which satisfies eq. (6)'s blocks by construction.

    ``previous`` is not used to warm-start DAQP: on this 12-variable problem a primal start
    made DAQP slower (setup cost), not faster.

    Args:
        problem: From :func:`build_grf_qp`.
        previous: The last control tick's solution, if any.

    Returns:
        The solution with diagnostics.
    """
    t0 = time.perf_counter()
    x: FloatArray | None = None
    if not problem.finite:  # NaN/inf in H or g (DAQP would report "optimal")
        status = STATUS_INVALID_INPUT
    else:
        try:
            x_raw, _fval, exitflag, info = daqp.solve(
                problem.H, problem.g, problem.C, problem.upper, problem.lower
            )
            status = int(exitflag)
            if status in (1, 2) and math.isfinite(float(x_raw.sum())):
                x = x_raw
        except Exception:  # a 1 kHz loop must never die in the solver
            status = STATUS_EXCEPTION
    if x is None:
        with np.errstate(all="ignore"):  # NaN/inf data take the fallback path, silently
            return _fallback(problem, previous, status, t0)
    wrench_error = problem.A @ x - problem.b
    return GrfSolution(
        forces=x.reshape(-1, 3),
        status=status,
        ok=True,
        solve_time_s=time.perf_counter() - t0,
        margins=problem.layout.margins(problem.C @ x, problem.lower, problem.upper),
        fallback_used=False,
        residual=math.sqrt(float(wrench_error @ wrench_error)),
        wrench_error=wrench_error,
        duals=np.asarray(info["lam"], dtype=np.float64),
        message=_DAQP_STATUS.get(status, f"daqp exit flag {status}"),
    )


def _fallback(
    problem: GrfProblem, previous: GrfSolution | None, status: int, t0: float
) -> GrfSolution:
    """:func:`solve_grf`'s fallback solution after DAQP gave none (``status``)."""
    message = _DAQP_STATUS.get(status, f"daqp exit flag {status}")
    forces = None
    if (
        previous is not None
        and previous.forces.shape == (problem.n_contacts, 3)
        and np.isfinite(previous.forces).all()
    ):
        margins = problem.margins(previous.forces)
        if min(margins.values()) >= -_FALLBACK_TOL:
            forces = previous.forces.copy()
            message += "; fallback: previous solution"
    if forces is None:
        forces = static_distribution(problem)
        margins = problem.margins(forces)
        message += "; fallback: static weight distribution"
    wrench_error = problem.A @ forces.reshape(-1) - problem.b
    return GrfSolution(
        forces=forces,
        status=status,
        ok=False,
        solve_time_s=time.perf_counter() - t0,
        margins=margins,
        fallback_used=True,
        residual=math.sqrt(float(wrench_error @ wrench_error)),
        wrench_error=wrench_error,
        duals=np.zeros(problem.C.shape[0]),
        message=message,
    )
