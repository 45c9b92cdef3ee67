"""The time-delay controller's stability condition over the arm's workspace (Section V-B).

The condition of Youcef-Toumi and Hsia is ``‖I − (M₂₂^fl)⁻¹ M̄‖ < 1`` with M₂₂^fl the
floating-base arm inertia of eq. (11). It is a sufficient condition that holds for any *fixed*
induced matrix norm. quadarm judges it in the norm weighted by ``M̄^{1/2}``,

    ‖I − M̄^{1/2} (M₂₂^fl)⁻¹ M̄^{1/2}‖₂  (= the spectral radius of I − (M₂₂^fl)⁻¹ M̄),

which does not depend on the joints' units and is < 1 exactly when 0 < M̄ < 2 M₂₂^fl. The
unweighted spectral norm is reported beside it: for the HyArm it exceeds 1 for every diagonal
M̄ that tracks well, because the arm's inertia is strongly coupled (see docs/arm-controller.md).

Any robot of the registry (``robot``): samples of its arm joints uniform within their ranges
(``poses="range"``, the paper's check) or within the envelope the experiments move the arm in
(``poses="envelope"``: :func:`quadarm.control.tuning.arm_envelope`, the region the derived M̄
is chosen for), legs at the standing pose, trunk level, payload
uniform in 0 … its rated payload (HyArm: 10 kg); the plant's armature is added to the diagonal
(it is part of the inertia the actuators drive: the hydraulic ``armature``, or N²·J_rotor of
an electric joint). M̄ is the robot's derived one (:func:`quadarm.control.tuning.tuning`)
unless one is given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from quadarm.control.tde import TdeConfig, stability_norm, weighted_stability_norm
from quadarm.errors import ConfigError, DescriptionError, check_range
from quadarm.model.robot_model import RobotModel
from quadarm.robots.description import RobotDescription, build_description
from quadarm.sim.config import PlantConfig


@dataclass(frozen=True)
class TdeStabilityConfig:
    """What ``quadarm analyze tde-stability`` samples.

    Attributes:
        samples: number of (arm configuration, payload) pairs.
        mount: arm mount (None: the robot's own; hyq-hyarm: elbow-up).
        max_payload_kg: largest sampled payload [kg] (None: the arm's rated payload).
        seed: sampling seed.
        robot: a robot name of ``quadarm robots`` or a robot .toml file.
        poses: ``range`` (arm joints uniform within their ranges) or ``envelope`` (within
            where the experiments move the arm).
    """

    samples: int = 2000
    mount: str | None = None
    max_payload_kg: float | None = None
    seed: int = 0
    robot: str = "hyq-hyarm"
    poses: Literal["range", "envelope"] = "range"

    def __post_init__(self) -> None:
        check_range("samples (--samples)", self.samples, 1, 10_000_000)
        if self.seed < 0:  # NumPy's generators take seeds ≥ 0
            raise ConfigError(f"seed (--seed)={self.seed!r} must be ≥ 0")
        if self.max_payload_kg is not None:
            check_range("max_payload_kg", self.max_payload_kg, 0.0, float("inf"), "kg")
        if not isinstance(self.robot, str) or not self.robot.strip():
            raise ConfigError(f"robot={self.robot!r} must be a robot name or a robot file")
        if self.poses not in ("range", "envelope"):
            raise ConfigError(f"poses={self.poses!r}; valid: range, envelope")

    def description(self) -> RobotDescription:
        """The robot on its mount (an unknown robot or mount, or one without an arm: one-line
        error)."""
        mount = None if self.mount in (None, "file", "none") else self.mount
        desc = build_description(mount, robot=self.robot)
        if desc.n_arm == 0:
            raise DescriptionError(
                f"robot {self.robot!r} has no arm; the TDE stability condition is the arm "
                "controller's (valid: a robot with an arm, e.g. hyq-hyarm, b1-z1, go2+z1)"
            )
        return desc

    def payload_limit(self, desc: RobotDescription) -> float:
        """The largest sampled payload [kg]: ``max_payload_kg`` within the arm's rating."""
        rated = float(desc.rated_payload_kg)
        if self.max_payload_kg is None:
            return rated
        check_range("max_payload_kg", self.max_payload_kg, 0.0, rated, "kg")
        return float(self.max_payload_kg)


def m22_samples(
    config: TdeStabilityConfig, armature: float, desc: RobotDescription | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(N, n_arm, n_arm) floating-base arm inertias and the (N,) payloads they were taken with;
    ``armature`` is the hydraulic joints' (electric joints: their reflected rotor inertia)."""
    from quadarm.control.tuning import arm_armature, arm_envelope

    desc = config.description() if desc is None else desc
    robot = RobotModel(desc)
    rng = np.random.default_rng(config.seed)
    home = robot.home_q()
    if config.poses == "envelope":
        lo, hi = arm_envelope(desc)
    else:
        lo, hi = robot.lower[robot.arm_slice], robot.upper[robot.arm_slice]
    n = desc.n_arm
    out = np.empty((config.samples, n, n))
    payloads = rng.uniform(0.0, config.payload_limit(desc), config.samples)
    joints = robot.joints_of(home)
    zero_v = np.zeros(robot.nv)
    diag = np.diag(arm_armature(desc, armature))
    for k in range(config.samples):
        joints[robot.arm_slice] = rng.uniform(lo, hi)
        robot.set_payload(payloads[k])
        fb = robot.floating_base_dynamics(robot.q_from(joints, home[:3]), zero_v)
        out[k] = fb.M22 + diag
    return out, payloads


def analyze(config: TdeStabilityConfig, tde: TdeConfig | None = None) -> dict[str, Any]:
    """The condition over ``config``'s samples with ``tde``'s M̄ (default: the robot's)."""
    desc = config.description()
    armature = PlantConfig().armature
    if tde is None:
        from quadarm.control.tuning import tuning

        tde = tuning(desc, armature).tde
    m_bar = np.array(tde.m_bar)
    if len(m_bar) != desc.n_arm:
        raise ConfigError(
            f"m_bar has {len(m_bar)} values; valid: {desc.n_arm} (one per arm joint of {desc.name})"
        )
    m22, _ = m22_samples(config, armature, desc)
    weighted = np.array([weighted_stability_norm(m, m_bar) for m in m22])
    spectral = np.array([stability_norm(m, m_bar) for m in m22])
    diag = np.diagonal(m22, axis1=1, axis2=2)
    worst = int(np.argmax(weighted))
    return {
        "robot": desc.name,
        "samples": config.samples,
        "mount": desc.mount.name,
        "max_payload_kg": config.payload_limit(desc),
        "poses": config.poses,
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
