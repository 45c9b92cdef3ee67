"""The two named worlds an experiment runs in, and what each means for the plant and the sensing.

``realistic`` (the default of every experiment) gives the controller what a real robot has:

* **base state from the estimator**: real sensors (IMU with its datasheet's noise and biases,
  quantised encoders, joint rates differentiated and filtered from them, torque sensors with
  offsets; :mod:`quadarm.sim.sensors`) into the contact-aided invariant EKF
  (:mod:`quadarm.sim.sensing`); the platform controller, the crawl planner and touchdown
  detection see only its output;
* **model error 0.05**: the plant's link masses, CoMs and inertias differ from the controller's
  model by a seeded ±5 % draw (:mod:`quadarm.sim.model_error`) — the size of the error a
  CAD-derived URDF has against a robot with hoses, cables and oil;
* **floor friction 0.9** while the GRF QP assumes μ = 0.6: rubber feet on a lab floor, and a QP
  friction set inside the true cone, as controllers on real robots are tuned (conservative).
  The QP's pyramid is inscribed in the cone of its μ (:class:`~quadarm.control.grf_constraints.
  FrictionPyramid`), so its forces stay within 0.6 of the normal force and the stance PD's
  extra tangential force has the rest of the 0.9 as margin. Minimum stability margin of a 20 s
  crawl (seed 0, estimator, no model error): 0.027 / 0.060 / 0.059 m on floors of 0.7 / 0.9 /
  1.0 (docs/worlds.md);
* **a tare** of the payload estimator before a grasp (experiment C), as a real system does.

``oracle`` is the conditions of the first release, kept for comparison and ablations: the
plant's exact base pose and velocity (orientation and rates with white noise), the plant *is*
the model, floor friction 1.0, no tare.

Each part can be set on its own (``--model-error``, ``--base-state``, ``--floor-friction``); a
value left unset (``None``) is the world's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

World = Literal["realistic", "oracle"]
BaseState = Literal["estimator", "truth"]
WORLDS: tuple[str, ...] = ("realistic", "oracle")


@dataclass(frozen=True)
class WorldDefaults:
    """What a world sets where the setup leaves a value unset.

    Attributes:
        model_error: F of the plant's model-error draw [-].
        base_state: ``estimator`` (real sensors + EKF) or ``truth`` (the plant's values).
        floor_friction: the plant's floor friction coefficient [-] (the QP's μ is 0.6).
        tare: experiment C tares the payload estimator before the grasp (with no model error
            there is no bias to remove, and the oracle keeps the first release's estimate).
    """

    model_error: float
    base_state: BaseState
    floor_friction: float
    tare: bool


def check_world(world: str) -> None:
    """Refuse, in one line, a world that is not one of :data:`WORLDS`."""
    if world not in WORLDS:
        from quadarm.errors import ConfigError

        raise ConfigError(f"world={world!r} is unknown; valid: {', '.join(WORLDS)}")


WORLD_DEFAULTS: dict[str, WorldDefaults] = {
    "realistic": WorldDefaults(0.05, "estimator", floor_friction=0.9, tare=True),
    "oracle": WorldDefaults(0.0, "truth", floor_friction=1.0, tare=False),
}


__all__ = ["WORLDS", "WORLD_DEFAULTS", "BaseState", "World", "WorldDefaults", "check_world"]
