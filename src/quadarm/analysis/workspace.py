"""Workspace of the arm on each mount: the paper's Section III-C (Figs. 3–4), measured, and the
same measurement for any robot of the registry.

For one robot on one :class:`~quadarm.robots.mounts.Mount` (its description, read by
:func:`~quadarm.analysis.workspace_robot.workspace_robot` through a fixed-base Pinocchio model):

1. the arm's joint space is sampled within its ranges (:func:`joint_batches`: a scrambled Sobol
   sequence over all arm joints, each joint held at a limit with probability
   :data:`LIMIT_FRACTION` per side, so that the faces of the joint box, whose images bound the
   workspace, get samples of their own);
2. a batched forward kinematics of the arm chain (:func:`arm_fk`) gives the joint origins and
   the end effector (EE) in the trunk frame B;
3. configurations in which an arm link hits the trunk box, a leg at the standing pose or the
   ground are discarded (:func:`collision_free`);
4. the remaining EE positions are voxelised, one-voxel gaps between samples closed, and the set
   measured (:func:`measure`).

Collision rules (``docs/workspace.md`` explains them):

* every arm link after the first is its capsule (the segment from its joint to the next, the
  last one to the end of its collision cylinder or the EE; the radius of its collision
  geometry); against the trunk and the legs it is approximated by spheres at most half a radius
  apart;
* the first link (HyArm: ``shoulder_aa``) is not checked: it only spins about the first joint's
  axis, so it fills the same place in every configuration (a property of the mount, not of a
  configuration). Nor are the first :data:`SHOULDER_CLEARANCE` metres of the second link
  (HyArm: ``shoulder_fe``) checked against the trunk: they turn about the second joint (SFE),
  which the mount fixes;
* trunk: the description's collision box (``desc.trunk_box``); legs at ``home``: capsules
  HAA→HFE, HFE→KFE, KFE→foot (radii from the legs' collision geometry) and the foot sphere;
* ground: the plane through the lowest foot point at ``home``; every checked link's capsule must
  stay above it (touching allowed; exact for capsules).

The ground is *reached* where the hand (the last link's capsule, which carries the EE frame)
touches it: its lowest point less than one voxel above the ground.

Plotting lives in :mod:`quadarm.analysis.workspace_plots`.
"""

from __future__ import annotations

import json
import time
from collections import deque
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from quadarm.analysis.workspace_geometry import (
    LIMIT_FRACTION,
    SHOULDER_CLEARANCE,
    ArmChain,
    ArmPoints,
    Capsule,
    LegChain,
    Obstacles,
    Placement,
    arm_fk,
    box_signed_distance,
    chain_fk,
    chain_fk_z,
    collision_free,
    hand_contacts,
    joint_batches,
    sample_joints,
    segment_distance,
    standing_obstacles,
)
from quadarm.analysis.workspace_kernel import arm_points, free_mask
from quadarm.analysis.workspace_robot import DEFAULT_RADIUS, WorkspaceRobot, workspace_robot
from quadarm.analysis.workspace_voxels import (
    LEG_SWING_SAMPLES,
    VoxelGrid,
    ball,
    close_gaps,
    close_gaps_2d,
    ground_cells,
    lateral_symmetry,
    leg_swing,
    region_volumes,
    uniformity,
    volume,
)
from quadarm.errors import ConfigError, DescriptionError, check_positive, check_range
from quadarm.robots.mounts import MOUNTS, Mount

if TYPE_CHECKING:
    from quadarm.robots.description import RobotDescription

#: The paper's robot: ``mount="all"`` means its three mounts; any other robot's is its own.
PAPER_ROBOT = "hyq-hyarm"
#: Default joint-space samples per mount: doubling it changes each metric by ≤ 2 % of its value
#: (small regions: by < 0.001 m³); the convergence study is in ``docs/workspace.md``.
DEFAULT_SAMPLES = 2**21
#: Default voxel edge [m].
DEFAULT_VOXEL = 0.02
_THREADS = 2

#: Keys of every mount's metrics (``metrics.json``), in table order.
METRIC_KEYS: tuple[str, ...] = (
    "volume_m3",
    "front_volume_m3",
    "above_volume_m3",
    "below_volume_m3",
    "front_above_volume_m3",
    "uniformity",
    "lateral_symmetry",
    "ground_reach_area_m2",
    "reaches_ground",
    "leg_overlap_m3",
    "leg_overlap_left_m3",
    "leg_overlap_right_m3",
    "collision_free_fraction",
    "samples",
    "voxel_m",
    "seconds",
)

