"""Controller and gait parameters derived from a robot's model (HyQ + HyArm's are the paper's).

The platform, arm and gait settings were tuned on HyQ + HyArm (see their config classes);
other robots get them scaled by the rules below, so that every robot of the registry runs with
the same code and no hand tuning. For ``hyq-hyarm`` every factor is exactly 1, and the values
are the config defaults.

* **Joint PD gains** of the stance legs and the joint-PD baseline scale with
  ``s = (m l) / (m l)_HyQ``, ``m`` the robot's total mass and ``l`` its leg length (HFE → knee
  → foot at home): the stiffness that holds the same relative sag under the robot's own weight
  (a joint torque m g l per unit angle). The **swing** gains are per joint and scale with that
  joint's own inertia, ``k_j = k_HyQ · I_j / I_HyQ,j`` (``I`` the diagonal of each leg's
  joint-space inertia at home with the drives' reflected rotor inertia,
  :func:`~quadarm.control.platform.swing_leg_inertia`; the same ratio on kp and kd): a swing
  leg carries only itself, so this keeps HyQ's bandwidth and damping ratio on every joint.
  Measured reason: with the ``s`` rule ANYmal's swing joints got 22–38 rad/s against HyQ's
  31–91 and its hind feet landed up to 35 ms late (4.5 s crawl, the plant's base state:
  swing error 30 mm, late 35 ms; per joint 19 mm, 0 ms).
* **CoM and orientation gains** are acceleration gains (eqs. 3–4): unchanged.
* **GRF force bounds** ``f_min``, ``f_max`` scale with the weight.
* **M̄** of the time-delay controller (eq. 17): every arm (the HyArm too; an arm spec may
  still carry a documented ``m_bar``, which is then used) gets 0.9 × the ``minimax``
  diagonal of :func:`~quadarm.control.tde.choose_m_bar` on the floating-base ``M₂₂^fl``
  (eq. 11) sampled where the arm operates (:func:`arm_envelope`: home widened by the
  experiments' swings; 300 poses, seed 0, legs at home, payloads 0 … rated) with the plant's
  armature (the HyArm's earlier value came from the same rule on the arm without payload,
  docs/arm-controller.md), with each entry then raised to
  at least 0.3 × its joint's smallest inertia where the condition still holds
  (:func:`derived_m_bar`).
* **Crawl**: the default speed, step length, swing clearance, the blocked-foot touchdown
  height and the support margin scale
  with ``l / l_HyQ`` (same cycle time and swing duration).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from quadarm import disk_cache
from quadarm.control.grf import GrfConfig
from quadarm.control.platform import JointPdConfig, PlatformConfig
from quadarm.control.tde import (
    DEFAULT_M_BAR,
    TdeConfig,
    choose_m_bar,
    weighted_stability_norm,
)
from quadarm.errors import ConfigError
from quadarm.planning.crawl import CrawlConfig
from quadarm.robots.description import RobotDescription

#: HyQ + HyArm's total mass [kg] and leg length [m] (measured from its model; the reference
#: of the scaling rules: every factor is 1 for it).
REFERENCE_ROBOT = "hyq-hyarm"


@dataclass(frozen=True)
class RobotTuning:
    """The derived settings of one robot (what ``quadarm model --json`` reports)."""

    mass_kg: float
    leg_length_m: float
    gain_scale: float
    length_scale: float
    platform: PlatformConfig
    joint_pd: JointPdConfig
    tde: TdeConfig
    crawl: CrawlConfig
    standing_height_m: float

    def as_dict(self) -> dict[str, object]:
        p, c = self.platform, self.crawl
        return {
            "leg_length_m": self.leg_length_m,
            "gain_scale": self.gain_scale,
            "length_scale": self.length_scale,
            "standing_height_m": self.standing_height_m,
            "kp_stance": p.kp_stance,
            "kd_stance": p.kd_stance,
            "kp_swing": p.kp_swing,
            "kd_swing": p.kd_swing,
            "grf_f_min_N": p.grf.f_min,
            "grf_f_max_N": p.grf.f_max,
            "baseline_kp": self.joint_pd.kp,
            "baseline_kd": self.joint_pd.kd,
            "m_bar": list(self.tde.m_bar),
            "crawl_step_length_m": c.step_length_m,
            "crawl_clearance_m": c.clearance_m,
            "crawl_margin_m": c.margin_m,
        }


def leg_length(desc: RobotDescription) -> float:
    """Mean HFE → knee → foot length of the legs at home [m]."""
    import pinocchio as pin

    m = pin.buildModelFromXML(desc.urdf)
    d = m.createData()
    q = pin.neutral(m)
    for j, v in desc.home.items():
        q[m.idx_qs[m.getJointId(j)]] = v
    pin.framesForwardKinematics(m, d, q)
    out = []
    for leg in desc.legs:
        hfe = d.oMi[m.getJointId(desc.leg_joints[leg][1])].translation
        kfe = d.oMi[m.getJointId(desc.leg_joints[leg][2])].translation
        foot = d.oMf[m.getFrameId(desc.foot_frames[leg])].translation
        out.append(np.linalg.norm(kfe - hfe) + np.linalg.norm(foot - kfe))
    return float(np.mean(out))


def _mass_and_height(desc: RobotDescription) -> tuple[float, float]:
    from quadarm.model.robot_model import RobotModel

    robot = RobotModel(desc)
    return robot.total_mass, float(robot.home_q()[2])


@functools.cache
def _reference_swing_inertia() -> np.ndarray:
    """Diagonal of the reference robot's swing-leg inertia at home, per leg joint."""
    from quadarm.robots.registry import load_robot

    return _swing_inertia_diag(load_robot(REFERENCE_ROBOT))


