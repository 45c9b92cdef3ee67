"""Figures of the mounts' workspaces, in the manner of the paper's Fig. 4.

Per mount: the X-Z, Y-Z and X-Y projections of the workspace voxels (shade: how many voxels the
line of sight crosses) with the trunk box, the legs at the standing pose, the ground and the
cells where the hand touches it, plus a 3D view of end-effector samples. One comparison figure
puts the mounts side by side. Matplotlib's object API is used (``Figure``, no pyplot state), so
nothing depends on or changes the global backend; files are rendered by Agg.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from mpl_toolkits.mplot3d.axes3d import Axes3D

from quadarm.analysis.workspace import MountWorkspace, Obstacles

#: (horizontal axis, vertical axis, name) of the three projections, trunk-frame axis indices.
VIEWS: tuple[tuple[int, int, str], ...] = ((0, 2, "X-Z"), (1, 2, "Y-Z"), (0, 1, "X-Y"))
_AXIS = "xyz"
_LEG_COLOURS = {"LF": "tab:green", "RF": "tab:red", "LH": "0.5", "RH": "0.5"}
#: The PNGs' resolution [dots per inch] (the experiments' figures' too).
PNG_DPI = 120


def _projection(ax: Axes, ws: MountWorkspace, h: int, v: int, title: str) -> None:
    depth_axis = 3 - h - v
    depth = ws.occupancy.sum(axis=depth_axis).astype(float)
    # depth's axes are (h, v) in increasing index order; imshow wants rows along v
    image = np.ma.masked_equal(depth.T if h < v else depth, 0.0)
    (h0, h1), (v0, v1) = ws.grid.extent(h), ws.grid.extent(v)
    ax.imshow(image, origin="lower", extent=(h0, h1, v0, v1), cmap="Blues", aspect="equal")
    _obstacles(ax, ws.obstacles, h, v)
    if (h, v) == (0, 1) and ws.ground.any():
        x, y = ws.grid.centres(0), ws.grid.centres(1)
        ax.contour(x, y, ws.ground.T.astype(float), levels=[0.5], colors="tab:orange")
    ax.plot(ws.mount.xyz[h], ws.mount.xyz[v], "k^", ms=5)
    ax.set_xlabel(f"{_AXIS[h]} [m]")
    ax.set_ylabel(f"{_AXIS[v]} [m]")
    ax.set_title(title, fontsize=9)
    _limits(ax, ws, h, v)


def _limits(ax: Axes, ws: MountWorkspace, h: int, v: int) -> None:
    """Axis limits holding the workspace, the trunk, the legs (and the ground line)."""
    occupied = np.nonzero(ws.occupancy.any(axis=3 - h - v))
    c = ws.obstacles.trunk_centre
    pts = [c + ws.obstacles.trunk_half, c - ws.obstacles.trunk_half]
    pts += [c.a for c in ws.obstacles.capsules] + [c.b for c in ws.obstacles.capsules]
    lo, hi = np.min(pts, axis=0), np.max(pts, axis=0)
    lo_h, hi_h, lo_v, hi_v = lo[h], hi[h], lo[v], hi[v]
    if occupied[0].size:
        ch, cv = ws.grid.centres(h)[occupied[0]], ws.grid.centres(v)[occupied[1]]
        lo_h, hi_h = min(lo_h, ch.min()), max(hi_h, ch.max())
        lo_v, hi_v = min(lo_v, cv.min()), max(hi_v, cv.max())
    if v == 2:
        lo_v = min(lo_v, ws.obstacles.ground_z)
    ax.set_xlim(lo_h - 0.08, hi_h + 0.08)
    ax.set_ylim(lo_v - 0.08, hi_v + 0.08)


def _obstacles(ax: Axes, obs: Obstacles, h: int, v: int) -> None:
    half, c = obs.trunk_half, obs.trunk_centre
    ax.add_patch(
        Rectangle(
            (c[h] - half[h], c[v] - half[v]), 2 * half[h], 2 * half[v], fill=False, ec="k", lw=1.2
        )
    )
    for cap in obs.capsules:
        leg = cap.group
        front = leg.endswith("F")
        colour = _LEG_COLOURS.get(leg, "0.5")
        ax.plot([cap.a[h], cap.b[h]], [cap.a[v], cap.b[v]], color=colour, lw=2, zorder=3 + front)
    if v == 2:
        ax.axhline(obs.ground_z, color="saddlebrown", lw=1, ls="--")


def _box_edges(half: np.ndarray, centre: np.ndarray) -> list[np.ndarray]:
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    corners = centre + corners * half
    edges = []
    for i in range(8):
        for j in range(i + 1, 8):
            if np.count_nonzero(corners[i] != corners[j]) == 1:
                edges.append(corners[[i, j]])
    return edges


def _view3d(ax: Axes3D, ws: MountWorkspace, max_points: int = 8000) -> None:
    p = ws.p_ee_B[:: max(len(ws.p_ee_B) // max_points, 1)]
    ax.scatter(
        p[:, 0], p[:, 1], p[:, 2], c=p[:, 2], cmap="viridis", s=1, alpha=0.4, rasterized=True
    )
    obs = ws.obstacles
    for e in _box_edges(obs.trunk_half, obs.trunk_centre):
        ax.plot(e[:, 0], e[:, 1], e[:, 2], color="k", lw=1)
    for cap in ws.obstacles.capsules:
        seg = np.array([cap.a, cap.b])
        ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=_LEG_COLOURS.get(cap.group, "0.5"), lw=2)
    lo = np.minimum(p.min(axis=0) if len(p) else 0, obs.trunk_centre - obs.trunk_half) - 0.05
    hi = np.maximum(p.max(axis=0) if len(p) else 0, obs.trunk_centre + obs.trunk_half) + 0.05
    lo[2] = min(lo[2], ws.obstacles.ground_z)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("(d) 3D view", fontsize=9)


def plot_mount(ws: MountWorkspace) -> Figure:
    """Fig. 4-style figure of one mount: (a) X-Z, (b) Y-Z, (c) X-Y, (d) 3D."""
    fig = Figure(figsize=(11, 9), layout="constrained")
    for k, (h, v, name) in enumerate(VIEWS):
        _projection(fig.add_subplot(2, 2, k + 1), ws, h, v, f"({'abc'[k]}) {name} plane")
    _view3d(cast(Axes3D, fig.add_subplot(2, 2, 4, projection="3d")), ws)
    m = ws.metrics
    fig.suptitle(
        f"{ws.robot}, {ws.mount.name}: V = {m['volume_m3']:.3f} m³ "
        f"(front {m['front_volume_m3']:.3f}, "
        f"above {m['above_volume_m3']:.3f}, below {m['below_volume_m3']:.3f}), "
        f"symmetry {m['lateral_symmetry']:.2f}, ground {m['ground_reach_area_m2']:.3f} m²",
        fontsize=10,
    )
    return fig


def plot_comparison(results: Mapping[str, MountWorkspace]) -> Figure:
    """One row per mount (X-Z, Y-Z, X-Y) and a bar chart of the region volumes."""
    n = len(results)
    fig = Figure(figsize=(15, 3.6 * n + 3), layout="constrained")
    grid = fig.add_gridspec(n + 1, 3, height_ratios=[1.0] * n + [0.8])
    for row, (name, ws) in enumerate(results.items()):
        for col, (h, v, view) in enumerate(VIEWS):
            _projection(fig.add_subplot(grid[row, col]), ws, h, v, f"{name}: {view}")
    keys = ("volume_m3", "front_volume_m3", "above_volume_m3", "below_volume_m3", "leg_overlap_m3")
    ax = fig.add_subplot(grid[n, :2])
    width = 0.8 / max(n, 1)
    for i, (name, ws) in enumerate(results.items()):
        xs = np.arange(len(keys)) + (i - (n - 1) / 2) * width
        ax.bar(xs, [float(ws.metrics[k]) for k in keys], width, label=name)
    ax.set_xticks(np.arange(len(keys)), [k.removesuffix("_m3") for k in keys])
    ax.set_ylabel("volume [m³]")
    ax.legend(fontsize=8)
    ax2 = fig.add_subplot(grid[n, 2])
    ratios = ("uniformity", "lateral_symmetry", "ground_reach_area_m2")
    for i, (name, ws) in enumerate(results.items()):
        xs = np.arange(len(ratios)) + (i - (n - 1) / 2) * width
        ax2.bar(xs, [float(ws.metrics[k]) for k in ratios], width, label=name)
    ax2.set_xticks(np.arange(len(ratios)), ["uniformity", "symmetry", "ground [m²]"])
    return fig


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "mount"


def write_figures(
    results: Mapping[str, MountWorkspace], out: Path, formats: tuple[str, ...] = ("png", "svg")
) -> list[Path]:
    """Write ``workspace_<mount>.{png,svg}`` per mount and ``workspace_comparison.*``."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    figures = [(f"workspace_{_slug(n)}", plot_mount(ws)) for n, ws in results.items()]
    if len(results) > 1:
        figures.append(("workspace_comparison", plot_comparison(results)))
    for stem, fig in figures:
        # the constrained layout run once, at the PNG's resolution, for every format (savefig
        # would run it again for each file: one draw of four saved)
        fig.set_dpi(PNG_DPI)
        fig.draw_without_rendering()
        fig.set_layout_engine("none")
        for fmt in formats:
            path = out / f"{stem}.{fmt}"
            fig.savefig(path, dpi=PNG_DPI)
            written.append(path)
    return written
