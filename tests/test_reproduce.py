"""``quadarm reproduce --quick --no-video``: the report exists, every table cell is filled and
no figure is empty."""

from __future__ import annotations

import json
import re

import numpy as np
from matplotlib.image import imread

from quadarm.cli import main


def test_quick_reproduction_report(tmp_path, capsys) -> None:
    out = tmp_path / "rep"
    code = main(["reproduce", "--quick", "--no-video", "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "report:" in printed
    html = (out / "report.html").read_text()
    md = (out / "report.md").read_text()
    for title in ("Experiment A", "Experiment B", "Experiment C", "Experiment D", "Workspace"):
        assert title in html and title in md
    # every table cell is filled
    for cell in re.findall(r"<td[^>]*>(.*?)</td>", html):
        assert cell.strip() not in ("", "None", "nan"), cell
    for line in md.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            assert all(c not in ("", "None", "nan") for c in cells), line
    # the paper's Table II values are beside ours
    assert "0.0058" in html and "0.0144" in html
    # every embedded figure decodes and is not blank
    assert html.count("data:image/png;base64,") >= 8
    for png in sorted((out / "figures").glob("*.png")):
        img = imread(png)
        assert img.shape[0] > 100 and img.shape[1] > 100
        assert float(np.std(img[..., :3])) > 0.02, png.name
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["quick"] is True and not metrics["errors"]
    assert metrics["goals_met"] + metrics["goals_not_met"] >= 30
    assert len(metrics["table2"]) == 3
    for sub in ("A-table2", "B-tracking-tde", "C-payload", "D-walk", "workspace"):
        assert (out / sub).is_dir()