Metrics = dict[str, float | int | bool]


# ---------------------------------------------------------------------------------------------
# One mount


@dataclass(frozen=True)
class MountWorkspace:
    """The workspace of one mount: its voxels, a sample of EE points and the metrics.

    Attributes:
        mount: the mount analysed.
        grid: the voxel grid.
        occupancy: the workspace voxels (after gap closing).
        ground: the x-y cells where the hand touches the ground (after gap closing).
        p_ee_B: a subsample of the collision-free EE positions (for figures) [m].
        obstacles: trunk, legs and ground used by the collision filter.
        metrics: see ``docs/workspace.md`` (keys :data:`METRIC_KEYS`).
        robot: the robot's registry name.
    """

    mount: Mount
    grid: VoxelGrid
    occupancy: np.ndarray
    ground: np.ndarray
    p_ee_B: np.ndarray
    obstacles: Obstacles
    metrics: Metrics
    robot: str = PAPER_ROBOT


def measure(
    occ: np.ndarray,
    ground: np.ndarray,
    grid: VoxelGrid,
    obstacles: Obstacles,
    legs: dict[str, LegChain],
) -> Metrics:
    """The metrics of a workspace: voxels ``occ`` and ground-contact cells ``ground``; the front
    legs' swing volumes from ``legs`` (``LF``, ``RF``)."""
    voxel = grid.voxel
    regions = region_volumes(occ, grid, obstacles.trunk_half, obstacles.trunk_centre)
    left, right = leg_swing(grid, legs["LF"]), leg_swing(grid, legs["RF"])
    area = float(np.count_nonzero(ground)) * voxel**2
    return {
        "volume_m3": volume(occ, voxel),
        **regions,
        "uniformity": uniformity(
            regions["front_volume_m3"], regions["above_volume_m3"], regions["below_volume_m3"]
        ),
        "lateral_symmetry": lateral_symmetry(occ),
        "ground_reach_area_m2": area,
        "reaches_ground": area > 0,
        "leg_overlap_m3": volume(occ & (left | right), voxel),
        "leg_overlap_left_m3": volume(occ & left, voxel),
        "leg_overlap_right_m3": volume(occ & right, voxel),
    }


