"""How Table II's CoM-Y oscillation depends on experiment A's arm pose and SAA swing centre.

Table II's quantity is the RMS over periods of the per-period peak-to-peak CoM Y
(:func:`quadarm.experiments.static_arm.rms_peak_to_peak`). Two estimates of it:

* **rigid trunk** (kinematic, cheap): the trunk held in the standing pose, legs at home, the
  whole-body CoM (Pinocchio) over SAA = c − A … c + A; its peak to peak is what the arm's own
  motion moves the CoM by, the part of the *without*-optimization value that no stance
  compliance adds to or takes from;
* **closed loop**: experiment A itself (the plant, the controller of the run, ``duration_s``
  simulated) at a few centres, with and without the GRF optimization.

The held joints are the robot's experiment-A pose (:attr:`RobotDescription.static_arm_pose`;
home where it has none) with one joint changed at a time. :func:`calibrate_centre` looks for
the SAA centre at which the closed-loop 0.7 Hz *without*-optimization value equals the paper's
0.0144 m; on the default plant none does, so hyq-hyarm's centre
(:data:`quadarm.robots.description.STATIC_ARM_POSE`) is the paper's plain reading, SAA's zero,
the end of the range nearest it (docs/experiment-a.md).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from quadarm.errors import ConfigError, check_range
from quadarm.experiments.common import RobotSetup, describe
from quadarm.experiments.static_arm import PAPER_TABLE_II, StaticArmConfig
from quadarm.experiments.world import WORLDS
from quadarm.model.robot_model import RobotModel
from quadarm.planning.arm_trajectories import FIT_MARGIN_RAD
from quadarm.robots.description import RobotDescription

#: Rigid-trunk samples of the swing (SAA angles from c − A to c + A).
SWING_SAMPLES = 41
#: A pose counts as clear of the floor when every arm frame stays this far above it [m]: the
#: arm's capsules (radius ≤ 0.055 m) plus the trunk's sag and pitch on the joint-PD stance (a
#: pose whose frames stayed 0.13 m above the floor touched it in the closed loop, measured).
FLOOR_CLEARANCE_M = 0.15


@dataclass(frozen=True)
class SensitivityConfig:
    """What ``quadarm analyze table2-sensitivity`` computes.

    Attributes:
        robot: a robot name of ``quadarm robots`` or a robot .toml file.
        amplitude_rad: SAA amplitude A [rad] (paper: 0.5).
        freq_hz: frequency of the closed-loop runs [Hz] (the calibration cell's: 0.7).
        centres: rigid-trunk centres, evenly over the range the swing fits in.
        closed_loop: closed-loop centres, evenly over that range, plus the pose's own (each
            run with and without optimization; 0: none).
        duration_s: simulated time of each closed-loop run [s] (Table II's: 12).
        joint_samples: rigid-trunk samples of each held joint across its range.
        pose_samples: random held poses (uniform in the joint ranges, seed 0) searched for the
            smallest rigid-trunk value clear of the floor, at the ``home`` variant's centre.
        world: the closed-loop runs' world (docs/worlds.md); ``oracle`` (the plant's base
            state, no model error) is the one hyq-hyarm's centre was searched in.
    """

    robot: str = "hyq-hyarm"
    amplitude_rad: float = 0.5
    freq_hz: float = 0.7
    centres: int = 43
    closed_loop: int = 5
    duration_s: float = 12.0
    joint_samples: int = 25
    pose_samples: int = 4000
    world: Literal["realistic", "oracle"] = "oracle"

    def __post_init__(self) -> None:
        if self.world not in WORLDS:
            raise ConfigError(
                f"world {self.world!r} (--world) is unknown; valid: {', '.join(WORLDS)}"
            )
        check_range("amplitude_rad (--amplitude-rad)", self.amplitude_rad, 0.01, 1.0, "rad")
        check_range("freq_hz (--freq-hz)", self.freq_hz, 0.05, 2.0, "Hz")
        check_range("centres (--centres)", self.centres, 2, 1000)
        check_range("closed_loop (--closed-loop)", self.closed_loop, 0, 50)
        check_range("duration_s (--duration-s)", self.duration_s, 4.0, 600.0, "s")
        check_range("joint_samples (--joint-samples)", self.joint_samples, 2, 1000)
        check_range("pose_samples (--pose-samples)", self.pose_samples, 0, 1_000_000)
        if describe(RobotSetup(robot=self.robot)).n_arm == 0:  # an unknown robot refused too
            raise ConfigError(f"robot {self.robot!r} has no arm; the analysis swings SAA")


def experiment_pose(desc: RobotDescription, amplitude_rad: float) -> np.ndarray:
    """The arm pose experiment A's default swings about (SAA: the centre) [rad]: the robot's
    documented one, else home with the centre home + A (the ``home`` variant)."""
    if desc.static_arm_pose:
        return np.array([desc.static_arm_pose[j] for j in desc.arm_joints])
    pose = np.array([desc.home[j] for j in desc.arm_joints])
    pose[0] += amplitude_rad
    return pose


def home_variant_centre(desc: RobotDescription, amplitude_rad: float, freq_hz: float) -> float:
    """The SAA centre [rad] of the ``home`` variant (the swing from home, as fitted)."""
    from quadarm.experiments.static_arm import arm_trajectory

    cfg = StaticArmConfig(freq_hz=freq_hz, amplitude_rad=amplitude_rad, arm_pose="home")
    return float(arm_trajectory(cfg, desc)[1]["swing_centre_rad"])


def centre_range(desc: RobotDescription, amplitude_rad: float) -> tuple[float, float]:
    """The SAA centres [rad] whose ±A swing stays ``FIT_MARGIN_RAD`` inside the joint range."""
    lim = desc.limits[desc.arm_joints[0]]
    lo, hi = lim.lower + amplitude_rad + FIT_MARGIN_RAD, lim.upper - amplitude_rad - FIT_MARGIN_RAD
    if lo > hi:
        raise ConfigError(
            f"amplitude_rad {amplitude_rad} rad does not fit {desc.arm_joints[0]}'s range "
            f"{lim.lower:.3f} … {lim.upper:.3f} rad; valid: ≤ "
            f"{(lim.upper - lim.lower) / 2 - FIT_MARGIN_RAD:.3f} rad"
        )
    return lo, hi


class RigidTrunk:
    """The whole-body CoM over a swing with the trunk held in the standing pose."""

    def __init__(self, desc: RobotDescription) -> None:
        self.robot = RobotModel(desc)
        r = self.robot
        self.q0 = r.home_q()
        self.joints0 = r.joints_of(self.q0)
        self.arm = r.arm_slice
        pin.forwardKinematics(r.model, r.data, self.q0)
        pin.updateFramePlacements(r.model, r.data)
        feet = [
            r.data.oMf[r.model.getFrameId(desc.foot_frames[leg])].translation[2]
            for leg in desc.legs
        ]
        self.floor_z = float(min(feet)) - desc.foot_radius
        names = (*desc.arm_links, desc.ee_frame)
        self._frames = [r.model.getFrameId(n) for n in names if r.model.existFrame(n)]

    def swing(
        self, pose: np.ndarray, centre: float, amplitude: float, samples: int = SWING_SAMPLES
    ) -> tuple[float, float]:
        """``(CoM-Y peak to peak [m], smallest floor clearance of the arm [m])`` over SAA =
        centre ± amplitude with the other arm joints at ``pose``."""
        r = self.robot
        joints = self.joints0.copy()
        joints[self.arm] = pose
        ys, clearance = [], np.inf
        for th in np.linspace(centre - amplitude, centre + amplitude, samples):
            joints[self.arm.start] = th
            q = r.q_from(joints, self.q0[:3], self.q0[3:7])
            ys.append(float(pin.centerOfMass(r.model, r.data, q)[1]))
            pin.framesForwardKinematics(r.model, r.data, q)
            z = min(float(r.data.oMf[f].translation[2]) for f in self._frames)
            clearance = min(clearance, z - self.floor_z)
        return float(np.ptp(ys)), float(clearance)


def smallest_rigid(
    rigid: RigidTrunk,
    desc: RobotDescription,
    centre: float,
    amplitude: float,
    samples: int,
    seed: int = 0,
) -> dict[str, Any]:
    """The held pose (uniform random samples in the joint ranges) with the smallest rigid-trunk
    CoM-Y peak to peak at ``centre`` among those whose arm stays ``FLOOR_CLEARANCE_M`` above
    the floor (screened on 9 swing samples, reported on the full swing)."""
    lower, upper = desc.arm_range()
    rng = np.random.default_rng(seed)
    best, best_pose = np.inf, None
    for _ in range(samples):
        p = rng.uniform(lower, upper)
        v, clearance = rigid.swing(p, centre, amplitude, samples=9)
        if clearance >= FLOOR_CLEARANCE_M and v < best:
            best, best_pose = v, p
    if best_pose is None:
        return {"centre_rad": centre, "p2p_m": float("nan"), "pose_rad": None}
    best_pose[0] = centre  # the swing's centre (the sample's own SAA angle is not used)
    v, clearance = rigid.swing(best_pose, centre, amplitude)
    return {
        "centre_rad": centre,
        "p2p_m": v,
        "clearance_m": clearance,
        "pose_rad": dict(zip(desc.arm_joints, best_pose.tolist(), strict=True)),
    }


def closed_loop_p2p(
    robot: str,
    pose: np.ndarray,
    freq_hz: float,
    optimization: bool,
    duration_s: float = 12.0,
    amplitude_rad: float = 0.5,
    setup: RobotSetup | None = None,
    world: str = "oracle",
) -> dict[str, Any]:
    """Experiment A at ``pose`` (SAA: the centre) in ``world`` (unless ``setup`` is given): its
    metrics (``com_y_rms_p2p_m`` …); the run's files go to a temporary folder."""
    from quadarm.experiments.runner import run
    from quadarm.experiments.static_arm import EXPERIMENT

    config = StaticArmConfig(
        freq_hz=freq_hz,
        amplitude_rad=amplitude_rad,
        duration_s=duration_s,
        optimization=optimization,
        arm_q=tuple(float(v) for v in pose),
        setup=setup or RobotSetup(robot=robot, world=world),  # type: ignore[arg-type]
    )
    config = replace(
        config, setup=replace(config.setup, plant=replace(config.setup.plant, meshes=False))
    )
    with tempfile.TemporaryDirectory(prefix="quadarm-t2s-") as tmp:
        return run(EXPERIMENT, config, Path(tmp) / "run", progress=False)


