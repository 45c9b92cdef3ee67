"""The time-delay controller's stability condition over the arm's workspace (Section V-B).

The condition of Youcef-Toumi and Hsia is ``‖I − (M₂₂^fl)⁻¹ M̄‖ < 1`` with M₂₂^fl the
floating-base arm inertia of eq. (11). It is a sufficient condition that holds for any *fixed*
induced matrix norm. quadarm judges it in the norm weighted by ``M̄^{1/2}``,

    ‖I − M̄^{1/2} (M₂₂^fl)⁻¹ M̄^{1/2}‖₂  (= the spectral radius of I − (M₂₂^fl)⁻¹ M̄),

which does not depend on the joints' units and is < 1 exactly when 0 < M̄ < 2 M₂₂^fl. The
unweighted spectral norm is reported beside it: for the HyArm it exceeds 1 for every diagonal
M̄ that tracks well, because the arm's inertia is strongly coupled (see docs/arm-controller.md).

Samples: arm joints uniform within Table I, legs at the standing pose, trunk level, payload
uniform in 0 … 10 kg; the plant's armature is added to the diagonal (it is part of the inertia
the actuators drive).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from quadarm.control.tde import TdeConfig, stability_norm, weighted_stability_norm
from quadarm.errors import check_range
from quadarm.model.robot_model import RobotModel
from quadarm.robots.description import build_description
from quadarm.sim.config import PlantConfig
from quadarm.sim.plant import RATED_PAYLOAD_KG


@dataclass(frozen=True)
class TdeStabilityConfig:
    samples: int = 2000
    mount: str = "elbow-up"
    max_payload_kg: float = RATED_PAYLOAD_KG
    seed: int = 0

    def __post_init__(self) -> None:
        check_range("samples (--samples)", self.samples, 1, 10_000_000)
        check_range("max_payload_kg", self.max_payload_kg, 0.0, RATED_PAYLOAD_KG, "kg")


def m22_samples(config: TdeStabilityConfig, armature: float) -> tuple[np.ndarray, np.ndarray]:
    """(N, 6, 6) floating-base arm inertias and the (N,) payloads they were taken with."""
    robot = RobotModel(build_description(config.mount))
    rng = np.random.default_rng(config.seed)
    home = robot.home_q()
    lo, hi = robot.lower[robot.arm_slice], robot.upper[robot.arm_slice]
    out = np.empty((config.samples, 6, 6))
    payloads = rng.uniform(0.0, config.max_payload_kg, config.samples)
    joints = robot.joints_of(home)
    zero_v = np.zeros(robot.nv)
    for k in range(config.samples):
        joints[robot.arm_slice] = rng.uniform(lo, hi)
        robot.set_payload(payloads[k])
        fb = robot.floating_base_dynamics(robot.q_from(joints, home[:3]), zero_v)
        out[k] = fb.M22 + armature * np.eye(6)
    return out, payloads


def analyze(config: TdeStabilityConfig, tde: TdeConfig | None = None) -> dict[str, Any]:
    tde = tde if tde is not None else TdeConfig()
    armature = PlantConfig().armature
    m22, _ = m22_samples(config, armature)
    m_bar = np.array(tde.m_bar)
    weighted = np.array([weighted_stability_norm(m, m_bar) for m in m22])
    spectral = np.array([stability_norm(m, m_bar) for m in m22])
    diag = np.diagonal(m22, axis1=1, axis2=2)
    worst = int(np.argmax(weighted))
    return {
        "samples": config.samples,
        "mount": config.mount,
        "max_payload_kg": config.max_payload_kg,
        "m_bar": m_bar.tolist(),
        "max_norm": float(weighted.max()),
        "norm": "weighted: ||I - Mbar^1/2 M22^-1 Mbar^1/2||_2",
        "max_spectral_norm_unweighted": float(spectral.max()),
        "condition_holds": bool(weighted.max() < 1.0),
        "worst_sample": worst,
        "m22_diag_min": diag.min(axis=0).tolist(),
        "m22_diag_max": diag.max(axis=0).tolist(),
        "mbar_over_m22_diag_max": (m_bar / diag.min(axis=0)).tolist(),
        "armature": armature,
    }
