"""Watch a run: live while it is simulated, or replayed from its ``log.h5``.

Two viewers, one interface (:class:`Sink`: ``show(qpos, payload_kg)``):

* :class:`MujocoViewerSink`: MuJoCo's passive viewer (``mujoco.viewer.launch_passive``), used
  where a display exists (``DISPLAY`` or ``WAYLAND_DISPLAY`` set).
* :class:`MeshcatSink`: meshcat in a browser, for headless machines. The robot is drawn from
  the MuJoCo model's own geoms (boxes, spheres, cylinders, capsules, ellipsoids, meshes) and
  each body's pose is sent from ``data.xpos`` / ``data.xmat`` every frame (≈ 30 frames/s).

Bind address. ``meshcat.Visualizer()`` would start ``meshcat-server`` whose web server listens
on *every* interface: its ``host`` argument only names the URL, ``Application.listen(port)`` is
called without an address. :class:`MeshcatServer` therefore runs meshcat's own
``ZMQWebSocketBridge`` in a background thread of this process, with ``listen`` bound to the
requested host (127.0.0.1 by default) and the ZeroMQ command socket always on 127.0.0.1.
A host that is not a loopback address is refused unless ``allow_remote=True`` (the ``view``
command sets it only when ``--host`` is given, and warns). :attr:`MeshcatServer.bind_address`
reports the address the web socket is really bound to (from the listening socket itself).

Timing. Frames follow the log's time at ``speed`` × real time. Live, the experiment runs in
this thread and the viewer reads the log file as it grows (the recorder writes it every
1000 ticks, 1 s of simulated time), so the picture trails the simulation by about a second;
when the simulation is slower than ``speed`` × real time the picture waits for it.
"""

from __future__ import annotations

import asyncio
import contextlib
import io
import ipaddress
import socket
import sys
import tempfile
import threading
import time
import webbrowser
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Protocol

# first: importing render picks the OpenGL backend, before MuJoCo is imported
from quadarm.viz.render import PayloadMarker, RunLog, load_run_log, plant_model

# isort: split
import mujoco
import numpy as np

from quadarm.errors import ConfigError, QuadarmError, check_positive
from quadarm.viz import has_display

LOOPBACK = "127.0.0.1"
#: Frames per second sent to a viewer.
VIEW_FPS = 30.0
#: A body pose is re-sent to meshcat when it changed by more than this [m, rotation entries].
MOVE_TOL = 1e-5
Backend = Literal["auto", "mujoco", "meshcat"]


# ---------------------------------------------------------------------------------- addresses
def is_loopback(host: str) -> bool:
    """Whether ``host`` is ``localhost`` or a loopback IP address (127.0.0.0/8, ::1)."""
    if host.strip().lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip().strip("[]")).is_loopback
    except ValueError:
        return False


def check_host(host: str, allow_remote: bool = False) -> str:
    """``host`` if it can be listened on (:class:`ConfigError` otherwise)."""
    h = host.strip().strip("[]")
    if not h:
        raise ConfigError("--host is empty; give an address such as 127.0.0.1")
    if not allow_remote and not is_loopback(h):
        raise ConfigError(
            f"--host {host} is not a loopback address; pass allow_remote=True to serve it"
        )
    try:
        socket.getaddrinfo(h, None)
    except OSError as exc:
        raise ConfigError(f"--host {host} is not a known address ({exc})") from exc
    return h


def check_port(port: int | None) -> int | None:
    if port is not None and not (isinstance(port, int) and 0 <= port <= 65535):
        raise ConfigError(f"--port {port!r} is out of range; valid: 0 … 65535 (0: any free)")
    return port


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host


