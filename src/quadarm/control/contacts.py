"""Point contacts the GRF QP can push on (paper Section IV-C): stance feet now, a hand later.

A :class:`Contact` is a small value object (a ``NamedTuple``, no validation on construction).
The QP is written in stacked arrays, :class:`ContactFrames`, made in one of two ways:

* :func:`stack_contacts` from a sequence of :class:`Contact` — any normals, per-contact μ and
  bounds, validated;
* :func:`flat_ground_contacts` from arrays that are already stacked — contacts on flat ground
  with the configuration's μ and bounds (the stance feet): the per-tick path of the platform
  controller, which builds no per-contact objects and re-stacks nothing;
* :func:`append_contact` adds one :class:`Contact` (a hand) after frames made either way.

Both resolve a contact's missing μ and bounds to the defaults given (a
:class:`~quadarm.control.grf.GrfConfig`), which the frames remember.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from quadarm.control.so3 import cross_rows
from quadarm.errors import ConfigError

__all__ = [
    "Contact",
    "ContactDefaults",
    "ContactFrames",
    "append_contact",
    "flat_ground_contacts",
    "stack_contacts",
    "tangent_frames",
]

FloatArray = NDArray[np.float64]


class Contact(NamedTuple):
    """One point contact: it takes a force, no moment (the paper's feet).

    Attributes:
        name: Label for diagnostics, e.g. the leg ``"LF"`` or ``"hand"``.
        position_W: Contact point, shape (3,) [m], world frame W.
        normal_W: Surface normal pointing into the robot, shape (3,), W (normalised when
            stacked); ``None`` for flat ground (``+z``).
        jacobian: Jacobian of the contact point with respect to the joints that carry it (a
            stance leg's own 3 joints), world-aligned rows, shape (3, n_j) [m/rad]; only
            needed by :class:`~quadarm.control.grf_constraints.LegTorqueLimits`.
        mu: Friction coefficient of this contact [-]; ``None`` takes the default μ.
        f_min: Lower bound of the normal force [N]; ``None`` takes the default.
        f_max: Upper bound of the normal force [N]; ``None`` takes the default.
    """

    name: str
    position_W: ArrayLike
    normal_W: ArrayLike | None = None
    jacobian: ArrayLike | None = None
    mu: float | None = None
    f_min: float | None = None
    f_max: float | None = None


class ContactDefaults(Protocol):
    """Default friction coefficient [-] and normal-force bounds [N] (a ``GrfConfig``)."""

    @property
    def mu(self) -> float: ...
    @property
    def f_min(self) -> float: ...
    @property
    def f_max(self) -> float: ...


class ContactFrames(NamedTuple):
    """The contacts of one GRF problem as stacked arrays (c contacts), W frame.

    Attributes:
        names: Contact names, in the order of the force vector ``f = (f_1, …, f_c)``.
        positions_W: Contact points, shape (c, 3) [m].
        normals_W: Unit normals, shape (c, 3).
        tangents_W: Tangents ``(t1, t2)`` per contact, shape (c, 2, 3); ``(t1, t2, n)`` is
            right-handed and orthonormal (``t1 = x``, ``t2 = y`` for ``n = z``).
        mu: Friction coefficient per contact, shape (c,) [-].
        f_min, f_max: Normal-force bounds per contact, shape (c,) [N].
        jacobians: Stacked contact Jacobians, shape (c, 3, n_j) [m/rad], or ``None``.
        defaults: The ``(mu, f_min, f_max)`` defaults the contacts were resolved with.
        uniform: True when every contact is on flat ground with the defaults (the friction and
            normal-force rows are then cached).
    """

    names: tuple[str, ...]
    positions_W: FloatArray
    normals_W: FloatArray
    tangents_W: FloatArray
    mu: FloatArray
    f_min: FloatArray
    f_max: FloatArray
    jacobians: FloatArray | None
    defaults: tuple[float, float, float]
    uniform: bool

    @property
    def n(self) -> int:
        """Number of contacts c."""
        return len(self.names)


def flat_ground_contacts(
    names: tuple[str, ...],
    positions_W: FloatArray,
    defaults: ContactDefaults,
    jacobians: FloatArray | None = None,
) -> ContactFrames:
    """Contacts on flat ground (``n = z``) with the default μ and bounds, from stacked arrays.

    The same frames as :func:`stack_contacts` of ``[Contact(name, p, jacobian=J), …]``, at
    the cost of a few shape checks (the arrays are used as given, not copied).

    Args:
        names: One name per contact.
        positions_W: Contact points, shape (c, 3) [m], W.
        defaults: μ, f_min, f_max for every contact (a ``GrfConfig``).
        jacobians: Optional contact Jacobians, shape (c, 3, n_j) [m/rad].

    Raises:
        ConfigError: No contacts or shapes that do not match ``names``.
    """
    c = len(names)
    if c < 1:
        raise ConfigError("names is empty; valid: at least one contact")
    if positions_W.shape != (c, 3):
        raise ConfigError(f"positions_W must have shape ({c}, 3), got {positions_W.shape}")
    if jacobians is not None and (jacobians.ndim != 3 or jacobians.shape[:2] != (c, 3)):
        raise ConfigError(f"jacobians must have shape ({c}, 3, n_j), got {jacobians.shape}")
    key = (defaults.mu, defaults.f_min, defaults.f_max)
    normals, tangents = _flat_frames(c)
    mu, lo, up = _uniform_limits(*key, c)
    return ContactFrames(names, positions_W, normals, tangents, mu, lo, up, jacobians, key, True)


def append_contact(frames: ContactFrames, contact: Contact) -> ContactFrames:
    """``frames`` with ``contact`` appended as the last contact (e.g. a hand after the stance
    feet), its missing μ and bounds taken from the frames' defaults.

    The result carries no Jacobians (a hand's arm Jacobian is wider than a foot's leg
    Jacobian): blocks that need them get their own
    (:class:`~quadarm.control.grf_constraints.JointTorqueLimits` ``jacobians``). It is not
    ``uniform``, so eq. (6)'s rows are built for it, not taken from the cache.

    Raises:
        ConfigError: A position or normal that is not 3 numbers, a zero normal, or limits out
            of range.
    """
    mu0, lo0, up0 = frames.defaults
    one = stack_contacts([contact._replace(jacobian=None)], _Defaults(mu0, lo0, up0))
    return ContactFrames(
        names=(*frames.names, contact.name),
        positions_W=np.concatenate((frames.positions_W, one.positions_W)),
        normals_W=np.concatenate((frames.normals_W, one.normals_W)),
        tangents_W=np.concatenate((frames.tangents_W, one.tangents_W)),
        mu=np.concatenate((frames.mu, one.mu)),
        f_min=np.concatenate((frames.f_min, one.f_min)),
        f_max=np.concatenate((frames.f_max, one.f_max)),
        jacobians=None,
        defaults=frames.defaults,
        uniform=False,
    )


class _Defaults(NamedTuple):
    mu: float
    f_min: float
    f_max: float


def stack_contacts(contacts: Sequence[Contact], defaults: ContactDefaults) -> ContactFrames:
    """Stack ``contacts`` into :class:`ContactFrames`; ``defaults`` (a ``GrfConfig``) gives μ
    [-], f_min and f_max [N] to contacts that leave them ``None``.

    Raises:
        ConfigError: No contacts, a position or normal that is not 3 numbers, a zero normal,
            Jacobians on some contacts only or of different shapes, or per-contact limits out
            of range.
    """
    c = len(contacts)
    if c < 1:
        raise ConfigError("contacts is empty; valid: at least one Contact")
    names = tuple(ct.name for ct in contacts)
    try:
        pos = np.array([ct.position_W for ct in contacts], dtype=np.float64)
    except ValueError as e:  # ragged
        raise ConfigError(f"Contact.position_W must have 3 entries each: {e}") from e
    if pos.shape != (c, 3):
        raise ConfigError(f"Contact.position_W must have 3 entries each, got shape {pos.shape}")
    flat = default_limits = True
    n_jacobians = 0
    for ct in contacts:  # one pass over the optional fields
        if ct.normal_W is not None:
            flat = False
        if ct.mu is not None or ct.f_min is not None or ct.f_max is not None:
            default_limits = False
        if ct.jacobian is not None:
            n_jacobians += 1
    if flat:
        normals, tangents = _flat_frames(c)
    else:
        z = (0.0, 0.0, 1.0)
        try:
            given = np.array(
                [z if ct.normal_W is None else ct.normal_W for ct in contacts], dtype=np.float64
            )
        except ValueError as e:  # ragged
            raise ConfigError(f"Contact.normal_W must have 3 entries each: {e}") from e
        normals, tangents = tangent_frames(given, names)
    key = (defaults.mu, defaults.f_min, defaults.f_max)
    if default_limits:
        mu_c, lo_c, up_c = _uniform_limits(*key, c)
    else:
        mu_c, lo_c, up_c = _contact_limits(contacts, *key)
    jac = None if n_jacobians == 0 else _stack_jacobians(contacts, n_jacobians)
    uniform = flat and default_limits
    return ContactFrames(names, pos, normals, tangents, mu_c, lo_c, up_c, jac, key, uniform)


def tangent_frames(
    normals_W: ArrayLike, names: Sequence[str] | None = None
) -> tuple[FloatArray, FloatArray]:
    """Unit normals (c, 3) and tangents ``(t1, t2)`` (c, 2, 3) from normals (c, 3), W.

    ``t1 = normalise(e_y × n)`` (``= x`` for ``n = z``), or ``(−e_z) × n`` when ``n`` is nearly
    parallel to ``e_y``; ``t2 = n × t1``.
    """
    n = np.array(normals_W, dtype=np.float64)
    if n.ndim != 2 or n.shape[1] != 3:
        raise ConfigError(f"Contact.normal_W must have 3 entries each, got shape {n.shape}")
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    bad = np.flatnonzero(~(norm[:, 0] > 1e-9))
    if bad.size:
        who = names[bad[0]] if names is not None else str(bad[0])
        raise ConfigError(f"Contact {who!r}: normal_W must be a non-zero vector, got {n[bad[0]]}")
    n = n / norm
    ref = np.where(np.abs(n[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[0.0, 0.0, -1.0]])
    t1 = cross_rows(ref, n)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = cross_rows(n, t1)
    return n, np.stack((t1, t2), axis=1)


@lru_cache(maxsize=8)
def _flat_frames(c: int) -> tuple[FloatArray, FloatArray]:
    normals = np.tile(np.array([0.0, 0.0, 1.0]), (c, 1))
    tangents = np.tile(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), (c, 1, 1))
    normals.flags.writeable = False
    tangents.flags.writeable = False
    return normals, tangents


@lru_cache(maxsize=64)
def _uniform_limits(
    mu: float, f_min: float, f_max: float, c: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    out = (np.full(c, mu), np.full(c, f_min), np.full(c, f_max))
    for a in out:
        a.flags.writeable = False
    return out


def _contact_limits(
    contacts: Sequence[Contact], mu: float, f_min: float, f_max: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    mu_c = np.array([mu if ct.mu is None else float(ct.mu) for ct in contacts])
    lo_c = np.array([f_min if ct.f_min is None else float(ct.f_min) for ct in contacts])
    up_c = np.array([f_max if ct.f_max is None else float(ct.f_max) for ct in contacts])
    for ct, m, lo, up in zip(contacts, mu_c.tolist(), lo_c.tolist(), up_c.tolist(), strict=True):
        if not (0.0 < m <= 2.0):
            raise ConfigError(f"Contact {ct.name!r}: mu={m!r} is out of range; valid: 0 < mu ≤ 2")
        if not (0.0 <= lo < up < np.inf):
            raise ConfigError(
                f"Contact {ct.name!r}: f_min={lo!r} N, f_max={up!r} N; "
                "valid: 0 ≤ f_min < f_max < inf"
            )
    return mu_c, lo_c, up_c


def _stack_jacobians(contacts: Sequence[Contact], n_jacobians: int) -> FloatArray:
    if n_jacobians != len(contacts):
        missing = next(ct.name for ct in contacts if ct.jacobian is None)
        raise ConfigError(
            f"Contact {missing!r} has no jacobian; valid: every contact or none has one"
        )
    try:
        jac = np.array([ct.jacobian for ct in contacts], dtype=np.float64)
    except ValueError as e:  # ragged shapes
        raise ConfigError(f"Contact.jacobian shapes differ between contacts: {e}") from e
    if jac.ndim != 3 or jac.shape[1] != 3:
        raise ConfigError(f"Contact.jacobian must have shape (3, n_j) each, got {jac.shape[1:]}")
    return jac
