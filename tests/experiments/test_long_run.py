"""``ocgp experiment long`` end to end at a tiny size: the contract's metrics, the run files,
and one-line errors for bad keys."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ocgp.cli import main
from ocgp.io.npz import read_npz

CONTRACT = ("update_ms_first_1000", "update_ms_last_1000", "rss_mb_max", "observations")


def test_a_tiny_long_run_writes_the_contract_keys(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    # budget 70: each GP starts with 63 boundary samples, so the run crosses its budget
    assert main(["experiment", "long", "--objects", "2", "--set", "steps=40", "--set",
                 "gp.kind=sparse", "--set", "gp.budget=70", "--set", "predict_every=5",
                 "--quiet", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "prequential: RMSE" in printed and str(out) in printed
    metrics = json.loads((out / "metrics.json").read_text())
    for key in CONTRACT:
        assert metrics[key] is not None and metrics[key] >= 0, key
    assert metrics["observations"] > 0 and metrics["gp_kind"] == "sparse"
    assert set(metrics["prequential"]) >= {"rmse_deg", "nlpd", "coverage_2sigma"}
    assert 0.0 <= metrics["prequential"]["coverage_2sigma"] <= 1.0
    assert metrics["largest_gp_points"] > 70  # beyond the budget: bounded GP
    assert metrics["figures"] == "written"
    # issue 21, item 12: the report's metrics said "pending" while metrics.json said written
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "<th>figures</th><td>written</td>" in page and "pending" not in page
    for name in ("config.toml", "data.npz", "steps.jsonl", "cost.png", "prequential.png",
                 "report.html"):
        assert (out / name).is_file(), name
    data = read_npz(out / "data.npz", "a long run", "rerun it")
    assert data["obs_y"].shape == data["obs_update_ms"].shape == (metrics["observations"],)
    assert np.all(np.asarray(data["obs_var"]) >= 0)
    assert len((out / "steps.jsonl").read_text().splitlines()) == 40
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "complete"


def test_bad_gp_kind_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["experiment", "long", "--set", "gp.kind=fast", "--quiet", "--out",
                 str(tmp_path / "x")])
    err = capsys.readouterr().err.strip()
    assert code != 0 and "gp.kind" in err and "fast" in err and len(err.splitlines()) == 1


def test_overlapping_windows_are_said(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # issue 21: under 2,000 observations "first 1000" and "last 1000" were the same window,
    # silently.
    out = tmp_path / "run"
    assert main(["experiment", "long", "--objects", "1", "--set", "steps=12", "--set",
                 "figures=false", "--quiet", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    metrics = json.loads((out / "metrics.json").read_text())
    n = metrics["observations"]
    assert metrics["windows_overlap"] is True
    assert metrics["windows_note"] == (f"first and last 1000 are the same window: all {n} "
                                       "observations")
    assert f"({metrics['windows_note']})" in printed


def test_window_note_names_the_overlap() -> None:
    from ocgp.experiments.long.run import window_note

    assert window_note(2000) == "" and window_note(50_000) == ""
    assert window_note(1500) == ("first and last 1000 overlap: 1500 observations, the middle "
                                 "500 in both")
    assert "same window: all 1000" in window_note(1000)


def test_the_exact_cap_stops_before_a_gp_reaches_its_point_limit() -> None:
    from ocgp.experiments.long.run import EXACT_MAX_STEPS
    from ocgp.gp.online import MAX_POINTS

    assert EXACT_MAX_STEPS // 4 < MAX_POINTS  # the largest GP holds about a quarter


@pytest.mark.parametrize("steps", ["72001", "10000000"])
def test_the_exact_gp_is_refused_for_a_run_whose_cost_explodes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], steps: str) -> None:
    out = tmp_path / "x"
    code = main(["experiment", "long", "--set", f"steps={steps}", "--quiet", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1, err
    assert "gp.kind=sparse" in err[0] and f"steps={steps}" in err[0] and "72,000" in err[0]
    assert not out.exists()


def test_a_large_run_says_its_cost_before_it_starts() -> None:
    from ocgp.experiments.long.run import LongRunConfig, cost_line
    from ocgp.experiments.open_loop.config import ModelConfig

    assert cost_line(LongRunConfig(steps=5000)) is None
    exact = cost_line(LongRunConfig(steps=40_000))
    assert exact is not None and "10,000 points" in exact and "1.2 GB" in exact
    assert "gp.kind=sparse" in exact
    sparse = cost_line(LongRunConfig(steps=1_000_000, gp=ModelConfig(kind="sparse")))
    assert sparse is not None and "1,000,000 steps, about 2.1 h" in sparse
