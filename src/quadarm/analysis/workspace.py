"""Workspace of the arm on each mount: the paper's Section III-C (Figs. 3–4), measured.

For one :class:`~quadarm.robots.mounts.Mount`:

1. the arm's joint space is sampled within the Table I ranges (:func:`sample_joints`: a
   scrambled Sobol sequence over all six joints, each joint held at a limit with probability
   :data:`LIMIT_FRACTION` per side, so that the faces of the joint box, whose images bound the
   workspace, get samples of their own);
2. a batched forward kinematics of the six z-axis joints (:func:`arm_fk`) gives the joint
   origins and the end effector (EE) in the trunk frame B;
3. configurations in which an arm link hits the trunk box, a leg at the standing pose or the
   ground are discarded (:func:`collision_free`);
4. the remaining EE positions are voxelised, one-voxel gaps between samples closed, and the set
   measured (:func:`measure`).

Collision rules (``docs/workspace.md`` explains them):

* every arm link after ``shoulder_aa`` is its capsule (segment and ``capsule_radius``); against
  the trunk and the legs it is approximated by spheres at most half a radius apart;
* ``shoulder_aa`` is not checked: it only spins about the SAA axis, so it fills the same place in
  every configuration (a property of the mount, not of a configuration). Nor are the first
  :data:`SHOULDER_CLEARANCE` metres of ``shoulder_fe`` checked against the trunk: they turn about
  the SFE centre, which the mount fixes;
* trunk: the box :data:`~quadarm.robots.hyq.TRUNK_BOX`; legs at ``home``: capsules HAA→HFE,
  HFE→KFE (upper-leg radius), KFE→foot (the file's lower-leg radius) and the foot sphere;
* ground: the plane through the lowest foot point at ``home``; every checked link's capsule must
  stay above it (touching allowed; exact for capsules).

The ground is *reached* where the hand (the ``wrist_fe`` capsule, which carries the EE frame on
its axis) touches it: its lowest point less than one voxel above the ground.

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

import numpy as np

from quadarm.analysis.workspace_geometry import (
    ARM_PLACEMENTS,
    LIMIT_FRACTION,
    Q_LOWER,
    Q_UPPER,
    SHOULDER_CLEARANCE,
    TIP_XYZ,
    ArmPoints,
    Capsule,
    LegChain,
    Obstacles,
    Placement,
    arm_fk,
    arm_reach,
    box_signed_distance,
    chain_fk_z,
    collision_free,
    hand_contacts,
    joint_batches,
    leg_chains,
    leg_radii,
    lower_leg_radius,
    sample_joints,
    segment_distance,
    standing_obstacles,
)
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
from quadarm.errors import ConfigError, check_positive, check_range
from quadarm.robots.mounts import MOUNTS, Mount, get_mount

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
    """

    mount: Mount
    grid: VoxelGrid
    occupancy: np.ndarray
    ground: np.ndarray
    p_ee_B: np.ndarray
    obstacles: Obstacles
    metrics: Metrics


def measure(occ: np.ndarray, ground: np.ndarray, grid: VoxelGrid, obstacles: Obstacles) -> Metrics:
    """The metrics of a workspace: voxels ``occ`` and ground-contact cells ``ground``."""
    voxel = grid.voxel
    regions = region_volumes(occ, grid, obstacles.trunk_half)
    left, right = leg_swing(grid, "LF"), leg_swing(grid, "RF")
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