def calibrate_centre(
    robot: str = "hyq-hyarm",
    target_m: float = PAPER_TABLE_II[0.7][1],
    freq_hz: float = 0.7,
    duration_s: float = 12.0,
    amplitude_rad: float = 0.5,
    tol_rad: float = 0.005,
    world: str = "oracle",
) -> dict[str, Any]:
    """The SAA centre [rad] (rounded to 0.01) at which the closed-loop *without*-optimization
    CoM-Y value at ``freq_hz`` equals ``target_m`` (default: Table II's 0.7 Hz cell), the held
    joints at the robot's experiment pose; bisection over the range the swing fits in (the
    value falls as the centre turns the arm from forward to the side: the arm's CoM then moves
    along X more than along Y). Returns the centre, the value there and every evaluation;
    ``matched`` is False where no centre in the range reaches ``target_m`` (then the centre is
    the end whose value lies nearer the target: the range's closest, not a crossing)."""
    desc = describe(RobotSetup(robot=robot))
    pose = experiment_pose(desc, amplitude_rad)
    lo, hi = centre_range(desc, amplitude_rad)
    evals: list[tuple[float, float]] = []

    def value(c: float) -> float:
        p = pose.copy()
        p[0] = c
        v = float(
            closed_loop_p2p(robot, p, freq_hz, False, duration_s, amplitude_rad, world=world)[
                "com_y_rms_p2p_m"
            ]
        )
        evals.append((c, v))
        return v

    v_lo, v_hi = value(lo), value(hi)
    if not min(v_lo, v_hi) <= target_m <= max(v_lo, v_hi):
        c, v = min(((lo, v_lo), (hi, v_hi)), key=lambda e: abs(e[1] - target_m))
        return {
            "matched": False,
            "centre_rad": round(c, 2),
            "value_m": v,
            "target_m": target_m,
            "range_rad": [lo, hi],
            "evaluations": evals,
        }
    rising = v_hi > v_lo
    while hi - lo > tol_rad:
        mid = 0.5 * (lo + hi)
        if (value(mid) < target_m) == rising:
            lo = mid
        else:
            hi = mid
    centre = round(0.5 * (lo + hi), 2)
    return {
        "matched": True,
        "centre_rad": centre,
        "value_m": value(centre),
        "target_m": target_m,
        "evaluations": evals,
    }