def analyse_robot(
    desc: RobotDescription,
    samples: int = DEFAULT_SAMPLES,
    voxel: float = DEFAULT_VOXEL,
    seed: int = 0,
    plot_points: int = 30_000,
    compiled: bool = True,
) -> MountWorkspace:
    """Sample, filter and measure the workspace of the robot ``desc`` on its mount (see the
    module docstring). ``compiled``: the kinematics and collision tests of
    :mod:`~quadarm.analysis.workspace_kernel` (False: the NumPy functions, the reference)."""
    t0 = time.perf_counter()
    robot = workspace_robot(desc)
    chain, obstacles = robot.arm, robot.obstacles
    grid = VoxelGrid.around(chain.base_xyz, chain.reach(), voxel, obstacles.ground_z)
    occ = np.zeros(grid.shape, dtype=bool)
    stride = max(samples // plot_points, 1)
    hand_radius = float(chain.radii[-1])

    fk, free_of = (arm_points, free_mask) if compiled else (arm_fk, collision_free)

    def batch(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        arm = fk(q, chain)
        ok = free_of(arm, obstacles, chain.radii)
        free = ArmPoints(arm.p_joints_B[ok], arm.p_ee_B[ok], arm.p_tip_B[ok])
        return free.p_ee_B, hand_contacts(free, obstacles.ground_z, voxel, hand_radius)

    n_free = 0
    kept: list[np.ndarray] = []
    contacts: list[np.ndarray] = []

    def collect(result: tuple[np.ndarray, np.ndarray]) -> None:
        nonlocal n_free
        p_ee, p_contact = result
        n_free += len(p_ee)
        grid.mark(occ, p_ee)
        kept.append(p_ee[::stride])
        contacts.append(p_contact)

    with ThreadPoolExecutor(_THREADS) as pool:  # numpy releases the GIL in the heavy parts
        pending: deque[Future[tuple[np.ndarray, np.ndarray]]] = deque()
        for q in joint_batches(samples, chain.lower, chain.upper, seed):
            pending.append(pool.submit(batch, q))
            if len(pending) > 2 * _THREADS:  # bounded memory: a few batches in flight
                collect(pending.popleft().result())
        while pending:
            collect(pending.popleft().result())
    occ = close_gaps(occ)
    ground = ground_cells(np.concatenate(contacts), grid)
    metrics = measure(occ, ground, grid, obstacles, robot.legs)
    metrics.update(
        collision_free_fraction=n_free / samples,
        samples=samples,
        voxel_m=voxel,
        seconds=time.perf_counter() - t0,
    )
    return MountWorkspace(
        desc.mount, grid, occ, ground, np.concatenate(kept), obstacles, metrics, desc.name
    )


def analyse_mount(
    mount: Mount,
    samples: int = DEFAULT_SAMPLES,
    voxel: float = DEFAULT_VOXEL,
    seed: int = 0,
    plot_points: int = 30_000,
    robot: str = PAPER_ROBOT,
) -> MountWorkspace:
    """:func:`analyse_robot` of ``robot`` (default HyQ + HyArm) on ``mount``."""
    from quadarm.robots.description import build_description

    desc = build_description(mount, robot=robot)
    return analyse_robot(desc, samples, voxel, seed, plot_points)


# ---------------------------------------------------------------------------------------------
# Configuration and run


@dataclass(frozen=True)
class WorkspaceConfig:
    """Workspace analysis of the arm mounts (paper Section III-C), on any robot.

    Attributes:
        mount: ``all``, a mount name of the robot, or a .toml/.json mount file. ``all``: the
            three paper mounts for hyq-hyarm, the robot's own mount for any other robot.
        samples: joint-space samples per mount (boundary-weighted Sobol within the arm's ranges).
        voxel: voxel edge [m].
        out: folder for metrics.json and the figures; nothing is written when None.
        seed: seed of the Sobol scrambling.
        robot: the robot (a name of ``quadarm robots`` or a robot .toml file).
    """

    mount: str = "all"
    samples: int = DEFAULT_SAMPLES
    voxel: float = DEFAULT_VOXEL
    out: Path | None = None
    seed: int = 0
    robot: str = PAPER_ROBOT

    def __post_init__(self) -> None:
        if not isinstance(self.mount, str) or not self.mount.strip():
            raise ConfigError(f"mount={self.mount!r} must be a mount name, a mount file or 'all'")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int):
            raise ConfigError(f"samples={self.samples!r} must be an integer; valid: 1000 … 2**24")
        check_range("samples", self.samples, 1000, 2**24)
        if isinstance(self.voxel, bool) or not isinstance(self.voxel, int | float):
            raise ConfigError(f"voxel={self.voxel!r} must be a number [m]; valid: 0.005 … 0.1 m")
        check_positive("voxel", self.voxel, "m")
        check_range("voxel", self.voxel, 0.005, 0.1, "m")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed={self.seed!r} must be an integer ≥ 0")
        if isinstance(self.out, str):
            object.__setattr__(self, "out", Path(self.out))
        if self.out is not None and not isinstance(self.out, Path):
            raise ConfigError(f"out={self.out!r} must be a folder path or None")
        if not isinstance(self.robot, str) or not self.robot.strip():
            raise ConfigError(f"robot={self.robot!r} must be a robot name or a robot file")

    @property
    def paper_robot(self) -> bool:
        """The robot is the paper's (``all`` then means its three mounts)."""
        from quadarm.robots.registry import resolve

        return not self.robot.endswith(".toml") and resolve(self.robot).name == PAPER_ROBOT

    def descriptions(self) -> tuple[RobotDescription, ...]:
        """The robot on each mount to analyse (an unknown robot or mount raises
        UnknownNameError, a robot without an arm DescriptionError)."""
        from quadarm.robots.description import build_description

        if self.mount == "all":
            if self.paper_robot:
                return tuple(build_description(m, robot=self.robot) for m in MOUNTS.values())
            descs = (build_description(None, robot=self.robot),)
        else:
            mount = None if self.mount in ("file", "none") else self.mount
            descs = (build_description(mount, robot=self.robot),)
        if descs[0].n_arm == 0:
            raise DescriptionError(
                f"robot {self.robot!r} has no arm; the workspace analysis needs one (valid: a "
                "robot with an arm, e.g. hyq-hyarm, b1-z1, go2+z1)"
            )
        return descs

    def mounts(self) -> tuple[Mount, ...]:
        """The mounts to analyse."""
        return tuple(d.mount for d in self.descriptions())


def analyse(config: WorkspaceConfig) -> dict[str, MountWorkspace]:
    """Every mount of ``config`` analysed, keyed by mount name."""
    return {
        d.mount.name: analyse_robot(d, config.samples, config.voxel, config.seed)
        for d in config.descriptions()
    }


def write_metrics(metrics: dict[str, dict], out: Path) -> Path:
    """Write ``metrics.json`` (an object keyed by mount name) into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "metrics.json"
    path.write_text(json.dumps(metrics, indent=2) + "\n")
    return path


def run_workspace(config: WorkspaceConfig) -> dict[str, dict]:
    """Analyse the mounts; write ``metrics.json`` and the figures into ``config.out`` if given.

    Returns the metrics keyed by mount name (what ``metrics.json`` holds).
    """
    results = analyse(config)
    metrics = {name: dict(r.metrics) for name, r in results.items()}
    if config.out is not None:
        from quadarm.analysis.workspace_plots import write_figures

        write_metrics(metrics, config.out)
        write_figures(results, config.out)
    return metrics


_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("volume_m3", "V [m³]", "{:.3f}"),
    ("front_volume_m3", "front [m³]", "{:.3f}"),
    ("above_volume_m3", "above [m³]", "{:.3f}"),
    ("below_volume_m3", "below [m³]", "{:.3f}"),
    ("uniformity", "uniformity", "{:.2f}"),
    ("lateral_symmetry", "symmetry", "{:.2f}"),
    ("ground_reach_area_m2", "ground [m²]", "{:.3f}"),
    ("reaches_ground", "ground?", "{}"),
    ("leg_overlap_left_m3", "LF overlap [m³]", "{:.3f}"),
    ("leg_overlap_right_m3", "RF overlap [m³]", "{:.3f}"),
)


def _cell(value: object, fmt: str) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return fmt.format(value)


def ranking_table(metrics: dict[str, dict]) -> str:
    """The mounts' metrics as a markdown table, largest workspace first."""
    names = sorted(metrics, key=lambda n: -float(metrics[n].get("volume_m3", 0.0)))
    head = ["mount", *(label for _, label, _ in _COLUMNS)]
    rows = [[n, *(_cell(metrics[n].get(k), f) for k, _, f in _COLUMNS)] for n in names]
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    rule = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(head), rule, *(line(r) for r in rows)])