# ---------------------------------------------------------------------------------- server
class MeshcatServer:
    """meshcat's web + ZeroMQ bridge in a background thread, listening on ``host`` only.

    Args:
        host: address the web server binds (default 127.0.0.1).
        port: web port (``None``: the first free from 7000, as meshcat does; 0: any free one).
        allow_remote: allow a ``host`` that is not a loopback address.

    Use as a context manager, or :meth:`start` / :meth:`stop`.
    """

    def __init__(
        self, host: str = LOOPBACK, port: int | None = None, allow_remote: bool = False
    ) -> None:
        self.host = check_host(host, allow_remote)
        self.port = check_port(port)
        self.allow_remote = allow_remote
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._bridge: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self.zmq_url = ""
        self.web_url = ""

    # -------------------------------------------------------------- life cycle
    def start(self, timeout_s: float = 30.0) -> MeshcatServer:
        if self._thread is not None:
            return self
        self._thread = threading.Thread(target=self._serve, name="meshcat-server", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout_s):
            raise QuadarmError("the meshcat server did not start in time")
        if self._error is not None:
            self._thread.join(1.0)
            self._thread = None
            err = self._error
            if isinstance(err, QuadarmError):
                raise err
            if isinstance(err, OSError):
                raise ConfigError(
                    f"cannot listen on {self.host}:{self.port} ({err.strerror or err}); "
                    "pick another --port"
                ) from err
            raise QuadarmError(f"the meshcat server failed: {type(err).__name__}: {err}") from err
        return self

    def _serve(self) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        try:
            bridge = _bridge_class()(zmq_url=f"tcp://{LOOPBACK}:*", host=self.host, port=self.port)
            import zmq

            bridge.zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
            self._bridge = bridge
            actual = self._listening()  # the real port, also when port=0 asked for any
            if not actual or not (self.allow_remote or all(is_loopback(h) for h, _ in actual)):
                _close_bridge(bridge)  # never serve on an address that was not asked for
                raise QuadarmError(
                    f"the meshcat web server is not bound to {self.host} only ({actual}); "
                    "refusing to serve"
                )
            port = actual[0][1]
            bridge.fileserver_port = port
            bridge.web_url = f"http://{_url_host(self.host)}:{port}/static/"
            self.zmq_url, self.web_url = bridge.zmq_url, bridge.web_url
        except BaseException as exc:  # reported to start() in the caller's thread
            self._error = exc
            self._ready.set()
            loop.close()
            return
        self._loop = loop
        self._ready.set()
        try:
            loop.run_forever()
        finally:
            self._shutdown(bridge, loop)

    def _listening(self) -> list[tuple[str, int]]:
        bridge = self._bridge
        server = None if bridge is None else bridge.http_server
        if server is None:
            return []
        socks = getattr(server, "_sockets", {})  # tornado's TCPServer keeps them by fd
        return [tuple(s.getsockname()[:2]) for s in socks.values()]

    @staticmethod
    def _shutdown(bridge: Any, loop: asyncio.AbstractEventLoop) -> None:
        with contextlib.suppress(Exception):
            _close_bridge(bridge)
            pending = asyncio.all_tasks(loop)
            for task in pending:
                task.cancel()
            loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
        loop.close()

    def stop(self) -> None:
        """Stop serving and free the ports (idempotent)."""
        if self._thread is None:
            return
        if self._loop is not None and not self._loop.is_closed():
            with contextlib.suppress(RuntimeError):
                self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(10.0)
        self._thread = None
        self._loop = None

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -------------------------------------------------------------- state
    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def bind_addresses(self) -> list[tuple[str, int]]:
        """Every (address, port) the web server listens on, read from its sockets."""
        return self._listening()

    @property
    def bind_address(self) -> tuple[str, int]:
        """The (address, port) the web server listens on (the first, for ``localhost``)."""
        addrs = self._listening()
        if not addrs:
            raise QuadarmError("the meshcat server is not running")
        return addrs[0]

    @property
    def zmq_address(self) -> str:
        """The ZeroMQ endpoint the drawing commands arrive on (always on 127.0.0.1)."""
        return self.zmq_url

    @property
    def n_clients(self) -> int:
        """Browsers connected now."""
        return 0 if self._bridge is None else len(self._bridge.websocket_pool)

    def wait_for_client(self, timeout_s: float | None = None, poll_s: float = 0.1) -> bool:
        """Block until a browser has connected (``True``) or ``timeout_s`` passed."""
        t_end = None if timeout_s is None else time.monotonic() + timeout_s
        while self.n_clients == 0:
            if t_end is not None and time.monotonic() > t_end:
                return False
            time.sleep(poll_s)
        return True


