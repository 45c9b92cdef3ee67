"""Ground-reaction-force (GRF) distribution as a QP (paper Section IV-C, eqs. 1–2, 5–6).

Building the problem is kept apart from solving it:

* :func:`build_grf_qp` writes eq. (5) ``A f = b`` and the QP of eq. (6) in the solver form
  ``min ½ fᵀ H f + gᵀ f  s.t.  lower ≤ C f ≤ upper``;
* :func:`solve_grf` solves it with DAQP and **never raises**: on any solver failure it returns a
  documented fallback (:func:`solve_grf` docstring) with ``fallback_used=True``.

Conventions: ``f_i`` [N] is the force the ground exerts **on the robot** at stance foot ``i``,
world frame W, stacked ``f = (f_1, …, f_c)`` with ``k = 3c`` entries. Feet are point contacts
(no contact moments). Newton–Euler about the CoM with ``g_W = (0, 0, −9.81)`` m/s²:

* eq. (1): ``Σ f_i = m (ẍ_com − g_W)`` — the paper writes ``m(ẍ + g)`` with ``g`` the
  *upward* gravity-acceleration vector; written with ``g_W`` pointing down this is the same;
* eq. (2): ``Σ p_com,i × f_i ≈ I_G ω̇_b`` (the ``İ_G ω`` term is neglected, as in the paper).

Constraints per foot (square friction pyramid, eq. 6; ``n`` the ground normal, ``t1, t2`` two
tangents, flat ground by default: ``n = z``, ``t1 = x``, ``t2 = y``):

* ``|t1·f| ≤ μ n·f`` and ``|t2·f| ≤ μ n·f`` as four one-sided rows
  ``(t − μn)·f ≤ 0`` and ``(t + μn)·f ≥ 0``;
* ``f_min ≤ n·f ≤ f_max``.

The constraint set is never empty (``f = f_min n`` satisfies it), so for well-formed inputs the
QP is always feasible; a wrench that the feet cannot produce only leaves a residual in
``‖A f − b‖_S``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache

import daqp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from quadarm.errors import ConfigError, check_positive, check_range

__all__ = [
    "STATUS_EXCEPTION",
    "STATUS_INVALID_INPUT",
    "GrfConfig",
    "GrfProblem",
    "GrfSolution",
    "build_grf_qp",
    "solve_grf",
    "static_distribution",
]

FloatArray = NDArray[np.float64]

GRAVITY_W: tuple[float, float, float] = (0.0, 0.0, -9.81)
"""Default gravity acceleration in the world frame [m/s²] (points down)."""

#: Rows of C per stance foot: 4 friction-pyramid rows + 1 normal-force row.
ROWS_PER_FOOT = 5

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
        mu: Friction coefficient of the square pyramid [-], valid ``0 < mu ≤ 2``. Note the
            pyramid ``|f_t1|, |f_t2| ≤ μ f_n`` (as in the paper) *circumscribes* the Coulomb
            cone of coefficient μ: along the diagonals it admits up to √2·μ. Default 0.6 is
            conservative for rubber feet (μ ≈ 0.8–1.0 on concrete/wood), so even the corners
            (0.85) stay plausible; pass ``mu/√2`` for a strictly inner approximation.
        f_min: Lower bound on each stance foot's normal force [N], ``≥ 0``. Default 10 N keeps
            every stance foot loaded, so none is commanded to unload (lift off or slip).
        f_max: Upper bound on each normal force [N], ``> f_min``. Default 1000 N, about the
            full weight of HyQ + HyArm (~100 kg) on one foot: it only guards against outliers.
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
        force_weights: Diagonal of W per force component (x, y, z) [-], applied to every foot:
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

    def _reg_diag(self, n_feet: int) -> FloatArray:
        """Diagonal ``2αW`` of the regularisation part of H, cached per foot count."""
        d = self._reg.get(n_feet)
        if d is None:
            d = (2.0 * self.alpha) * np.tile(self._w, n_feet)
            d.flags.writeable = False
            self._reg[n_feet] = d
        return d

    @property
    def S(self) -> FloatArray:
        """The 6×6 wrench weight matrix S of eq. (6)."""
        return np.diag(self._s)

    def W(self, n_feet: int) -> FloatArray:
        """The 3c×3c force weight matrix W of eq. (6) for ``n_feet`` stance feet."""
        return np.diag(np.tile(self._w, n_feet))


@dataclass(frozen=True, eq=False)
class GrfProblem:
    """One GRF QP: ``min ½ fᵀHf + gᵀf  s.t.  lower ≤ C f ≤ upper`` (eq. 6), plus eq. (5) data.

    ``½ fᵀHf + gᵀf`` equals ``(Af − b)ᵀ S (Af − b) + α fᵀ W f`` up to the constant ``bᵀSb``.
    Rows of C come in blocks of 5 per foot (foot ``i`` owns rows ``5i … 5i+4``): the two ``t1``
    pyramid rows, the two ``t2`` pyramid rows, then the normal-force row. One-sided rows have an
    infinite bound.

    Attributes:
        H: Hessian ``2(AᵀSA + αW)``, shape (k, k) [-], k = 3c.
        g: Linear term ``−2AᵀSb``, shape (k,) [N].
        C: Constraint matrix, shape (5c, k) [-].
        lower, upper: Row bounds, shape (5c,) [N] (±inf on one-sided rows).
        A: Eq. (5) matrix ``[[I … I], [[p_1×] … [p_c×]]]``, shape (6, k) [-, m].
        b: Eq. (5) desired wrench ``[m(ẍ_d − g_W); I_G ω̇_d]``, shape (6,) [N, N·m].
        n_feet: Number of stance feet c.
        normals_W: Unit ground normal per foot, shape (c, 3), W.
        tangents_W: Tangents ``(t1, t2)`` per foot, shape (c, 2, 3), W.
        mass: Total mass m [kg].
        gravity_W: Gravity acceleration, shape (3,) [m/s²], W.
        config: The configuration the problem was built with.
    """

    H: FloatArray
    g: FloatArray
    C: FloatArray
    lower: FloatArray
    upper: FloatArray
    A: FloatArray
    b: FloatArray
    n_feet: int
    normals_W: FloatArray
    tangents_W: FloatArray
    mass: float
    gravity_W: FloatArray
    config: GrfConfig


@dataclass(frozen=True, eq=False)
class GrfSolution:
    """Result of :func:`solve_grf`.

    Attributes:
        forces: GRF per stance foot, on the robot, shape (c, 3) [N], W.
        status: DAQP exit flag (1 optimal; < 0 failure, see DAQP docs), or
            :data:`STATUS_INVALID_INPUT` / :data:`STATUS_EXCEPTION`.
        ok: True when DAQP reported an optimum and the solution is finite.
        solve_time_s: Wall time of the solve, fallback included [s].
        min_cone_margin: ``min_i min(μ n·f_i − |t1·f_i|, μ n·f_i − |t2·f_i|)`` [N]: the
            smallest slack of the friction-pyramid rows over the feet (≥ 0 ⇔ inside the pyramid).
        min_normal_margin: ``min_i min(n·f_i − f_min, f_max − n·f_i)`` [N]: smallest slack of the
            normal-force bounds (≥ 0 ⇔ within bounds).
        fallback_used: True when ``forces`` is the fallback, not DAQP's optimum.
        residual: ``‖A f − b‖₂`` [mixed N and N·m, unweighted].
        wrench_error: ``A f − b``, shape (6,) [N, N·m].
        duals: DAQP's multipliers λ, shape (5c,), with ``H f + g + Cᵀλ = 0``, ``λ_j > 0`` on an
            active upper bound, ``λ_j < 0`` on an active lower bound; zeros on fallback.
        message: Human-readable status.
    """

    forces: FloatArray
    status: int
    ok: bool
    solve_time_s: float
    min_cone_margin: float
    min_normal_margin: float
    fallback_used: bool
    residual: float
    wrench_error: FloatArray
    duals: FloatArray
    message: str

    @property
    def margin(self) -> float:
        """``min(min_cone_margin, min_normal_margin)`` [N]; ≥ 0 ⇔ every constraint holds."""
        return min(self.min_cone_margin, self.min_normal_margin)


# --------------------------------------------------------------------------------------------
# Cached, per-(config, foot count) constant data for the flat-ground case.


@lru_cache(maxsize=64)
def _flat_ground_constraints(
    mu: float, f_min: float, f_max: float, n_feet: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """C, lower, upper for flat ground (n = z); callers copy them (DAQP needs writeable arrays)."""
    return _constraints(mu, f_min, f_max, *_flat_frames(n_feet))


def _constraints(
    mu: float, f_min: float, f_max: float, normals: FloatArray, tangents: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Pyramid + normal-force rows (module docstring), block-diagonal over feet."""
    c = normals.shape[0]
    t1, t2 = tangents[:, 0], tangents[:, 1]
    rows = np.stack(
        (t1 - mu * normals, t1 + mu * normals, t2 - mu * normals, t2 + mu * normals, normals),
        axis=1,
    )  # (c, 5, 3)
    C = np.zeros((c, ROWS_PER_FOOT, c, 3))
    idx = np.arange(c)
    C[idx, :, idx, :] = rows
    lower_foot = np.array([-math.inf, 0.0, -math.inf, 0.0, f_min])
    upper_foot = np.array([0.0, math.inf, 0.0, math.inf, f_max])
    return (
        C.reshape(ROWS_PER_FOOT * c, 3 * c),
        np.tile(lower_foot, c),
        np.tile(upper_foot, c),
    )