def _swing_inertia_diag(desc: RobotDescription) -> np.ndarray:
    from quadarm.control.platform import swing_leg_inertia
    from quadarm.model.robot_model import RobotModel

    blocks = swing_leg_inertia(RobotModel(desc))
    return np.diagonal(blocks, axis1=1, axis2=2).ravel()


def swing_gain_ratio(desc: RobotDescription) -> np.ndarray:
    """Per leg joint, the ratio of its swing inertia to the reference robot's (the factor on
    the swing gains; 1 on every joint of the reference robot)."""
    ref = _reference_swing_inertia()
    own = _swing_inertia_diag(desc)
    if own.shape != ref.shape:
        raise ConfigError(
            f"{desc.name} has {own.size} leg joints; the swing gains are scaled per joint from "
            f"{REFERENCE_ROBOT}'s {ref.size}"
        )
    return own / ref


def _per_joint(value: float | tuple[float, ...], ratio: np.ndarray) -> tuple[float, ...]:
    return tuple(float(x) for x in np.asarray(value, dtype=float) * ratio)


@functools.cache
def _reference() -> tuple[float, float]:
    from quadarm.robots.registry import load_robot

    ref = load_robot(REFERENCE_ROBOT)
    mass, _ = _mass_and_height(ref)
    return mass, leg_length(ref)


_CACHE: dict[tuple[str, object], RobotTuning] = {}