def _close_bridge(bridge: Any) -> None:
    with contextlib.suppress(Exception):
        if bridge.http_server is not None:
            bridge.http_server.stop()
        for ws in list(bridge.websocket_pool):
            ws.close()
        bridge.zmq_stream.close(linger=0)


def _import_meshcat() -> Any:
    """``meshcat``, without the DeprecationWarning its server module raises on import."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.servers.zmqserver
    return meshcat


def _bridge_class() -> type:
    """meshcat's bridge with ``listen`` bound to its ``host`` (meshcat leaves it on all)."""
    _import_meshcat()
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        http_server: Any = None

        def make_app(self) -> Any:
            app = super().make_app()
            listen = app.listen
            host = self.host

            def listen_on_host(port: int, address: str | None = None, **kwargs: Any) -> Any:
                server = listen(port, address=host, **kwargs)
                self.http_server = server
                return server

            app.listen = listen_on_host
            return app

    return LoopbackBridge


# ---------------------------------------------------------------------------------- sinks
class Sink(Protocol):
    """Where frames go."""

    def show(self, qpos: np.ndarray, payload_kg: float = 0.0) -> None: ...

    def is_running(self) -> bool: ...

    def hold(self) -> None: ...

    def close(self) -> None: ...


def _rotx90() -> np.ndarray:
    """Turns three.js's y-axis cylinders onto MuJoCo's z-axis."""
    return np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def _transform(pos: np.ndarray, R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = pos
    return T


@dataclass(frozen=True)
class GeomShape:
    """One meshcat object of a MuJoCo geom: ``kind`` and its parameters, in the geom's frame."""

    geom: int
    body: int
    part: str  # "", or a capsule's "cyl" / "cap0" / "cap1"
    kind: str  # box, sphere, ellipsoid, cylinder, mesh
    params: tuple[float, ...]
    local: np.ndarray  # 4×4 in the geom frame (after the geom's own pose)
    rgba: tuple[float, float, float, float]


def geom_shapes(model: mujoco.MjModel, payload_geom: int | None = None) -> list[GeomShape]:
    """The meshcat shapes of every visible geom (planes, height fields and invisible geoms are
    left out; the payload marker is kept, shown only with a payload)."""
    G = mujoco.mjtGeom
    shapes: list[GeomShape] = []
    eye = np.eye(4)
    for g in range(model.ngeom):
        mat = int(model.geom_matid[g])
        rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
        color = (float(rgba[0]), float(rgba[1]), float(rgba[2]), float(rgba[3]))
        if g == payload_geom:
            color = (*color[:3], 0.9)
        elif color[3] <= 0.0:
            continue
        body, t, size = int(model.geom_bodyid[g]), int(model.geom_type[g]), model.geom_size[g]
        if t == G.mjGEOM_BOX:
            shapes.append(GeomShape(g, body, "", "box", tuple(2.0 * size[:3]), eye, color))
        elif t == G.mjGEOM_SPHERE:
            shapes.append(GeomShape(g, body, "", "sphere", (float(size[0]),), eye, color))
        elif t == G.mjGEOM_ELLIPSOID:
            shapes.append(GeomShape(g, body, "", "ellipsoid", tuple(size[:3]), eye, color))
        elif t == G.mjGEOM_CYLINDER:
            r, h = float(size[0]), float(size[1])
            shapes.append(GeomShape(g, body, "", "cylinder", (2 * h, r), _rotx90(), color))
        elif t == G.mjGEOM_CAPSULE:
            r, h = float(size[0]), float(size[1])
            shapes.append(GeomShape(g, body, "cyl", "cylinder", (2 * h, r), _rotx90(), color))
            for k, z in (("cap0", -h), ("cap1", h)):
                local = _transform(np.array([0.0, 0.0, z]), np.eye(3))
                shapes.append(GeomShape(g, body, k, "sphere", (r,), local, color))
        elif t == G.mjGEOM_MESH and model.geom_dataid[g] >= 0:
            shapes.append(
                GeomShape(g, body, "", "mesh", (float(model.geom_dataid[g]),), eye, color)
            )
    return shapes


def _meshcat_object(model: mujoco.MjModel, s: GeomShape) -> tuple[Any, Any]:
    mg = _import_meshcat().geometry

    if s.kind == "box":
        geom: Any = mg.Box(list(s.params))
    elif s.kind == "sphere":
        geom = mg.Sphere(s.params[0])
    elif s.kind == "ellipsoid":
        geom = mg.Ellipsoid(list(s.params))
    elif s.kind == "cylinder":
        geom = mg.Cylinder(s.params[0], s.params[1])
    else:
        mesh = int(s.params[0])
        va, vn = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        fa, fn = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        geom = mg.TriangularMeshGeometry(
            model.mesh_vert[va : va + vn], model.mesh_face[fa : fa + fn]
        )
    r, g, b, a = s.rgba
    color = (int(r * 255) << 16) | (int(g * 255) << 8) | int(b * 255)
    material = mg.MeshLambertMaterial(color=color, opacity=a)
    return geom, material


class MeshcatSink:
    """The robot in meshcat: geoms drawn once, body poses sent per :meth:`show`.

    Args:
        model: the MuJoCo model (the plant's).
        server: a started :class:`MeshcatServer`.
        prefix: meshcat path of the robot.
    """

    def __init__(self, model: mujoco.MjModel, server: MeshcatServer, prefix: str = "quadarm"):
        import zmq

        meshcat = _import_meshcat()
        self.model = model
        self.server = server
        self.data = mujoco.MjData(model)
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; we do
            self.vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        sock = self.vis.window.zmq_socket
        sock.setsockopt(zmq.RCVTIMEO, 10_000)  # a dead server raises instead of hanging
        sock.setsockopt(zmq.LINGER, 0)
        self._payload = PayloadMarker(model)
        self.root = self.vis[prefix]
        self.root.delete()
        self._bodies: dict[int, Any] = {}
        self._payload_path: Any = None
        self._payload_visible: bool | None = None
        shapes = geom_shapes(model, self._payload.geom)
        for s in shapes:
            body_path = self._body_path(s.body)
            node = body_path[f"g{s.geom}"]
            if s.part:
                node = node[s.part]
            obj, material = _meshcat_object(model, s)
            node.set_object(obj, material)
            node.set_transform(s.local)
        for g in sorted({s.geom for s in shapes}):
            gpath = self._body_path(int(model.geom_bodyid[g]))[f"g{g}"]
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, model.geom_quat[g])
            gpath.set_transform(_transform(model.geom_pos[g], R.reshape(3, 3)))
            if g == self._payload.geom:
                self._payload_path = gpath
        self._set_camera()
        self._sent: dict[int, np.ndarray] = {}
        self.frames = 0
        self.messages = 0  # body poses sent

    def _body_path(self, body: int) -> Any:
        if body not in self._bodies:
            name = self.model.body(body).name or f"body{body}"
            self._bodies[body] = self.root[f"{body:02d}_{name}"]
        return self._bodies[body]

    def _set_camera(self) -> None:
        # the "track" camera's viewpoint; meshcat's camera frame is y-up: (x, z, −y)
        with contextlib.suppress(Exception):
            self.vis["/Cameras/default/rotated/<object>"].set_property("position", [1.2, 1.3, 2.6])

    def show(self, qpos: np.ndarray, payload_kg: float = 0.0) -> None:
        d = self.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, d)
        for body, path in self._bodies.items():
            pose = np.concatenate([d.xpos[body], d.xmat[body]])
            last = self._sent.get(body)
            if last is not None and np.max(np.abs(pose - last)) < MOVE_TOL:
                continue  # unchanged: one message less (a standing robot's legs, mostly)
            path.set_transform(_transform(pose[:3], pose[3:].reshape(3, 3)))
            self._sent[body] = pose
            self.messages += 1
        visible = payload_kg > 0
        if self._payload_path is not None and visible != self._payload_visible:
            self._payload_path.set_property("visible", visible)
            self._payload_visible = visible
        self.frames += 1

    def is_running(self) -> bool:
        return self.server.running

    def hold(self) -> None:
        print("the viewer stays up; Ctrl-C to quit", flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            while self.server.running:
                time.sleep(0.2)

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)


