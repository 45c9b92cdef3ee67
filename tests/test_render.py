"""Offscreen frames and MP4 videos of the plant (headless: EGL, or OSMesa)."""

from __future__ import annotations

import copy
import os
from pathlib import Path

import numpy as np
import pytest

from quadarm.errors import ConfigError
from quadarm.io.recorder import Recorder
from quadarm.sim.plant import Plant
from quadarm.viz import select_gl_backend
from quadarm.viz.render import (
    FrameRenderer,
    RenderError,
    frame_indices,
    load_run_log,
    render_frames,
    render_log_video,
    side_by_side,
)

W, H = 320, 240


@pytest.fixture(scope="module")
def plant() -> Plant:
    return Plant()


@pytest.fixture(scope="module")
def gl(plant: Plant) -> None:
    """Skip (with the reason) where no offscreen OpenGL backend works on this machine."""
    try:
        FrameRenderer(plant.model, 32, 32).close()
    except RenderError as exc:
        pytest.skip(f"offscreen OpenGL unavailable: {exc}")


def synthetic_log(path: Path, plant: Plant, seconds: float = 0.2, payload_kg: float = 0.0) -> Path:
    """A short log of the plant under zero torques (``t``, ``qpos_true``, ``payload_true_kg``)."""
    plant.reset()
    if payload_kg:
        plant.set_payload(payload_kg)
    signals = {"t": (), "qpos_true": (plant.model.nq,), "payload_true_kg": ()}
    with Recorder(path, signals, chunk=50, attrs={"experiment": "synthetic"}) as rec:
        for _ in range(round(seconds / plant.dt)):
            rec.record(t=plant.time, qpos_true=plant.data.qpos, payload_true_kg=plant.payload_kg)
            plant.apply(np.zeros(plant.n))
            plant.step()
    plant.reset()
    return path


def _hidden_robot(plant: Plant):  # type: ignore[no-untyped-def]
    """A copy of the model with every geom but the floor invisible."""
    m = copy.deepcopy(plant.model)
    robot = np.arange(m.ngeom) != plant.floor_geom
    m.geom_rgba[robot, 3] = 0.0
    return m