def tuning(desc: RobotDescription, armature: float = 0.01) -> RobotTuning:
    """The derived settings of ``desc`` (cached per robot and mount)."""
    key = (desc.name, (desc.mount, armature))
    if key in _CACHE:
        return _CACHE[key]
    m_ref, l_ref = _reference()
    mass, height = _mass_and_height(desc)
    length = leg_length(desc)
    s = (mass * length) / (m_ref * l_ref)  # exactly 1.0 for the reference robot (x / x)
    r = length / l_ref
    w = mass / m_ref
    base = PlatformConfig()
    grf = GrfConfig(f_min=base.grf.f_min * w, f_max=base.grf.f_max * w) if w != 1.0 else base.grf
    platform = base
    if s != 1.0:
        swing = swing_gain_ratio(desc)
        platform = replace(
            base,
            kp_stance=base.kp_stance * s,
            kd_stance=base.kd_stance * s,
            kp_swing=_per_joint(base.kp_swing, swing),
            kd_swing=_per_joint(base.kd_swing, swing),
            grf=grf,
        )
    jpd = JointPdConfig()
    jpd = jpd if s == 1.0 else JointPdConfig(kp=jpd.kp * s, kd=jpd.kd * s)
    if desc.m_bar is not None:  # an arm's documented M̄ (ArmSpec.m_bar; robot files)
        m_bar = desc.m_bar
    elif desc.n_arm == 0:  # no arm: unused
        m_bar = DEFAULT_M_BAR
    else:
        m_bar = tuple(derived_m_bar(desc, armature))
    crawl = CrawlConfig()
    if r != 1.0:
        crawl = replace(
            crawl,
            speed_mps=crawl.speed_mps * r,
            step_length_m=crawl.step_length_m * r,
            clearance_m=crawl.clearance_m * r,
            blocked_touchdown_m=crawl.blocked_touchdown_m * r,
            margin_m=crawl.margin_m * r,
        )
    out = RobotTuning(mass, length, s, r, platform, jpd, TdeConfig(m_bar=m_bar), crawl, height)
    _CACHE[key] = out
    return out


def joint_armatures(desc: RobotDescription, hydraulic: float = 0.01) -> np.ndarray:
    """The plant's armature on every actuated joint, legs then arm [kg·m²]: N²·J_rotor for
    electric joints, the hydraulic plant's ``armature`` (``PlantConfig.armature``, 0.01 by
    default) for hydraulic ones — what the plant is built with (docs/actuators.md)."""
    from quadarm.sim.actuators import joint_armature
    from quadarm.sim.scene import joint_drives

    return joint_armature(joint_drives(desc), hydraulic)


def arm_armature(desc: RobotDescription, hydraulic: float = 0.01) -> np.ndarray:
    """The plant's armature on each arm joint [kg·m²] (:func:`joint_armatures`)."""
    return joint_armatures(desc, hydraulic)[desc.n_leg_joints :]


#: Margin around the experiments' arm motions where the stability condition is imposed [rad].
ENVELOPE_MARGIN_RAD = 0.1


def arm_envelope(desc: RobotDescription) -> tuple[np.ndarray, np.ndarray]:
    """Where the arm operates [rad] (lower, upper per arm joint): the home pose widened by the
    swings of experiments A, B and D as fitted to this arm (:func:`fit_sines`), plus
    ``ENVELOPE_MARGIN_RAD``, within the joint range."""
    from quadarm.experiments.arm_tracking import DEFAULT_MOTIONS
    from quadarm.planning.arm_trajectories import JointSine, fit_sines

    motions = (
        *(JointSine(0, 0.5, f) for f in (0.5, 0.6, 0.7)),
        *(JointSine(j, a, f) for j, a, f in DEFAULT_MOTIONS if j < desc.n_arm),
    )
    home = np.array([desc.home[j] for j in desc.arm_joints])
    lo, hi = home - ENVELOPE_MARGIN_RAD, home + ENVELOPE_MARGIN_RAD
    for m in fit_sines(motions, desc):
        end = home[m.joint] + 2 * m.amplitude
        lo[m.joint] = min(lo[m.joint], end - ENVELOPE_MARGIN_RAD)
        hi[m.joint] = max(hi[m.joint], end + ENVELOPE_MARGIN_RAD)
    lower, upper = desc.arm_range()
    return np.maximum(lo, lower), np.minimum(hi, upper)


