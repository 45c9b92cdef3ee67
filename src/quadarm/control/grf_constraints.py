"""Named constraint blocks of the GRF QP (eq. 6's ``d ≤ C f ≤ d̄``) and how they are stacked.

Every block is *per contact*: each of its rows involves one contact's force ``f_i`` only, so a
block gives, for contact ``i``, ``m`` rows ``lower[i] ≤ coef[i] · f_i ≤ upper[i]`` with
``coef`` (c, m, 3) (:meth:`ConstraintBlock.rows`). Rows are scaled so that a row's slack
``min(C_j f − lower_j, upper_j − C_j f)`` is a physical margin in the block's unit, and the
block's margin is the smallest slack of its rows (≥ 0 ⇔ the block holds):

* :class:`FrictionPyramid` (eq. 6 a): ``|t1·f_i| ≤ μ̃_i n·f_i``, ``|t2·f_i| ≤ μ̃_i n·f_i`` with
  ``μ̃_i = μ_i/√2`` (the pyramid inscribed in the Coulomb cone of μ_i) as four one-sided rows
  ``(t − μ̃n)·f ≤ 0``, ``(t + μ̃n)·f ≥ 0``; margin ``min_i min_t (μ̃_i n·f_i − |t·f_i|)`` [N];
* :class:`NormalForceBounds` (eq. 6 b): ``f_min,i ≤ n·f_i ≤ f_max,i``; margin
  ``min_i min(n·f_i − f_min,i, f_max,i − n·f_i)`` [N];
* :class:`LegTorqueLimits` (not in the paper): the joint torques of eq. (7) plus a bias,
  ``τ_i = τ_bias,i − J_iᵀ f_i``, within ``±τ_max,i``; margin ``min_i min_j (τ_max − |τ|)`` [N·m];
* :class:`ArmTorqueLimits` (not in the paper): the same rows for a hand contact and the arm
  joints that carry it (eq. 7's analogue for the arm, ``τ_arm = τ_bias − J_handᵀ f_hand``).

A block constrains every contact, or only the contacts it names by index
(:attr:`ConstraintBlock.contacts`): with a hand among the stance feet the leg torque rows cover
the feet and the arm torque rows the hand, each with its own Jacobian width.

Stacking (:func:`assemble`): the rows of eq. (6) come first, contact by contact — contact ``i``
owns rows ``5i … 5i+4``: its four pyramid rows, then its normal-force row (the paper's ``C``) —
then every further block's rows, contact by contact (its own contacts only). :class:`RowLayout`
records which rows of ``C`` belong to which block, by name.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from quadarm.control.contacts import ContactFrames, flat_ground_contacts
from quadarm.errors import ConfigError

__all__ = [
    "PYRAMID_HALF_WIDTH",
    "ArmTorqueLimits",
    "BlockRows",
    "ConstraintBlock",
    "FrictionPyramid",
    "JointTorqueLimits",
    "LegTorqueLimits",
    "NormalForceBounds",
    "RowLayout",
    "assemble",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


class BlockRows(NamedTuple):
    """One block's rows per contact: ``lower[i, j] ≤ coef[i, j] · f_i ≤ upper[i, j]``.

    Attributes:
        coef: Shape (c, m, 3) [-]; lower, upper: shape (c, m), in the block's unit (±inf on
            one-sided rows).
    """

    coef: FloatArray
    lower: FloatArray
    upper: FloatArray


class ConstraintBlock:
    """A named group of per-contact constraint rows; subclasses set ``name`` and ``unit``.

    :attr:`contacts` is ``None`` (the block constrains every contact) or the indices of the
    contacts it constrains, ascending; :meth:`rows` then gives rows for those only.
    """

    __slots__ = ()
    name: ClassVar[str]
    unit: ClassVar[str]

    @property
    def contacts(self) -> tuple[int, ...] | None:
        """Indices of the contacts this block constrains (``None``: all)."""
        return None

    def rows(self, frames: ContactFrames) -> BlockRows:
        """The block's rows for its contacts of ``frames`` (see :class:`BlockRows`)."""
        raise NotImplementedError


#: Half-width of the square pyramid per unit μ: 1/√2 inscribes it in the Coulomb cone.
PYRAMID_HALF_WIDTH = 1.0 / math.sqrt(2.0)