def test_frames_at_home_are_not_blank_and_show_the_robot(plant: Plant, gl: None) -> None:
    home = plant.data.qpos.copy()
    frames = list(render_frames(plant.model, [home] * 10, W, H))
    assert len(frames) == 10
    for f in frames:
        assert f.shape == (H, W, 3) and f.dtype == np.uint8
        assert f.std() > 10.0  # not one colour
        assert len(np.unique(f.reshape(-1, 3), axis=0)) > 50
    floor_only = next(render_frames(_hidden_robot(plant), [home], W, H))
    diff = np.abs(frames[0].astype(int) - floor_only.astype(int)).max(axis=2) > 30
    assert diff.mean() > 0.03  # the robot covers a good part of the picture …
    centre = diff[H // 4 : 3 * H // 4, W // 4 : 3 * W // 4]
    assert centre.mean() > diff.mean()  # … mostly in the middle (the camera tracks the CoM)


def test_frames_follow_qpos_and_payload(plant: Plant, gl: None) -> None:
    model = plant.model
    home = plant.data.qpos.copy()
    moved = home.copy()
    saa = model.joint("arm_saa").qposadr[0]
    moved[saa] += 0.8
    mass0, alpha0 = model.body_mass[plant.payload_id], model.geom_rgba[plant.payload_geom, 3]
    a, b, c = render_frames(model, [home, moved, home], W, H, payload_kg=[0.0, 0.0, 5.0])
    changed = np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 30
    assert changed.mean() > 0.005  # the arm swung
    assert not np.array_equal(a, c)  # the payload marker shows
    # the model is left as it was
    assert model.body_mass[plant.payload_id] == mass0
    assert model.geom_rgba[plant.payload_geom, 3] == alpha0


def test_bad_inputs_are_config_errors(plant: Plant) -> None:
    with pytest.raises(ConfigError, match="unknown camera"):
        FrameRenderer(plant.model, W, H, camera="nope")
    with pytest.raises(ConfigError, match="width"):
        FrameRenderer(plant.model, 4, H)
    with pytest.raises(ConfigError, match="does not exist"):
        load_run_log(Path("/nonexistent/log.h5"))


def test_mp4_from_a_short_log(tmp_path: Path, plant: Plant, gl: None) -> None:
    import imageio.v2 as imageio

    log = synthetic_log(tmp_path / "log.h5", plant, seconds=0.2, payload_kg=2.0)
    run = load_run_log(log)
    assert run.qpos.shape == (200, plant.model.nq) and run.payload_kg[0] == 2.0
    info = render_log_video(log, tmp_path / "run.mp4", fps=30, width=160, height=120)
    assert info.path.is_file() and info.path.stat().st_size > 1000
    assert info.frames == 6 and info.render_fps > 0
    reader = imageio.get_reader(str(info.path))
    try:
        frame = reader.get_data(0)
        assert frame.shape == (120, 160, 3)
        assert reader.count_frames() == info.frames
    finally:
        reader.close()
    with pytest.raises(ConfigError, match="even"):
        render_log_video(log, tmp_path / "odd.mp4", width=161, height=120)
    with pytest.raises(ConfigError, match=r"\.mp4"):
        render_log_video(log, tmp_path / "run.avi")


def test_frame_indices_subsample_the_log() -> None:
    t = np.arange(1000) * 1e-3  # 1 kHz, 0 … 0.999 s
    idx = frame_indices(t, fps=10)
    assert list(idx) == [0, 100, 200, 300, 400, 500, 600, 700, 800, 900]
    assert list(frame_indices(t, fps=10, speed=2.0)) == [0, 200, 400, 600, 800]


def test_side_by_side_composes_two_runs() -> None:
    a = [np.full((60, 80, 3), 200, np.uint8)] * 3
    b = [np.full((60, 80, 3), 50, np.uint8)] * 2  # shorter: its last frame is held
    out = list(side_by_side(a, b, labels=("with optimization", "without")))
    assert len(out) == 3
    assert all(f.shape == (60, 80 + 4 + 80, 3) for f in out)
    assert out[2][40, 100, 0] == 50 and out[2][40, 10, 0] == 200
    assert out[0][2, 40, 0] < 100 and out[0][2, 120, 0] < 100  # a dark label bar on top
    assert np.array_equal(next(side_by_side(a, b))[2, 40], [200, 200, 200])  # none here
    with pytest.raises(ConfigError, match="heights"):
        list(side_by_side(a, [np.zeros((50, 80, 3), np.uint8)]))


def test_gl_backend_choice_respects_the_user(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert select_gl_backend() == "osmesa"
    assert os.environ["MUJOCO_GL"] == "osmesa"


def test_headless_process_that_imported_mujoco_first_still_renders(tmp_path: Path) -> None:
    """``import mujoco`` with MUJOCO_GL unset and no display picks GLFW, which cannot work;
    the renderer installs a working backend before its first context."""
    import subprocess
    import sys

    code = (
        "import mujoco\n"
        "from quadarm.viz.render import gl_backend, plant_model, render_frames\n"
        "m = plant_model()\n"
        "f = next(render_frames(m, [m.qpos0], 64, 48))\n"
        "print(gl_backend(), f.std() > 5)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    res = subprocess.run(
        [sys.executable, "-W", "ignore", "-c", code],
        env=env, capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    if "RenderError" in res.stderr:
        pytest.skip(f"offscreen OpenGL unavailable: {res.stderr.strip().splitlines()[-1]}")
    assert res.returncode == 0, res.stderr
    backend, visible = res.stdout.split()
    assert backend in ("egl", "osmesa") and visible == "True"