def m22_samples(
    desc: RobotDescription,
    n: int = 300,
    armature: float = 0.01,
    seed: int = 0,
    envelope: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Floating-base ``M₂₂^fl`` (eq. 11) at ``n`` arm poses drawn uniformly in ``envelope``
    (default: the whole joint range), legs at home, payloads uniform in 0 … rated, plus the
    plant's armature on the diagonal (n, n_arm, n_arm); ``armature`` is the hydraulic joints'
    (:func:`arm_armature`)."""
    from quadarm.model.robot_model import RobotModel

    robot = RobotModel(desc)
    rng = np.random.default_rng(seed)
    q0 = robot.home_q()
    arm = robot.arm_slice
    lo, hi = (robot.lower[arm], robot.upper[arm]) if envelope is None else envelope
    out = np.empty((n, desc.n_arm, desc.n_arm))
    arm_diag = arm_armature(desc, armature)
    joints = robot.joints_of(q0)
    v = np.zeros(robot.nv)
    for k in range(n):
        robot.set_payload(float(rng.uniform(0.0, desc.rated_payload_kg)))
        joints[arm] = rng.uniform(lo, hi)
        q = robot.q_from(joints, q0[:3], q0[3:7])
        out[k] = robot.floating_base_dynamics(q, v).M22 + np.diag(arm_diag)
    robot.set_payload(0.0)
    return out


#: Smallest ``m̄_i`` as a fraction of joint i's smallest inertia that :func:`derived_m_bar`
#: tries to keep (a TDE joint with a tiny ``m̄`` barely uses its estimate and lags).
M_BAR_FLOORS = (0.3, 0.2, 0.1)


def derived_m_bar(desc: RobotDescription, armature: float = 0.01) -> np.ndarray:
    """0.9 × the minimax M̄ on :func:`m22_samples` over :func:`arm_envelope` (the HyArm's rule,
    imposed where the arm operates: over the Z1's whole range the minimax left the wrist roll
    m̄/m = 0.017 and the arm oscillated under its rated payload, 2 kg read 0.27 kg; over the
    envelope it holds the payload), then each entry raised to
    at least 0.3 (else 0.2, 0.1) × its joint's smallest inertia where the stability condition
    still holds on the samples (< 1). The minimax leaves joints that barely affect the worst
    case wherever it started: on the Z1 the wrist roll got m̄/m = 0.017 and oscillated ±0.17 rad
    holding still (measured); with the floor 0.3 the condition stays at 0.98.

    The value is kept in quadarm's cache folder (:func:`quadarm.disk_cache.derived`), keyed by
    the samples' bytes, the rule (:func:`_m_bar_rule`) and the machine: the same bits as
    computed, without the minimisation's ≈ 0.7 s at the start of every process."""
    samples = m22_samples(desc, armature=armature, envelope=arm_envelope(desc))
    rule = _m_bar_rule()
    if rule is None:  # no sources to key the rule by: computed, not kept
        return _m_bar_of(samples)
    return disk_cache.derived(
        "m_bar", rule, samples.tobytes(), desc.n_arm, lambda: _m_bar_of(samples)
    )


def _m_bar_rule() -> str | None:
    """:func:`derived_m_bar`'s rule as its cache key holds it: the sources of the functions
    that compute M̄ from the samples and the floors, so that an edit of any of them computes
    the value anew; None where the sources cannot be read."""
    import inspect

    from quadarm.control import tde

    functions = (
        _m_bar_of, tde.choose_m_bar, tde._weighted_norm_log, tde.weighted_stability_norm,
        tde._as_batch,
    )  # fmt: skip
    try:
        sources = [inspect.getsource(f) for f in functions]
    except (OSError, TypeError):
        return None
    return "\n".join([*sources, f"floors {M_BAR_FLOORS}"])


def _m_bar_of(samples: np.ndarray) -> np.ndarray:
    """:func:`derived_m_bar`'s rule on the inertia samples (N, n, n)."""
    m_bar = 0.9 * choose_m_bar(samples, rule="minimax")
    d_min = np.diagonal(samples, axis1=1, axis2=2).min(axis=0)
    for floor in M_BAR_FLOORS:
        raised = np.maximum(m_bar, floor * d_min)
        if max(weighted_stability_norm(m, raised) for m in samples) < 1.0:
            return raised
    return m_bar