def analyze(config: SensitivityConfig) -> dict[str, Any]:
    """Rigid-trunk CoM-Y peak to peak against the SAA centre (for the experiment pose and one
    held joint at each end of its range) and against each held joint (at the pose's centre),
    plus closed-loop values at ``config.closed_loop`` centres."""
    desc = describe(RobotSetup(robot=config.robot))
    a = config.amplitude_rad
    rigid = RigidTrunk(desc)
    pose = experiment_pose(desc, a)
    lo, hi = centre_range(desc, a)
    centres = np.linspace(lo, hi, config.centres)
    joints = desc.arm_joints
    variants: dict[str, np.ndarray] = {"experiment pose": pose}
    for j in range(1, desc.n_arm):
        lim = desc.limits[joints[j]]
        for end, v in (("lower", lim.lower), ("upper", lim.upper)):
            p = pose.copy()
            p[j] = v
            variants[f"{joints[j]} at its {end} limit ({v:.2f})"] = p
    by_centre = {}
    for name, p in variants.items():
        rows = [rigid.swing(p, float(c), a) for c in centres]
        by_centre[name] = {"p2p_m": [r[0] for r in rows], "clearance_m": [r[1] for r in rows]}
    by_joint = {}
    c0 = float(np.clip(pose[0], lo, hi))
    for j in range(1, desc.n_arm):
        lim = desc.limits[joints[j]]
        values = np.linspace(lim.lower, lim.upper, config.joint_samples)
        rows = []
        for v in values:
            p = pose.copy()
            p[j] = v
            rows.append(rigid.swing(p, c0, a))
        by_joint[joints[j]] = {
            "angle_rad": values.tolist(),
            "p2p_m": [r[0] for r in rows],
            "clearance_m": [r[1] for r in rows],
            "held_rad": float(pose[j]),
        }
    closed = []
    # evenly over the range, plus the pose's own centre unless it is one of them (to rounding:
    # hyq-hyarm's centre is the range's end)
    at = np.linspace(lo, hi, config.closed_loop) if config.closed_loop > 1 else np.array([])
    if config.closed_loop and not np.any(np.isclose(at, c0, rtol=0.0, atol=1e-9)):
        at = np.sort(np.append(at, c0))
    for c in at:
        p = pose.copy()
        p[0] = float(c)
        row: dict[str, Any] = {"centre_rad": float(c)}
        for opt in (True, False):
            m = closed_loop_p2p(
                config.robot, p, config.freq_hz, opt, config.duration_s, a, world=config.world
            )
            row["with" if opt else "without"] = float(m["com_y_rms_p2p_m"])
            row["fell_" + ("with" if opt else "without")] = bool(m["fell"])
        closed.append(row)
    home_c = home_variant_centre(desc, a, config.freq_hz)
    smallest = (
        smallest_rigid(rigid, desc, float(np.clip(home_c, lo, hi)), a, config.pose_samples)
        if config.pose_samples
        else None
    )
    paper = PAPER_TABLE_II.get(round(config.freq_hz, 1))
    return {
        "robot": desc.name,
        "mount": desc.mount.name,
        "world": config.world,
        "amplitude_rad": a,
        "freq_hz": config.freq_hz,
        "saa": joints[0],
        "centre_range_rad": [lo, hi],
        "pose_rad": dict(zip(joints, (float(v) for v in pose), strict=True)),
        "pose_is_documented": bool(desc.static_arm_pose),
        "home_variant_centre_rad": home_c,
        "smallest_rigid_at_home_centre": smallest,
        "centres_rad": centres.tolist(),
        "rigid_by_centre": by_centre,
        "rigid_by_joint": by_joint,
        "closed_loop": closed,
        "paper_with_m": None if paper is None else paper[0],
        "paper_without_m": None if paper is None else paper[1],
        "floor_clearance_m": FLOOR_CLEARANCE_M,
    }
