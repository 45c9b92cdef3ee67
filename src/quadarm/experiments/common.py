"""What every experiment builds the same way: plant, model, controllers, standing reference."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from quadarm.control.arm import NoArm, make_arm_controller
from quadarm.control.platform import JointPdStance, PlatformConfig, PlatformController
from quadarm.control.state import model_state
from quadarm.control.tde import TdeConfig
from quadarm.control.wholebody import WholeBodyController
from quadarm.errors import ConfigError
from quadarm.experiments.world import (
    WORLD_DEFAULTS,
    BaseState,
    World,
    WorldDefaults,
    check_world,
)
from quadarm.interfaces import Measurement, PayloadEstimatorRole, Reference
from quadarm.model.robot_model import RobotModel
from quadarm.planning.arm_trajectories import ArmTrajectory
from quadarm.robots.description import RobotDescription, build_description
from quadarm.robots.registry import load_robot, resolve
from quadarm.sim.config import PlantConfig
from quadarm.sim.plant import Plant
from quadarm.sim.sensing import EstimatedSensing, SensingConfig, make_estimated_sensing

#: Rated payload [kg] of a description that does not state one (HyArm's, Section III-B).
DEFAULT_RATED_PAYLOAD_KG = 10.0


def default_mount(robot: str) -> str:
    """The arm mount ``robot`` uses unless told otherwise (the registry's; a robot shipped as
    one file: ``file``); refuses an unknown robot with one line."""
    if robot.endswith(".toml"):
        return load_robot(robot).mount.name
    entry = resolve(robot)
    if entry.urdf:
        return "file"
    if entry.arm is None:
        return "none"
    return entry.default_mount or "front-top"


@dataclass(frozen=True)
class RobotSetup:
    """The robot and its controllers, shared by the experiments' configs.

    ``mount=None`` is resolved to the robot's default mount when the setup is made, so a made
    setup always names its mount.

    Attributes:
        robot: robot name of ``quadarm robots`` (hyq-hyarm: HyQ with HyArm, the paper's robot;
            b1-z1, anymal-kinova, BASE+ARM) or a robot .toml file.
        mount: arm mount name or file (default: the robot's own; elbow-up for hyq-hyarm,
            front-top for compositions, ``file`` for robots shipped as one file).
        plant: plant configuration (friction, actuator lag, sensor noise: all on by default).
        platform: platform controller gains (left at the defaults: the robot's derived ones,
            :mod:`quadarm.control.tuning`).
        tde: time-delay arm controller settings (defaults: the robot's derived M̄).
        world: realistic (base-state estimator on real sensors, model error 0.05, floor
            friction 0.9 against the QP's 0.6) or oracle (the plant's base state, the plant is
            the model, floor friction 1.0); see docs/worlds.md.
        model_error: F, the plant's link masses, CoMs and inertias differ from the
            controller's model by a ±F seeded draw (default: the world's, 0.05 or 0).
        base_state: what the controller's base pose and velocity come from: estimator (real
            sensors and the EKF) or truth (the plant's values) (default: the world's).
        floor_friction: the plant's floor friction coefficient (default: the world's, 0.9 or
            1.0; the GRF QP keeps its own μ).
        sensing: real sensors and EKF settings of the estimator (Python only).
    """

    robot: str = "hyq-hyarm"
    mount: str | None = None
    plant: PlantConfig = field(default_factory=PlantConfig)
    platform: PlatformConfig = field(default_factory=PlatformConfig)
    tde: TdeConfig = field(default_factory=TdeConfig)
    world: World = "realistic"
    model_error: float | None = None
    base_state: BaseState | None = None
    floor_friction: float | None = None
    sensing: SensingConfig = field(default_factory=SensingConfig)

    def __post_init__(self) -> None:
        if self.mount is None:
            object.__setattr__(self, "mount", default_mount(self.robot))
        else:
            default_mount(self.robot)  # refuses an unknown robot
        check_world(self.world)
        if self.base_state not in (None, "estimator", "truth"):
            raise ConfigError(f"base_state={self.base_state!r} is unknown; valid: estimator, truth")
        self.plant_config()  # checks model_error and floor_friction

    @property
    def defaults(self) -> WorldDefaults:
        """What the world sets where this setup leaves a value unset."""
        return WORLD_DEFAULTS[self.world]

    @property
    def uses_estimator(self) -> bool:
        """Whether the controller's base state comes from the EKF on real sensors."""
        base = self.base_state if self.base_state is not None else self.defaults.base_state
        return base == "estimator"

    def plant_config(self, seed: int | None = None) -> PlantConfig:
        """The plant of this setup in its world: ``plant`` with the model error and floor
        friction set (an explicit value here, else one set in ``plant`` away from its default,
        else the world's) and, where given, the seed."""
        p = self.plant
        d = self.defaults
        nominal = PlantConfig()
        error = self.model_error
        if error is None:
            error = p.model_error if p.model_error != nominal.model_error else d.model_error
        mu = self.floor_friction
        if mu is None:
            explicit = p.floor_friction != nominal.floor_friction
            mu = p.floor_friction if explicit else d.floor_friction
        return replace(
            p, model_error=error, floor_friction=mu, seed=p.seed if seed is None else seed
        )