@lru_cache(maxsize=8)
def _flat_frames(n_feet: int) -> tuple[FloatArray, FloatArray]:
    normals = np.tile(np.array([0.0, 0.0, 1.0]), (n_feet, 1))
    tangents = np.tile(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), (n_feet, 1, 1))
    normals.flags.writeable = False
    tangents.flags.writeable = False
    return normals, tangents


@lru_cache(maxsize=8)
def _a_template(n_feet: int) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray]:
    """A with the ``[I … I]`` rows filled and zero moment rows (copied per call), plus the
    scatter map ``A.flat[dst] = sign * p.flat[src]`` that writes the ``[p_i×]`` blocks."""
    k = 3 * n_feet
    A = np.zeros((6, k))
    A[:3] = np.tile(np.eye(3), n_feet)
    # [p×] = [[0, −z, y], [z, 0, −x], [−y, x, 0]]: (row, col, component of p, sign).
    pattern = (
        (0, 1, 2, -1.0),
        (0, 2, 1, 1.0),
        (1, 0, 2, 1.0),
        (1, 2, 0, -1.0),
        (2, 0, 1, -1.0),
        (2, 1, 0, 1.0),
    )
    feet = np.arange(n_feet)
    dst = np.concatenate([(3 + r) * k + 3 * feet + col for r, col, _, _ in pattern])
    src = np.concatenate([3 * feet + comp for _, _, comp, _ in pattern])
    sign = np.concatenate([np.full(n_feet, sg) for _, _, _, sg in pattern])
    return A, dst, src, sign