class FrictionPyramid(ConstraintBlock):
    """Square friction pyramid per contact, eq. (6) a); margin in N (module docstring).

    The pyramid is *inscribed* in the Coulomb cone of the contact's μ: half-width μ/√2 along
    each tangent, so every force it admits has ``|f_t| ≤ μ f_n``. The paper writes the pyramid
    with half-width μ, which circumscribes the cone (its corners admit √2·μ); with μ = 0.6 the
    crawl's QP sat on those corners in a third of the ticks, asking 0.85 of the normal force
    tangentially, and on a floor of μ 0.9 the loaded feet slid by several centimetres per step
    (hyq-hyarm, 20 s crawl, realistic world, seed 0: minimum stability margin 0.012 m with the
    circumscribed pyramid, 0.060 m with the inscribed one; docs/worlds.md). Pass ``√2·μ`` to
    get the circumscribed pyramid of μ.
    """

    __slots__ = ()
    name = "friction_pyramid"
    unit = "N"

    def rows(self, frames: ContactFrames) -> BlockRows:
        n, t = frames.normals_W, frames.tangents_W
        mu_n = (PYRAMID_HALF_WIDTH * frames.mu)[:, None] * n
        t1, t2 = t[:, 0], t[:, 1]
        coef = np.stack((t1 - mu_n, t1 + mu_n, t2 - mu_n, t2 + mu_n), axis=1)
        c = frames.n
        return BlockRows(coef, np.tile(_PYRAMID_LOWER, (c, 1)), np.tile(_PYRAMID_UPPER, (c, 1)))


_PYRAMID_LOWER = np.array([-math.inf, 0.0, -math.inf, 0.0])
_PYRAMID_UPPER = np.array([0.0, math.inf, 0.0, math.inf])


class NormalForceBounds(ConstraintBlock):
    """``f_min ≤ n·f ≤ f_max`` per contact, eq. (6) b); margin in N (module docstring)."""

    __slots__ = ()
    name = "normal_force_bounds"
    unit = "N"

    def rows(self, frames: ContactFrames) -> BlockRows:
        return BlockRows(frames.normals_W[:, None, :], frames.f_min[:, None], frames.f_max[:, None])


class JointTorqueLimits(ConstraintBlock):
    """Keep each contact's joint torques ``τ_i = τ_bias,i − J_iᵀ f_i`` within ``±τ_max,i``.

    ``J_i`` (3, n_j) maps the joints that carry contact ``i`` to its point's velocity
    (world-aligned rows): with ``f_i`` the force on the robot, ``−J_iᵀ f_i`` is eq. (7)'s
    feed-forward torque of those joints, and ``τ_bias`` adds e.g. their own gravity torques.
    One two-sided row per joint, ``−τ_max − τ_bias ≤ −J_iᵀ f_i ≤ τ_max − τ_bias``; margin
    ``min (τ_max − |τ|)`` [N·m]. Not in the paper: it lets the QP trade the wrench's accuracy
    for torques the actuators can produce. Subclasses name the joints (legs, arm).

    Args:
        tau_bias: Torque bias per constrained contact and joint, shape (c_b, n_j) [N·m].
        tau_max: Torque limit per constrained contact and joint, shape (c_b, n_j) [N·m], > 0.
        jacobians: The constrained contacts' Jacobians, shape (c_b, 3, n_j) [m/rad]; ``None``
            takes :attr:`~quadarm.control.contacts.Contact.jacobian` from the frames.
        contacts: Indices of the constrained contacts (``None``: every contact, c_b = c).
    """

    __slots__ = ("_contacts", "jacobians", "tau_bias", "tau_max")
    unit = "N·m"

    def __init__(
        self,
        tau_bias: ArrayLike,
        tau_max: ArrayLike,
        jacobians: ArrayLike | None = None,
        contacts: Sequence[int] | None = None,
    ) -> None:
        self.tau_bias = np.asarray(tau_bias, dtype=np.float64)
        self.tau_max = np.asarray(tau_max, dtype=np.float64)
        self.jacobians = None if jacobians is None else np.asarray(jacobians, dtype=np.float64)
        self._contacts = None if contacts is None else tuple(int(i) for i in contacts)

    @property
    def contacts(self) -> tuple[int, ...] | None:
        return self._contacts

    def rows(self, frames: ContactFrames) -> BlockRows:
        J = self.jacobians
        if J is None:
            J = frames.jacobians
            if J is None:
                raise ConfigError(
                    f"{type(self).__name__} needs Contact.jacobian on every contact or its own "
                    "jacobians, got none"
                )
            if self._contacts is not None:
                J = J[list(self._contacts)]
        n_b = frames.n if self._contacts is None else len(self._contacts)
        if J.ndim != 3 or J.shape[:2] != (n_b, 3):
            raise ConfigError(
                f"{type(self).__name__} jacobians must have shape ({n_b}, 3, n_j), got {J.shape}"
            )
        shape = (n_b, J.shape[2])
        if self.tau_bias.shape != shape or self.tau_max.shape != shape:
            raise ConfigError(
                f"{type(self).__name__} tau_bias, tau_max must have shape {shape} (contacts, "
                f"joints), got {self.tau_bias.shape}, {self.tau_max.shape}"
            )
        lower = -self.tau_max - self.tau_bias
        upper = self.tau_max - self.tau_bias
        return BlockRows(-np.swapaxes(J, 1, 2), lower, upper)


