"""Pictures of the simulated robot: offscreen frames and MP4 videos, live and replayed views.

* :mod:`quadarm.viz.render`: :func:`~quadarm.viz.render.render_frames`,
  :func:`~quadarm.viz.render.render_log_video`, :func:`~quadarm.viz.render.side_by_side`.
* :mod:`quadarm.viz.viewer`: :func:`~quadarm.viz.viewer.replay` and
  :func:`~quadarm.viz.viewer.view_live`, in MuJoCo's own viewer where a display exists,
  else in meshcat in a browser (served on 127.0.0.1 only, unless asked otherwise).

This package module imports neither MuJoCo nor meshcat, so :func:`select_gl_backend` can run
before MuJoCo is first imported.

OpenGL backend for offscreen rendering
--------------------------------------
MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported (and PyOpenGL fixes its
platform at the same time), so the backend cannot be switched later in the same process.
:func:`select_gl_backend` therefore decides *before* that import:

1. ``MUJOCO_GL`` already set: kept as it is (the user's choice).
2. ``mujoco`` already imported: nothing can be changed; the current value is returned.
3. a display (``DISPLAY`` / ``WAYLAND_DISPLAY``): left unset (MuJoCo uses GLFW).
4. headless: EGL is *tried* in a short child process (create a 16×16 MuJoCo GL context);
   if that fails OSMesa is tried the same way; the first that works is written to
   ``os.environ["MUJOCO_GL"]`` (so child processes inherit it and do not probe again).
   With neither working, ``egl`` is set and the first render raises a one-line error that
   names the Debian packages to install (``libegl1 libgl1`` or ``libosmesa6``).
"""

from __future__ import annotations

import os
import subprocess
import sys

#: Debian packages each offscreen backend needs (reported in error messages, used by CI).
GL_PACKAGES = {"egl": "libegl1 libgl1", "osmesa": "libosmesa6", "glfw": "libglfw3 (and a display)"}

_PROBE = "import mujoco; c = mujoco.GLContext(16, 16); c.make_current(); c.free()"


def has_display() -> bool:
    """Whether an X11 or Wayland display is available to open windows on."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def probe_gl_backend(name: str, timeout_s: float = 60.0) -> bool:
    """Whether MuJoCo can create an offscreen OpenGL context with ``MUJOCO_GL=name``.

    Runs in a child process: a failed backend cannot be unloaded from this one.
    """
    env = dict(os.environ, MUJOCO_GL=name)
    env.pop("PYOPENGL_PLATFORM", None)
    try:
        res = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=env,
            capture_output=True,
            timeout=timeout_s,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return res.returncode == 0


def select_gl_backend() -> str:
    """Choose MuJoCo's OpenGL backend for offscreen rendering (see the module docstring).

    Returns the backend in effect: ``"egl"``, ``"osmesa"``, ``"glfw"`` (unset) or what the user
    set.
    """
    current = os.environ.get("MUJOCO_GL", "").strip().lower()
    if current:
        return current
    if "mujoco" in sys.modules or has_display():
        return "glfw"
    for name in ("egl", "osmesa"):
        if probe_gl_backend(name):
            os.environ["MUJOCO_GL"] = name
            return name
    os.environ["MUJOCO_GL"] = "egl"
    return "egl"


__all__ = ["GL_PACKAGES", "has_display", "probe_gl_backend", "select_gl_backend"]