def analyse_mount(
    mount: Mount,
    samples: int = DEFAULT_SAMPLES,
    voxel: float = DEFAULT_VOXEL,
    seed: int = 0,
    plot_points: int = 30_000,
) -> MountWorkspace:
    """Sample, filter and measure the workspace of ``mount`` (see the module docstring)."""
    t0 = time.perf_counter()
    obstacles = standing_obstacles()
    grid = VoxelGrid.around(mount.xyz, arm_reach(), voxel, obstacles.ground_z)
    occ = np.zeros(grid.shape, dtype=bool)
    stride = max(samples // plot_points, 1)

    def batch(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        arm = arm_fk(q, mount)
        ok = collision_free(arm, obstacles)
        free = ArmPoints(arm.p_joints_B[ok], arm.p_ee_B[ok], arm.p_tip_B[ok])
        return free.p_ee_B, hand_contacts(free, obstacles.ground_z, voxel)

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
        for q in joint_batches(samples, seed):
            pending.append(pool.submit(batch, q))
            if len(pending) > 2 * _THREADS:  # bounded memory: a few batches in flight
                collect(pending.popleft().result())
        while pending:
            collect(pending.popleft().result())
    occ = close_gaps(occ)
    ground = ground_cells(np.concatenate(contacts), grid)
    metrics = measure(occ, ground, grid, obstacles)
    metrics.update(
        collision_free_fraction=n_free / samples,
        samples=samples,
        voxel_m=voxel,
        seconds=time.perf_counter() - t0,
    )
    return MountWorkspace(mount, grid, occ, ground, np.concatenate(kept), obstacles, metrics)


# ---------------------------------------------------------------------------------------------
# Configuration and run


@dataclass(frozen=True)
class WorkspaceConfig:
    """Workspace analysis of the arm mounts (paper Section III-C).

    Attributes:
        mount: a paper mount name, a .toml/.json mount file, or ``all`` (the three paper mounts).
        samples: joint-space samples per mount (boundary-weighted Sobol within Table I).
        voxel: voxel edge [m].
        out: folder for metrics.json and the figures; nothing is written when None.
        seed: seed of the Sobol scrambling.
    """

    mount: str = "all"
    samples: int = DEFAULT_SAMPLES
    voxel: float = DEFAULT_VOXEL
    out: Path | None = None
    seed: int = 0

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

    def mounts(self) -> tuple[Mount, ...]:
        """The mounts to analyse (an unknown name raises UnknownNameError from get_mount)."""
        if self.mount == "all":
            return tuple(MOUNTS.values())
        return (get_mount(self.mount),)


def analyse(config: WorkspaceConfig) -> dict[str, MountWorkspace]:
    """Every mount of ``config`` analysed, keyed by mount name."""
    return {
        m.name: analyse_mount(m, config.samples, config.voxel, config.seed) for m in config.mounts()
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
    mount: Mount, samples: Sequence[int], voxel: float = DEFAULT_VOXEL, seed: int = 0
) -> list[Metrics]:
    """Metrics of ``mount`` at each sample count (the study in ``docs/workspace.md``)."""
    return [analyse_mount(mount, n, voxel, seed).metrics for n in samples]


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


#: The analysis API, including what :mod:`workspace_geometry` and :mod:`workspace_voxels` define.
__all__ = [
    "ARM_PLACEMENTS",
    "DEFAULT_SAMPLES",
    "DEFAULT_VOXEL",
    "LEG_SWING_SAMPLES",
    "LIMIT_FRACTION",
    "METRIC_KEYS",
    "Q_LOWER",
    "Q_UPPER",
    "SHOULDER_CLEARANCE",
    "TIP_XYZ",
    "ArmPoints",
    "Capsule",
    "LegChain",
    "Metrics",
    "MountWorkspace",
    "Obstacles",
    "Placement",
    "VoxelGrid",
    "WorkspaceConfig",
    "analyse",
    "analyse_mount",
    "arm_fk",
    "arm_reach",
    "ball",
    "box_signed_distance",
    "chain_fk_z",
    "close_gaps",
    "close_gaps_2d",
    "collision_free",
    "convergence",
    "ground_cells",
    "hand_contacts",
    "joint_batches",
    "lateral_symmetry",
    "leg_chains",
    "leg_radii",
    "leg_swing",
    "lower_leg_radius",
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
    "write_metrics",
]