def make_sensing(setup: RobotSetup, plant: Plant) -> EstimatedSensing | None:
    """The estimator of ``setup``'s world on ``plant`` (``None``: the controller is given the
    plant's base state)."""
    return make_estimated_sensing(plant, setup.sensing) if setup.uses_estimator else None


def describe(setup: RobotSetup) -> RobotDescription:
    """The description of ``setup``'s robot on its mount (the one place experiments get it)."""
    # "file": as mounted in the robot's file; "none": a base alone
    mount = None if setup.mount in (None, "file", "none") else setup.mount
    return build_description(mount, robot=setup.robot)


def robot_configs(
    setup: RobotSetup,
) -> tuple[RobotDescription, PlatformConfig, TdeConfig]:
    """The description and the controller settings of ``setup``: a setting left at its default
    is the robot's derived one (:mod:`quadarm.control.tuning`; identical for hyq-hyarm)."""
    from quadarm.control.tuning import tuning

    desc = describe(setup)
    tu = tuning(desc, setup.plant.armature)
    platform = tu.platform if setup.platform == PlatformConfig() else setup.platform
    tde = tu.tde if setup.tde == TdeConfig() else setup.tde
    return desc, platform, tde


def rated_payload_kg(desc: RobotDescription) -> float:
    """The arm's rated payload [kg]: the description's, else HyArm's 10 kg."""
    return float(getattr(desc, "rated_payload_kg", DEFAULT_RATED_PAYLOAD_KG))


def build_system(
    setup: RobotSetup,
    optimization: bool = True,
    arm_controller: str = "tde",
    seed: int | None = None,
    payload_estimator: PayloadEstimatorRole | None = None,
) -> tuple[Plant, RobotModel, WholeBodyController]:
    """Plant, the controller's model and the whole-body controller."""
    from quadarm.control.tuning import tuning

    desc, platform_cfg, tde_cfg = robot_configs(setup)
    plant = Plant(desc, setup.plant_config(seed))
    robot = RobotModel(desc)
    if optimization:
        platform: PlatformController | JointPdStance = PlatformController(robot, platform_cfg)
    else:
        platform = JointPdStance(robot, tuning(desc, setup.plant.armature).joint_pd)
    arm = NoArm() if desc.n_arm == 0 else make_arm_controller(arm_controller, tde_cfg)
    return plant, robot, WholeBodyController(robot, platform, arm, payload_estimator)


class StandingReference:
    """Stand still: CoM and trunk orientation held at their initial values, feet where they are,
    the arm following ``arm`` (a trajectory of time)."""

    def __init__(self, robot: RobotModel, meas: Measurement, arm: ArmTrajectory) -> None:
        s = model_state(robot, meas)
        yaw = np.arctan2(s.R[1, 0], s.R[0, 0])
        c, si = np.cos(yaw), np.sin(yaw)
        self.ref = Reference(
            com_W=s.com_W.copy(),
            com_vel_W=np.zeros(3),
            R_base_W=np.array([[c, -si, 0.0], [si, c, 0.0], [0.0, 0.0, 1.0]]),
            w_base_W=np.zeros(3),
            arm_q=arm.q_hold.copy(),
            arm_qd=np.zeros_like(arm.q_hold),
            arm_qdd=np.zeros_like(arm.q_hold),
            feet_W=s.feet_W.copy(),
        )
        self.arm = arm

    def __call__(self, t: float, meas: Measurement) -> Reference:
        self.ref.arm_q, self.ref.arm_qd, self.ref.arm_qdd = self.arm(t)
        return self.ref


def home_arm(robot: RobotModel) -> np.ndarray:
    """The arm's home angles [rad], one per arm joint."""
    return np.array([robot.desc.home[j] for j in robot.desc.arm_joints])


def require_arm(setup: RobotSetup, experiment: str) -> None:
    """Refuse, in one line, an experiment that needs an arm on a robot without one."""
    if describe(setup).n_arm == 0:
        raise ConfigError(
            f"robot {setup.robot!r} has no arm; experiment {experiment} needs one (valid on it: "
            "static-arm, which then stands still, and walk)"
        )
