"""``quadarm view``: watch a run live as it is simulated, or replay a recorded ``log.h5``."""

from __future__ import annotations

import dataclasses
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from quadarm.errors import ConfigError, check_positive

LOOPBACK = "127.0.0.1"  # the same as quadarm.viz.viewer.LOOPBACK, without importing MuJoCo


@dataclass(frozen=True)
class ViewCmd:
    """Watch a run: MuJoCo's viewer where a display exists, else meshcat in a browser.

    Live (default): runs the experiment on --robot and shows the robot as it is simulated
    (about 1 s behind). With --replay: plays a recorded log.h5 (its qpos_true) at --speed × real
    time, on the robot and mount the log names.
    The meshcat page is served on 127.0.0.1 only, unless --host names another address.
    """

    experiment: str = "static-arm"
    """experiment to run and watch (see `quadarm experiment --help`)"""
    robot: str = "hyq-hyarm"
    """live: the robot (a name of `quadarm robots` or a .toml); replay: the log's robot if the
    log does not name it"""
    replay: Path | None = None
    """replay this log.h5 instead of running an experiment"""
    duration: float = 10.0
    """simulated time of the live run [s]"""
    speed: float = 1.0
    """playback speed, × real time"""
    backend: Literal["auto", "mujoco", "meshcat"] = "auto"
    """viewer: auto = mujoco with a display, else meshcat"""
    host: str = LOOPBACK
    """address the meshcat page is served on (not loopback: reachable from other machines)"""
    port: int | None = None
    """meshcat web port (default: the first free from 7000; 0: any free port)"""
    open_browser: bool = False
    """open the meshcat page in the default browser"""
    wait: bool = True
    """meshcat: start only once a browser shows the page (--no-wait: start at once)"""
    hold: bool = True
    """keep the viewer up after the end, until Ctrl-C or the window closes (--no-hold: quit)"""
    mount: str | None = None
    """arm mount (default: the robot's own; hyq-hyarm: elbow-up); replay: the log's mount if
    the log does not name it"""
    meshes: bool = True
    """dress the robot in its visual meshes (--no-meshes: collision shapes, faster to build)"""
    out: Path | None = None
    """live: keep the run's folder here (default: a temporary folder, removed afterwards)"""

    def run(self) -> int:
        check_positive("--speed", self.speed)
        allow_remote = self._check_host()
        if self.port is not None and not 0 <= self.port <= 65535:
            raise ConfigError(f"--port {self.port} is out of range; valid: 0 … 65535 (0: any)")
        if self.replay is not None and not self.replay.is_file():
            raise ConfigError(f"--replay {self.replay} does not exist or is not a file")
        overrides = None if self.replay is not None else self._overrides()
        out = self.out
        if overrides is not None and out is not None and out.exists():
            if not out.is_dir() or any(out.iterdir()):  # the run would refuse it: refused now
                raise ConfigError(f"--out {out} is a file or a folder that is not empty; "
                                  "give a new folder")  # fmt: skip

        from quadarm.viz import viewer

        kwargs: dict[str, Any] = dict(
            backend=self.backend,
            host=self.host,
            port=self.port,
            allow_remote=allow_remote,
            open_browser=self.open_browser,
            wait_for_browser=self.wait,
        )
        if self.replay is not None:
            frames = viewer.replay(
                self.replay, self.speed, mount=self.mount, hold=self.hold, robot=self.robot,
                meshes=self.meshes, **kwargs,
            )  # fmt: skip
            print(f"replayed {self.replay} ({frames} frames)")
            return 0
        metrics = viewer.view_live(
            self.experiment, overrides, self.speed, out=self.out, hold=self.hold,
            meshes=self.meshes, **kwargs,
        )  # fmt: skip
        shown = {k: v for k, v in metrics.items() if not isinstance(v, dict | list)}
        if self.out is None:
            shown.pop("out_dir", None)  # a temporary folder, gone now
        print(json.dumps(shown, indent=2))
        return 0

    def _check_host(self) -> bool:
        """Whether the (explicitly given) host is not a loopback address; warns if so."""
        from quadarm.viz.viewer import check_host, is_loopback

        check_host(self.host, allow_remote=True)
        if is_loopback(self.host):
            return False
        print(
            f"quadarm: warning: --host {self.host}: the viewer is reachable from other machines, "
            "without authentication",
            file=sys.stderr,
        )
        return True

    def _overrides(self) -> dict[str, object]:
        from quadarm.experiments.common import default_mount
        from quadarm.experiments.registry import get_experiment

        default_mount(self.robot)  # an unknown robot is refused before a viewer opens
        check_positive("--duration", self.duration, "s")
        config_cls, _ = get_experiment(self.experiment).load()
        names = {f.name for f in dataclasses.fields(config_cls)}
        if "duration_s" not in names:
            raise ConfigError(f"experiment {self.experiment!r} has no duration to set")
        over: dict[str, object] = {"duration_s": float(self.duration), "robot": self.robot}
        if self.mount is not None:
            over["mount"] = self.mount
        return over