def _frames_from_normals(normals_W: ArrayLike, n_feet: int) -> tuple[FloatArray, FloatArray]:
    n = np.array(normals_W, dtype=np.float64).reshape(-1, 3)
    if n.shape != (n_feet, 3):
        raise ConfigError(f"normals_W must have shape ({n_feet}, 3), got {np.shape(normals_W)}")
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    if not np.all(norm > 1e-9):
        raise ConfigError("normals_W: every ground normal must be a non-zero vector")
    n = n / norm
    # t1 = normalise(e_y × n) (= x for n = z); (−e_z) × n when n is nearly parallel to e_y.
    ref = np.where(np.abs(n[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[0.0, 0.0, -1.0]])
    t1 = np.cross(ref, n)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    return n, np.stack((t1, t2), axis=1)


def build_grf_qp(
    p_com_to_feet_W: ArrayLike,
    mass: float,
    I_G_W: ArrayLike,
    xdd_com_des: ArrayLike,
    wd_base_des: ArrayLike,
    config: GrfConfig,
    gravity: ArrayLike = GRAVITY_W,
    normals_W: ArrayLike | None = None,
    joint_limits: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None,
) -> GrfProblem:
    """Build the GRF QP of eqs. (5)–(6) for ``c`` stance feet (1 ≤ c; 2–4 in practice).

    With ``joint_limits = (J_legs, tau_bias, tau_max)`` the QP also keeps each stance leg's
    joint torques ``τ = tau_bias − J_legᵀ f`` (eq. 7 plus a bias such as the leg's gravity)
    within ``±tau_max``: 3 two-sided rows per foot, appended after the 5 rows per foot of the
    friction and normal-force constraints. ``J_legs`` is (c, 3, 3): foot-position Jacobian of
    each stance leg with respect to its own joints (world-aligned rows); ``tau_bias`` and
    ``tau_max`` are (c, 3) [N·m]. Not in the paper: it lets the optimizer trade the wrench's
    accuracy for torques the actuators can produce.

    Args:
        p_com_to_feet_W: Vectors from the CoM to each stance foot, shape (c, 3) [m], W.
        mass: Total robot mass m [kg].
        I_G_W: Centroidal rotational inertia, shape (3, 3) [kg·m²], W.
        xdd_com_des: Desired CoM acceleration, shape (3,) [m/s²], W (eq. 3).
        wd_base_des: Desired base angular acceleration, shape (3,) [rad/s²], W (eq. 4).
        config: Weights and limits.
        gravity: Gravity acceleration ``g_W``, shape (3,) [m/s²], W; default (0, 0, −9.81).
        normals_W: Optional unit ground normal per foot, shape (c, 3), W; default ``z`` for all
            (flat ground; the constraint rows are then cached per configuration and foot count).

    Returns:
        The problem; solve it with :func:`solve_grf`.

    Raises:
        ConfigError: On wrong shapes, ``c = 0`` or a non-positive mass.
    """
    p = np.asarray(p_com_to_feet_W, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 1:
        raise ConfigError(f"p_com_to_feet_W must have shape (c, 3) with c ≥ 1, got {p.shape}")
    check_positive("mass", float(mass), "kg")
    c = p.shape[0]
    g_W = np.asarray(gravity, dtype=np.float64)

    # Non-finite inputs must not warn here: solve_grf reports them and falls back.
    with np.errstate(invalid="ignore", over="ignore"):
        # Eq. (5): A = [[I … I], [[p_1×] … [p_c×]]].
        A0, dst, src, sign = _a_template(c)
        A = A0.copy()
        A.flat[dst] = sign * p.reshape(-1)[src]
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

    if normals_W is None:
        C0, lo0, up0 = _flat_ground_constraints(config.mu, config.f_min, config.f_max, c)
        C, lower, upper = C0.copy(), lo0.copy(), up0.copy()
        normals, tangents = _flat_frames(c)
    else:
        normals, tangents = _frames_from_normals(normals_W, c)
        C, lower, upper = _constraints(config.mu, config.f_min, config.f_max, normals, tangents)
    if joint_limits is not None:
        C, lower, upper = _with_joint_limits(C, lower, upper, c, joint_limits)
    return GrfProblem(
        H=H,
        g=g,
        C=C,
        lower=lower,
        upper=upper,
        A=A,
        b=b,
        n_feet=c,
        normals_W=normals,
        tangents_W=tangents,
        mass=float(mass),
        gravity_W=g_W,
        config=config,
    )


def _with_joint_limits(
    C: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    c: int,
    joint_limits: tuple[ArrayLike, ArrayLike, ArrayLike],
) -> tuple[FloatArray, FloatArray, FloatArray]:
    J = np.asarray(joint_limits[0], dtype=np.float64)
    bias = np.asarray(joint_limits[1], dtype=np.float64)
    tmax = np.asarray(joint_limits[2], dtype=np.float64)
    if J.shape != (c, 3, 3) or bias.shape != (c, 3) or tmax.shape != (c, 3):
        raise ConfigError(
            f"joint_limits must be shapes (c,3,3), (c,3), (c,3) with c={c}; got "
            f"{J.shape}, {bias.shape}, {tmax.shape}"
        )
    rows = np.zeros((3 * c, 3 * c))
    for i in range(c):
        rows[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = -J[i].T  # τ − bias = −Jᵀ f
    lo = (-tmax - bias).ravel()
    up = (tmax - bias).ravel()
    return np.vstack([C, rows]), np.concatenate([lower, lo]), np.concatenate([upper, up])


def static_distribution(problem: GrfProblem) -> FloatArray:
    """Weight shared equally over the stance feet along each ground normal, clipped to bounds.

    ``f_i = clip(m‖g‖/c, f_min, f_max) n_i`` [N], shape (c, 3). A pure normal force inside the
    normal-force bounds always satisfies every constraint of the problem's configuration.
    """
    cfg = problem.config
    weight = problem.mass * float(np.linalg.norm(problem.gravity_W))
    share = weight / problem.n_feet if math.isfinite(weight) else cfg.f_min
    f_n = min(max(share, cfg.f_min), cfg.f_max)
    out: FloatArray = f_n * np.asarray(problem.normals_W)
    return out


def _margins(problem: GrfProblem, forces: FloatArray) -> tuple[float, float]:
    """(min_cone_margin, min_normal_margin) [N] of ``forces`` (c, 3); see GrfSolution.

    Read off the constraint rows: per foot ``r = (t1−μn, t1+μn, t2−μn, t2+μn, n)·f`` and
    ``μ n·f − |t·f| = min(−(t−μn)·f, (t+μn)·f)``. (Plain-float min/max over ≤ 20 values is
    several times faster than numpy reductions here.)
    """
    cfg = problem.config
    r = (problem.C @ forces.reshape(-1)).tolist()
    cone = min(-max(r[0::5]), min(r[1::5]), -max(r[2::5]), min(r[3::5]))
    fn = r[4::5]
    normal = min(min(fn) - cfg.f_min, cfg.f_max - max(fn))
    return float(cone), float(normal)


def solve_grf(problem: GrfProblem, previous: GrfSolution | None = None) -> GrfSolution:
    """Solve the GRF QP with DAQP; never raises on solver failure.

    Fallback (``fallback_used=True``, ``ok=False``), used when DAQP does not report an optimum
    (infeasible, iteration limit, …), when the data are not finite, or when the call raises:

    1. ``previous.forces`` if ``previous`` is given, has the same foot count, is finite and
       satisfies this problem's friction and normal-force limits (to 1e-6 N);
    2. otherwise :func:`static_distribution` (the weight shared equally, along the normals,
       clipped to ``[f_min, f_max]``), which satisfies every constraint by construction.

    ``previous`` is not used to warm-start DAQP: on this 12-variable problem a primal start
    made DAQP slower (setup cost), not faster.

    Args:
        problem: From :func:`build_grf_qp`.
        previous: The last control tick's solution, if any.

    Returns:
        The solution with diagnostics.
    """
    t0 = time.perf_counter()
    with np.errstate(all="ignore"):  # NaN/inf data take the fallback path, silently
        return _solve(problem, previous, t0)


def _solve(problem: GrfProblem, previous: GrfSolution | None, t0: float) -> GrfSolution:
    c = problem.n_feet
    p = problem.C.shape[0]
    x: FloatArray | None = None
    duals: FloatArray | None = None
    same_size = previous is not None and previous.forces.shape == (c, 3)
    # NaN/inf anywhere in H or g propagates into the sums (DAQP would report "optimal").
    if not math.isfinite(float(problem.H.sum()) + float(problem.g.sum())):
        status = STATUS_INVALID_INPUT
    else:
        try:
            x_raw, _fval, exitflag, info = daqp.solve(
                problem.H, problem.g, problem.C, problem.upper, problem.lower
            )
            status = int(exitflag)
            if status in (1, 2) and math.isfinite(float(x_raw.sum())):
                x = np.asarray(x_raw, dtype=np.float64)
                duals = np.asarray(info["lam"], dtype=np.float64)
        except Exception:  # a 1 kHz loop must never die in the solver
            status = STATUS_EXCEPTION

    message = _DAQP_STATUS.get(status, f"daqp exit flag {status}")
    fallback_used = x is None
    if x is None:
        forces = None
        if same_size and previous is not None and np.isfinite(previous.forces).all():
            cone, normal = _margins(problem, previous.forces)
            if min(cone, normal) >= -_FALLBACK_TOL:
                forces = previous.forces.copy()
                message += "; fallback: previous solution"
        if forces is None:
            forces = static_distribution(problem)
            message += "; fallback: static weight distribution"
        duals = np.zeros(p)
    else:
        forces = x.reshape(c, 3)
    assert duals is not None
    wrench_error = problem.A @ forces.reshape(-1) - problem.b
    cone, normal = _margins(problem, forces)
    return GrfSolution(
        forces=forces,
        status=status,
        ok=not fallback_used,
        solve_time_s=time.perf_counter() - t0,
        min_cone_margin=cone,
        min_normal_margin=normal,
        fallback_used=fallback_used,
        residual=math.sqrt(float(wrench_error @ wrench_error)),
        wrench_error=wrench_error,
        duals=duals,
        message=message,
    )
