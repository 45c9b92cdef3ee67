"""The pages quadarm serves and writes, opened by headless Chromium (tests/browser.py): the
report and the meshcat viewer load without a console error, an uncaught exception or a failed
request, every figure decodes at its file's size, and the screenshots are not blank; the
viewer's shows the robot (its pixels, against the same view with the robot deleted)."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from browser import chromium

#: The HyQ trunk's colour (green: rgba 0 0.75 0 in the model, its mesh's colour) is
#: told from the viewer's blue background and grey grid by its green channel.
GREEN_MARGIN = 40


def green_pixels(rgb: np.ndarray) -> int:
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(np.sum((g > r + GREEN_MARGIN) & (g > b + GREEN_MARGIN)))


@pytest.fixture(scope="module")
def small_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A report of one real, shortened case (experiment C, 3 s in the oracle world: ~3 s),
    assembled by the reproduction's own report writer, with a stress campaign's section (its
    files written by the campaign's writer: tests/stress_fixture.py)."""
    from quadarm.report.build import write_report
    from quadarm.report.stress_section import load_stress
    from quadarm.reproduce import ReproduceConfig, plan, run_task
    from stress_fixture import write_fake_campaign

    out = tmp_path_factory.mktemp("report")
    config = ReproduceConfig(out=out, quick=True, video=False, oracle=False, meshes=False)
    task = next(t for t in plan(config) if t.key == "C")
    overrides = {**dict(task.overrides), "duration_s": 3.0, "attach_time_s": 1.0}
    task = replace(task, overrides=(*overrides.items(), ("world", "oracle")))
    results = {task.key: run_task(task)}
    assert "error" not in results[task.key], results
    write_fake_campaign(out / "stress")
    write_report(config, [task], results, {}, 1.0, load_stress(out / "stress", ran_here=False))
    return out


def check_report_page(folder: Path) -> None:
    """``folder``'s report.html in Chromium: no error, every figure decoded at its PNG's size,
    a screenshot with content."""
    html = (folder / "report.html").read_text()
    n_img = html.count("<img ")
    assert n_img >= 1 and "missing figure" not in html
    with chromium() as page:
        page.goto((folder / "report.html").as_uri())
        images = page.images()
        shot = page.screenshot(full_page=True)
        assert page.errors == [], page.errors
    assert len(images) == n_img, images
    bad = [i for i in images if not (i["complete"] and i["width"] > 0 and i["height"] > 0)]
    assert not bad, f"figures that did not decode: {bad}"
    for img in images:  # the decoded size is the file's (report/build.py: "figures/…" copies)
        name = img["alt"].split("/")[-1]
        files = sorted((folder / "figures").glob(f"*_{name}"))
        sizes = {Image.open(f).size for f in files}
        assert (img["width"], img["height"]) in sizes, (img, sizes)
    ink = np.mean(np.any(shot < 200, axis=-1))  # text, tables and figures on white
    assert shot.shape[0] > 700 and float(np.std(shot)) > 20 and ink > 0.02, (shot.shape, ink)


def test_report_in_chromium(small_report: Path) -> None:
    html = (small_report / "report.html").read_text()
    assert "<h2>Stress campaign</h2>" in html and 'alt="fig_push_standing_max_N.png"' in html
    check_report_page(small_report)  # the stress section's plots among the figures


def test_a_missing_figure_fails_the_check(small_report: Path, tmp_path: Path) -> None:
    """The check can fail: a figure whose data does not decode is caught."""
    broken = tmp_path / "report"
    broken.mkdir()
    (broken / "figures").mkdir()
    html = (small_report / "report.html").read_text()
    head, _, rest = html.partition("data:image/png;base64,")
    (broken / "report.html").write_text(head + "data:image/png;base64,AAAA" + rest[40:])
    with pytest.raises(AssertionError, match="did not decode"):
        check_report_page(broken)


def test_viewer_in_chromium_shows_the_robot() -> None:
    from quadarm.sim.plant import Plant
    from quadarm.viz.viewer import open_viewer

    plant = Plant()
    viewer = open_viewer(plant.model, backend="meshcat", port=0, announce=lambda _: None)
    try:
        assert viewer.server is not None
        with chromium(800, 600) as page:
            page.goto(viewer.server.web_url, settle_s=0.5)
            viewer.sink.show(plant.data.qpos)  # the home pose
            robot = _wait_for(page, lambda s: green_pixels(s) > 2000)
            viewer.sink.vis["quadarm"].delete()  # type: ignore[attr-defined]
            empty = _wait_for(page, lambda s: green_pixels(s) < 100)  # the axes' y line
            assert page.errors == [], page.errors
    finally:
        viewer.close()
    h, w = robot.shape[:2]
    centre = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
    n_green, n_green_empty = green_pixels(robot[centre]), green_pixels(empty[centre])
    changed = float(np.mean(np.any(np.abs(robot - empty) > 30, axis=-1)[centre]))
    assert float(np.std(empty)) > 10, "the viewer's page is blank"
    assert n_green > 2000, f"the trunk is not in the centre: {n_green} green pixels"
    assert n_green_empty < 100, f"without the robot {n_green_empty} green pixels: check unsound"
    assert changed > 0.03, f"the robot covers {changed:.1%} of the centre"


def _wait_for(page, ok, timeout_s: float = 15.0) -> np.ndarray:  # type: ignore[no-untyped-def]
    """A screenshot once ``ok(screenshot)`` holds (the websocket and WebGL draw asynchronously);
    the last one after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while True:
        shot = page.screenshot()
        if ok(shot) or time.monotonic() > end:
            return shot
        time.sleep(0.2)
