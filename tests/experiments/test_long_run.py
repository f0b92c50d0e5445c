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