class LegTorqueLimits(JointTorqueLimits):
    """:class:`JointTorqueLimits` of the stance legs: each foot's own 3 joints (eq. 7)."""

    __slots__ = ()
    name = "leg_torque_limits"


class ArmTorqueLimits(JointTorqueLimits):
    """:class:`JointTorqueLimits` of a hand contact: the arm joints between trunk and hand,
    ``τ_arm = τ_bias − J_handᵀ f_hand`` (eq. 7's analogue for the arm) within ``±τ_max``.

    The hand's force loads the arm's joints only (in the quasi-static mapping of eq. 7 a contact
    force reaches the joints of its own chain), so the leg block does not apply to it; without
    this block the QP could ask the hand for a force the arm cannot hold.
    """

    __slots__ = ()
    name = "arm_torque_limits"


#: The blocks of eq. (6), always present and stacked first, interleaved per contact.
EQ6_BLOCKS: tuple[ConstraintBlock, ...] = (FrictionPyramid(), NormalForceBounds())
#: (name, rows per contact) of :data:`EQ6_BLOCKS`: contact ``i`` owns rows ``5i … 5i+4``.
EQ6_LAYOUT: tuple[tuple[str, int], ...] = ((FrictionPyramid.name, 4), (NormalForceBounds.name, 1))
EQ6_ROWS = 5


@dataclass(frozen=True, eq=False)
class RowLayout:
    """Which rows of ``C`` each block owns, by name (cached per block structure).

    Attributes:
        names: Block names, eq. (6)'s first.
        rows: Per block, the indices of its rows in ``C`` (contact-major), shape (c_b·m,) for
            a block of c_b contacts.
        n_rows: Number of rows p of ``C``.
    """

    names: tuple[str, ...]
    rows: tuple[IntArray, ...]
    n_rows: int
    _perm: IntArray  # rows of every block, block after block
    _starts: IntArray  # where each block starts in _perm
    _scatter: tuple[tuple[int, int, IntArray], ...]  # per extra block: row range, C.flat targets

    def margins(self, r: FloatArray, lower: FloatArray, upper: FloatArray) -> dict[str, float]:
        """Per block, the smallest row slack ``min(r − lower, upper − r)`` (``r = C f``) in the
        block's unit; ≥ 0 ⇔ the block holds."""
        slack = np.minimum(r - lower, upper - r)
        per_block = np.minimum.reduceat(slack[self._perm], self._starts).tolist()
        return dict(zip(self.names, per_block, strict=True))


@lru_cache(maxsize=64)
def _layout(c: int, extra: tuple[tuple[str, int, tuple[int, ...] | None], ...]) -> RowLayout:
    """Layout for ``c`` contacts: eq. (6)'s rows, then ``extra`` = (name, rows per contact,
    indices of the block's contacts or ``None`` for all)."""
    names = tuple(str(e[0]) for e in (*EQ6_LAYOUT, *extra))
    if len(set(names)) != len(names):
        raise ConfigError(f"constraint block names must be unique, got {names}")
    group = np.arange(c * EQ6_ROWS).reshape(c, EQ6_ROWS)
    rows = []
    col = 0
    for _, m in EQ6_LAYOUT:
        rows.append(group[:, col : col + m].ravel())
        col += m
    k = 3 * c
    scatter = []
    offset = c * EQ6_ROWS
    for name, m, sel in extra:
        idx = np.arange(c) if sel is None else np.asarray(sel, dtype=np.intp)
        if idx.size == 0 or np.any(idx < 0) or np.any(idx >= c) or np.any(np.diff(idx) <= 0):
            raise ConfigError(
                f"block {name!r} constrains contacts {sel}; valid: distinct ascending indices "
                f"in 0 … {c - 1}"
            )
        n_b = idx.size
        block_rows = np.arange(offset, offset + n_b * m)
        rows.append(block_rows)
        # C[offset + m·i + j, 3·idx[i] + a] = coef[i, j, a]: block-diagonal over its contacts.
        i, j, a = np.meshgrid(np.arange(n_b), np.arange(m), np.arange(3), indexing="ij")
        dst = ((offset + m * i + j) * k + 3 * idx[i] + a).ravel()
        scatter.append((offset, offset + n_b * m, dst))
        offset += n_b * m
    perm = np.concatenate(rows)
    starts = np.cumsum([0] + [r.size for r in rows[:-1]])
    for arr in (*rows, perm, starts, *(d for *_, d in scatter)):
        arr.flags.writeable = False
    return RowLayout(names, tuple(rows), offset, perm, starts, tuple(scatter))


class _Limits(NamedTuple):
    mu: float
    f_min: float
    f_max: float


