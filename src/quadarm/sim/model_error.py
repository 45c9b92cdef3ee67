"""Model error: the plant's link inertias perturbed from the controller's nominal model.

A real robot's links are not the URDF's: cables, hoses, bolts and oil move masses and centres of
mass by a few per cent. ``--model-error F`` gives the plant that difference while the controller
keeps the nominal model (:class:`~quadarm.model.robot_model.RobotModel` is built from the
description, never from the plant).

One seeded draw per robot link ``b`` with mass ``m_b > 0`` (the trunk included; the world, the
payload body and massless frames are left alone), three independent uniforms per link:

* mass ``m_b ← m_b (1 + u_m)``, ``u_m ~ U[−F, F]``;
* rotational inertia about the CoM, in its principal frame, ``I_b ← I_b (1 + u_m)``: scaled with
  the mass, so the link's radius of gyration (its shape) is kept. A positive scale keeps the
  principal moments positive and the triangle inequality ``I₁ + I₂ ≥ I₃`` (physically valid for
  every draw, asserted);
* CoM shifted by ``δ = F r_b û``, ``û`` uniform on the unit sphere, with ``r_b = √(tr I_b / 2m_b)``
  the link's RMS radius (of gyration): a 5 % error moves a link's CoM by 5 % of its size. The
  inertia about the new CoM is the scaled one above — a rigid body with the same shape, moved —
  so the parallel-axis terms are consistent by construction.

The draw comes from ``numpy.random.default_rng([seed, 0x6D65])`` (a stream of its own, so the
sensor noise of the same seed is not shifted) and is reproducible: the same ``(model, F, seed)``
gives the same plant (tests/test_model_error.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from quadarm.errors import check_range

#: Largest model error accepted [-]: beyond ±50 % a link is a different robot.
MAX_MODEL_ERROR = 0.5
_STREAM = 0x6D65  # "me": the model-error stream of a seed


@dataclass(frozen=True)
class ModelErrorDraw:
    """What one draw changed (per perturbed body, MuJoCo body ids).

    Attributes:
        fraction: F [-].
        body_ids: the perturbed bodies.
        mass_scale: ``1 + u_m`` per body.
        com_shift_m: CoM shift per body, body frame [m], shape (n, 3).
        nominal_mass_kg: the bodies' nominal masses [kg].
    """

    fraction: float
    body_ids: np.ndarray
    mass_scale: np.ndarray
    com_shift_m: np.ndarray
    nominal_mass_kg: np.ndarray

    @property
    def mass_error_kg(self) -> float:
        """Plant mass − model mass over the perturbed bodies [kg]."""
        return float(np.sum(self.nominal_mass_kg * (self.mass_scale - 1.0)))

    def summary(self) -> dict[str, float]:
        """Figures for metrics.json: total mass error, largest relative mass error, largest
        CoM shift."""
        return {
            "model_error": self.fraction,
            "model_mass_error_kg": self.mass_error_kg,
            "model_max_mass_error": float(np.max(np.abs(self.mass_scale - 1.0), initial=0.0)),
            "model_max_com_shift_m": float(
                np.max(np.linalg.norm(self.com_shift_m, axis=1), initial=0.0)
            ),
        }


def perturb_model(
    model: mujoco.MjModel, fraction: float, seed: int, skip: tuple[int, ...] = ()
) -> ModelErrorDraw:
    """Perturb ``model``'s link masses, CoMs and inertias in place (see the module docstring);
    ``skip``: body ids left nominal (the payload). Call ``mj_setConst`` afterwards."""
    check_range("model_error", fraction, 0.0, MAX_MODEL_ERROR)
    mass = model.body_mass
    ids = np.array([b for b in range(1, model.nbody) if mass[b] > 0.0 and b not in skip], dtype=int)
    rng = np.random.default_rng([int(seed), _STREAM])
    n = len(ids)
    u_m = rng.uniform(-fraction, fraction, n)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    m0 = mass[ids].copy()
    inertia = model.body_inertia[ids]
    radius = np.sqrt(inertia.sum(axis=1) / (2.0 * m0))  # 0 for a point mass: not moved
    shift = fraction * radius[:, None] * direction
    scale = 1.0 + u_m
    new_inertia = inertia * scale[:, None]
    _check_valid(new_inertia, scale * m0)
    model.body_mass[ids] = scale * m0
    model.body_inertia[ids] = new_inertia
    # the inertial frame's origin (the CoM) in the body frame; the shift is drawn in the
    # principal frame's orientation-free sense (a uniform direction is uniform in any frame)
    model.body_ipos[ids] += shift
    return ModelErrorDraw(
        fraction=float(fraction),
        body_ids=ids,
        mass_scale=scale,
        com_shift_m=shift,
        nominal_mass_kg=m0,
    )


def _check_valid(inertia: np.ndarray, mass: np.ndarray) -> None:
    """Positive masses, non-negative principal moments satisfying the triangle inequality."""
    s = inertia.sum(axis=1, keepdims=True)
    ok = np.all(mass > 0.0) and np.all(inertia >= 0.0) and np.all(2.0 * inertia <= s * (1 + 1e-9))
    if not ok:  # cannot happen for a positive scale of valid inertias; kept as a guard
        raise AssertionError("model-error draw produced a physically invalid inertia")


__all__ = ["MAX_MODEL_ERROR", "ModelErrorDraw", "perturb_model"]