def convergence(
    mount: Mount,
    samples: Sequence[int],
    voxel: float = DEFAULT_VOXEL,
    seed: int = 0,
    robot: str = PAPER_ROBOT,
) -> list[Metrics]:
    """Metrics of ``mount`` at each sample count (the study in ``docs/workspace.md``)."""
    return [analyse_mount(mount, n, voxel, seed, robot=robot).metrics for n in samples]


def main(argv: Sequence[str] | None = None) -> dict[str, dict]:
    """``python -m quadarm.analysis.workspace [--out DIR] …``: run and print the table."""
    import tyro

    config = tyro.cli(WorkspaceConfig, args=argv)
    metrics = run_workspace(config)
    print(ranking_table(metrics))
    print(f"total {sum(float(m['seconds']) for m in metrics.values()):.1f} s")
    return metrics


if __name__ == "__main__":
    main()


#: The analysis API, including what :mod:`workspace_geometry`, :mod:`workspace_robot` and
#: :mod:`workspace_voxels` define.
__all__ = [
    "DEFAULT_RADIUS",
    "DEFAULT_SAMPLES",
    "DEFAULT_VOXEL",
    "LEG_SWING_SAMPLES",
    "LIMIT_FRACTION",
    "METRIC_KEYS",
    "PAPER_ROBOT",
    "SHOULDER_CLEARANCE",
    "ArmChain",
    "ArmPoints",
    "Capsule",
    "LegChain",
    "Metrics",
    "MountWorkspace",
    "Obstacles",
    "Placement",
    "VoxelGrid",
    "WorkspaceConfig",
    "WorkspaceRobot",
    "analyse",
    "analyse_mount",
    "analyse_robot",
    "arm_fk",
    "ball",
    "box_signed_distance",
    "chain_fk",
    "chain_fk_z",
    "close_gaps",
    "close_gaps_2d",
    "collision_free",
    "convergence",
    "ground_cells",
    "hand_contacts",
    "joint_batches",
    "lateral_symmetry",
    "leg_swing",
    "main",
    "measure",
    "ranking_table",
    "region_volumes",
    "run_workspace",
    "sample_joints",
    "segment_distance",
    "standing_obstacles",
    "uniformity",
    "volume",
    "workspace_robot",
    "write_metrics",
]