class MujocoViewerSink:
    """MuJoCo's passive viewer window (needs a display); looks through the ``track`` camera."""

    def __init__(self, model: mujoco.MjModel) -> None:
        import mujoco.viewer

        self.model = model
        self.data = mujoco.MjData(model)
        self._payload = PayloadMarker(model)
        self._last_payload: float | None = None
        self.handle = mujoco.viewer.launch_passive(model, self.data)
        with contextlib.suppress(KeyError), self.handle.lock():
            self.handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self.handle.cam.fixedcamid = model.camera("track").id

    def show(self, qpos: np.ndarray, payload_kg: float = 0.0) -> None:
        with self.handle.lock():
            if payload_kg != self._last_payload:
                self._payload.set(float(payload_kg), self.data)
                self._last_payload = payload_kg
            self.data.qpos[:] = qpos
            mujoco.mj_forward(self.model, self.data)
        self.handle.sync()

    def is_running(self) -> bool:
        return bool(self.handle.is_running())

    def hold(self) -> None:
        print("close the viewer window to quit", flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            while self.handle.is_running():
                time.sleep(0.1)

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.handle.close()
        self._payload.restore()


# ---------------------------------------------------------------------------------- sources
class Source(Protocol):
    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """``(t, qpos, payload_kg, finished)``: the ticks known so far."""
        ...


class LogSource:
    """A finished run."""

    def __init__(self, run: RunLog) -> None:
        self.run = run

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        return self.run.t, self.run.qpos, self.run.payload_kg, True


class LogTail:
    """A log that is still being written (in this process or another): new rows are read at
    most every ``poll_s``; ``finished`` once :attr:`done` is set and the last rows are read."""

    def __init__(self, path: Path, poll_s: float = 0.2) -> None:
        self.path = Path(path)
        self.poll_s = poll_s
        self.done = threading.Event()
        self._chunks: dict[str, list[np.ndarray]] = {"t": [], "qpos_true": [], "payload": []}
        self._rows = 0
        self._last_poll = -np.inf
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def poll(self) -> None:
        import h5py

        self._last_poll = time.monotonic()
        if not self.path.exists():
            return
        try:
            with h5py.File(self.path, "r") as f:
                rows = int(f.attrs.get("rows", 0))
                if rows <= self._rows or "qpos_true" not in f:
                    return
                sl = slice(self._rows, rows)
                self._chunks["t"].append(np.asarray(f["t"][sl]))
                self._chunks["qpos_true"].append(np.asarray(f["qpos_true"][sl]))
                pay = (
                    f["payload_true_kg"][sl]
                    if "payload_true_kg" in f
                    else np.zeros(rows - self._rows)
                )
                self._chunks["payload"].append(np.asarray(pay))
                self._rows = rows
                self._cache = None
        except (OSError, KeyError):  # being created, or locked by another process: next time
            return

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        finished = self.done.is_set()  # read before the last poll: no rows can follow it
        if finished or time.monotonic() - self._last_poll >= self.poll_s:
            self.poll()
        if self._cache is None:
            if self._rows == 0:
                return np.zeros(0), np.zeros((0, 0)), np.zeros(0), finished
            c = self._chunks
            self._cache = (
                np.concatenate(c["t"]),
                np.concatenate(c["qpos_true"]),
                np.concatenate(c["payload"]),
            )
        return (*self._cache, finished)


# ---------------------------------------------------------------------------------- playing
def play(
    sink: Sink,
    source: Source,
    speed: float = 1.0,
    fps: float = VIEW_FPS,
    stop: threading.Event | None = None,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> int:
    """Show ``source`` on ``sink`` at ``speed`` × real time, ``fps`` frames per second.

    When the source has no newer tick yet (a live run), the clock waits for it. Returns the
    number of frames shown; ends with the last tick, when the viewer closes or ``stop`` is set.
    """
    check_positive("speed", speed)
    check_positive("fps", fps)
    period = 1.0 / fps
    shown = 0
    wall_ref: float | None = None
    sim_ref = 0.0
    while sink.is_running() and not (stop is not None and stop.is_set()):
        t, q, pay, finished = source.snapshot()
        now = clock()
        if len(t) == 0:
            if finished:
                break
            sleep(period)
            continue
        if wall_ref is None:
            wall_ref, sim_ref = now, float(t[0])
        target = sim_ref + (now - wall_ref) * speed
        last = False
        if target >= t[-1]:
            if finished:
                last = True
            else:  # ahead of the simulation: hold the clock at its newest tick
                wall_ref, sim_ref = now, float(t[-1])
            target = float(t[-1])
        i = int(np.searchsorted(t, target, side="right")) - 1
        sink.show(q[max(i, 0)], float(pay[max(i, 0)]))
        shown += 1
        if last:
            break
        sleep(max(0.0, period - (clock() - now)))
    return shown


# ---------------------------------------------------------------------------------- viewers
@dataclass
class Viewer:
    """An open viewer: its sink and, for meshcat, its server (closed by :meth:`close`)."""

    sink: Sink
    server: MeshcatServer | None = None
    backend: str = "meshcat"

    @property
    def url(self) -> str | None:
        return None if self.server is None else self.server.web_url

    def close(self) -> None:
        self.sink.close()
        if self.server is not None:
            self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def choose_backend(backend: str) -> str:
    """``auto`` → ``mujoco`` with a display, else ``meshcat``."""
    if backend not in ("auto", "mujoco", "meshcat"):
        raise ConfigError(f"unknown viewer {backend!r}; valid: auto, mujoco, meshcat")
    if backend == "auto":
        return "mujoco" if has_display() else "meshcat"
    if backend == "mujoco" and not has_display():
        raise ConfigError("the MuJoCo viewer needs a display (DISPLAY or WAYLAND_DISPLAY); "
                          "use --backend meshcat")  # fmt: skip
    return backend


def open_viewer(
    model: mujoco.MjModel,
    backend: str = "auto",
    host: str = LOOPBACK,
    port: int | None = None,
    allow_remote: bool = False,
    open_browser: bool = False,
    wait_for_browser: bool = False,
    announce: Callable[[str], None] = print,
) -> Viewer:
    """Open a viewer of ``model`` (see :func:`choose_backend`); meshcat prints its URL."""
    chosen = choose_backend(backend)
    if chosen == "mujoco":
        try:
            return Viewer(MujocoViewerSink(model), None, "mujoco")
        except Exception as exc:
            if backend == "mujoco":
                raise QuadarmError(f"the MuJoCo viewer failed to open ({exc})") from exc
            announce(f"the MuJoCo viewer failed to open ({exc}); using meshcat")
    server = MeshcatServer(host, port, allow_remote).start()
    try:
        sink = MeshcatSink(model, server)
    except BaseException:
        server.stop()
        raise
    viewer = Viewer(sink, server, "meshcat")
    where = "this machine only" if is_loopback(server.host) else "other machines too"
    announce(f"meshcat viewer: {server.web_url}  (listening on {server.host}: {where})")
    try:
        if open_browser:
            webbrowser.open(server.web_url, new=2)
        if wait_for_browser:
            announce("waiting for a browser to open it (Ctrl-C to stop) …")
            server.wait_for_client()
    except BaseException:
        viewer.close()
        raise
    return viewer


def replay(
    log: Path | RunLog,
    speed: float = 1.0,
    viewer: Viewer | None = None,
    model: mujoco.MjModel | None = None,
    mount: str = "elbow-up",
    hold: bool = False,
    **viewer_kwargs: Any,
) -> int:
    """Replay a recorded run (``qpos_true``, ``payload_true_kg``) at ``speed`` × real time.

    Opens a viewer (:func:`open_viewer` with ``viewer_kwargs``) unless one is given; returns
    the number of frames shown.
    """
    check_positive("speed", speed)
    run = log if isinstance(log, RunLog) else load_run_log(Path(log))
    m = model if model is not None else plant_model(str(run.attrs.get("mount", mount)))
    if run.qpos.shape[1] != m.nq:
        raise ConfigError(f"the log's qpos has {run.qpos.shape[1]} values; the model nq={m.nq}")
    own = viewer is None
    v = open_viewer(m, **viewer_kwargs) if viewer is None else viewer
    try:
        n = play(v.sink, LogSource(run), speed)
        if hold:
            v.sink.hold()
        return n
    finally:
        if own:
            v.close()


def view_live(
    experiment: str = "static-arm",
    overrides: dict[str, Any] | None = None,
    speed: float = 1.0,
    out: Path | None = None,
    viewer: Viewer | None = None,
    hold: bool = False,
    **viewer_kwargs: Any,
) -> dict[str, Any]:
    """Run an experiment and watch it as it is simulated; returns its metrics.

    The experiment runs in this thread (``registry.run_experiment``, into ``out`` or a
    temporary folder); a viewer thread follows its ``log.h5`` as it grows.
    """
    from quadarm.experiments.registry import make_config, run_experiment

    check_positive("speed", speed)
    over = dict(overrides or {})
    config = make_config(experiment, over)  # ConfigError before anything opens
    mount = str(getattr(getattr(config, "setup", None), "mount", "elbow-up"))
    model = plant_model(mount)
    own = viewer is None
    v = open_viewer(model, **viewer_kwargs) if viewer is None else viewer
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="quadarm-view-")
        run_out = Path(tmp.name) / experiment
    else:
        run_out = Path(out)
    tail = LogTail(run_out / "log.h5")
    stop = threading.Event()
    errors: list[BaseException] = []

    def follow() -> None:
        try:
            play(v.sink, tail, speed, stop=stop)
        except BaseException as exc:  # shown after the run; the run itself goes on
            errors.append(exc)

    player = threading.Thread(target=follow, name="quadarm-viewer", daemon=True)
    player.start()
    try:
        metrics = run_experiment(experiment, over, run_out, progress=None)
        tail.done.set()
        while player.is_alive():
            player.join(0.2)
        if errors:
            print(f"quadarm: warning: the viewer stopped: {errors[0]}", file=sys.stderr)
        if hold:
            v.sink.hold()
        return metrics
    finally:
        stop.set()
        tail.done.set()
        player.join(5.0)
        if own:
            v.close()
        if tmp is not None:
            tmp.cleanup()


__all__ = [
    "LOOPBACK",
    "GeomShape",
    "LogSource",
    "LogTail",
    "MeshcatServer",
    "MeshcatSink",
    "MujocoViewerSink",
    "Viewer",
    "check_host",
    "choose_backend",
    "geom_shapes",
    "is_loopback",
    "open_viewer",
    "play",
    "replay",
    "view_live",
]