@lru_cache(maxsize=64)
def _uniform_eq6_rows(
    mu: float, f_min: float, f_max: float, c: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Eq. (6) rows for flat ground and the same μ and bounds on every contact, cached."""
    frames = flat_ground_contacts(
        tuple(map(str, range(c))), np.zeros((c, 3)), _Limits(mu, f_min, f_max)
    )
    out = _eq6_rows(frames)
    for a in out:
        a.flags.writeable = False
    return out


def _eq6_rows(frames: ContactFrames) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Eq. (6)'s rows, contact ``i`` owning rows ``5i … 5i+4``, block-diagonal over contacts."""
    parts = [blk.rows(frames) for blk in EQ6_BLOCKS]
    coef = np.concatenate([p.coef for p in parts], axis=1)
    lower = np.concatenate([p.lower for p in parts], axis=1)
    upper = np.concatenate([p.upper for p in parts], axis=1)
    c = frames.n
    C = np.zeros((c, EQ6_ROWS, c, 3))
    idx = np.arange(c)
    C[idx, :, idx, :] = coef
    return C.reshape(c * EQ6_ROWS, 3 * c), lower.reshape(-1), upper.reshape(-1)


#: Eq. (6)'s ``C`` of frames that are not uniform (a hand among the feet), by the bytes of
#: their normals, tangents and μ: the per-tick hand contact keeps its frame while its bounds
#: change, so the rows' coefficients are reused (the same arrays ``_eq6_rows`` would build,
#: ≈ 100 µs a tick) and only the bounds are written. Bounded: a contact frame that moves every
#: tick evicts the oldest entries.
_EQ6_C_CACHE: OrderedDict[bytes, FloatArray] = OrderedDict()
_EQ6_C_CACHE_SIZE = 32


def _eq6_rows_reused(frames: ContactFrames) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`_eq6_rows` of ``frames`` with ``C`` (read-only) from :data:`_EQ6_C_CACHE`."""
    key = b"".join((frames.normals_W.tobytes(), frames.tangents_W.tobytes(), frames.mu.tobytes()))
    C0 = _EQ6_C_CACHE.get(key)
    if C0 is None:
        C0, lower, upper = _eq6_rows(frames)
        C0.flags.writeable = False
        _EQ6_C_CACHE[key] = C0
        if len(_EQ6_C_CACHE) > _EQ6_C_CACHE_SIZE:
            _EQ6_C_CACHE.popitem(last=False)
        return C0, lower, upper
    _EQ6_C_CACHE.move_to_end(key)
    c = frames.n
    lower, upper = np.empty((c, EQ6_ROWS)), np.empty((c, EQ6_ROWS))
    lower[:, :4] = _PYRAMID_LOWER  # the values _eq6_rows concatenates, row by row
    upper[:, :4] = _PYRAMID_UPPER
    lower[:, 4] = frames.f_min
    upper[:, 4] = frames.f_max
    return C0, lower.reshape(-1), upper.reshape(-1)


def assemble(
    frames: ContactFrames, extra: Sequence[ConstraintBlock] = ()
) -> tuple[FloatArray, FloatArray, FloatArray, RowLayout]:
    """Stack eq. (6)'s blocks and then ``extra`` into ``C``, ``lower``, ``upper`` (fresh,
    writeable arrays) and their :class:`RowLayout` (module docstring for the order); a block
    with :attr:`~ConstraintBlock.contacts` fills the columns of those contacts only."""
    c = frames.n
    if frames.uniform:
        C0, lo0, up0 = _uniform_eq6_rows(*frames.defaults, c)
    else:
        C0, lo0, up0 = _eq6_rows_reused(frames)
    if not extra:
        if frames.uniform:  # the caches are read-only; DAQP needs writeable arrays
            C0, lo0, up0 = C0.copy(), lo0.copy(), up0.copy()
        elif not C0.flags.writeable:
            C0 = C0.copy()
        return C0, lo0, up0, _layout(c, ())
    parts = [blk.rows(frames) for blk in extra]  # shapes: BlockRows' contract
    layout = _layout(
        c,
        tuple(
            (blk.name, p.coef.shape[1], blk.contacts) for blk, p in zip(extra, parts, strict=True)
        ),
    )
    n0 = c * EQ6_ROWS
    C = np.zeros((layout.n_rows, 3 * c))
    C[:n0] = C0
    lower = np.empty(layout.n_rows)
    upper = np.empty(layout.n_rows)
    lower[:n0] = lo0
    upper[:n0] = up0
    C_flat = C.reshape(-1)
    for part, (start, stop, dst) in zip(parts, layout._scatter, strict=True):
        C_flat[dst] = part.coef.reshape(-1)
        lower[start:stop] = part.lower.reshape(-1)
        upper[start:stop] = part.upper.reshape(-1)
    return C, lower, upper, layout
