"""A planning episode's report says what its metrics.json says of the figures (issue 21,
item 12: the report, drawn before the figures were marked done, said ``figures: pending``)."""

from __future__ import annotations

import json

from ocgp.cli import main


def test_the_report_of_a_finished_episode_says_its_figures_were_written(tmp_path) -> None:
    out = tmp_path / "run"
    assert main(["experiment", "plan", "--scene", "paper", "--seed", "0", "--set",
                 "safe.max_steps=3", "--quiet",
                 "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["figures"] == "written"
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "<th>figures</th><td>written</td>" in page and "pending" not in page
