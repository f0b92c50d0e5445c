"""``ocgp experiment plan-sweep`` options: --grid, --backend, --address; one-line errors, and
a resumed sweep that must keep its grid."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import pytest

from cli_runner import run
from ocgp.cli import main
from ocgp.experiments.sweep.config import SweepConfig
from ocgp.io.config import load_config

TINY = ["experiment", "plan-sweep", "--seeds", "0", "--jobs", "1", "--set",
        'pairs=["straight"]', "--set", "episode.safe.max_steps=3", "--quiet"]


def _one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    return err[0]


@pytest.mark.parametrize(("extra", "fragments"), [
    (["--grid", "safe.treshold_deg=7,10"], ["safe.treshold_deg", "did you mean"]),
    (["--grid", "safe.threshold_deg=7,45"], ["--grid", "safe.threshold_deg=45"]),
    (["--grid", "scene=paper,moon"], ["--grid", "scene", "moon"]),
    (["--grid", "seed=1,2"], ["'seed'", "--seeds"]),
    (["--grid", "safe.beta"], ["key=v1,v2"]),
    (["--grid", "episode.safe.treshold_deg=7,10"], ["did you mean", "'safe.threshold_deg'"]),
    (["--grid", "episode.seed=1,2"], ["--grid", "'seed'", "--seeds"]),
    (["--grid", "pairs=safe/oc,straight"], ["--grid", "'pairs'", "--set pairs="]),
    (["--set", "safe.treshold_deg=7"], ["did you mean", "'episode.safe.threshold_deg'"]),
    (["--set", "seed=3"], ["--set", "'seed'", "--seeds 3"]),
    (["--set", "planner=safe"], ["--set", "'planner'", "pairs"]),
    (["--address", "127.0.0.1:1"], ["address", "--backend ray"]),
    (["--backend", "ray", "--address", "127.0.0.1:1"], ["127.0.0.1:1", "ray start --head"]),
    # issue 21: a '/' in the host hung past 200 s; a port above 65535 was "refused"
    (["--backend", "ray", "--address", "host/x:1"], ["'host/x:1'", "HOST:PORT"]),
    (["--backend", "ray", "--address", "127.0.0.1:70000"], ["'127.0.0.1:70000'", "1 to 65535"]),
    (["--backend", "ray", "--address", "127.0.0.1:0"], ["'127.0.0.1:0'", "1 to 65535"]),
    (["--backend", "ray", "--address", "ray://:10001"], ["'ray://:10001'", "HOST:PORT"]),
    (["--seeds", "0-999999"], ["1,000,000 seeds", "100,000", "split"]),
    (["--seeds", "0-60000,60001-120000"], ["120,001 seeds", "split"]),
    (["--seeds", "0-60000", "--set", 'pairs=["straight","safe/oc"]'],
     ["120,002 episodes", "1 grid cells x 60,001 seeds x 2 pairs", "at most 50,000"]),
])
def test_bad_sweep_options_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                        extra: list[str], fragments: list[str]) -> None:
    out = tmp_path / "x"
    message = _one_line_error(capsys, [*TINY, *extra, "--out", str(out)])
    for fragment in fragments:
        assert fragment in message, message
    assert not out.exists()  # refused before anything was written


def test_ray_missing_is_one_line_naming_the_extra(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str],
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    out = tmp_path / "x"
    message = _one_line_error(capsys, [*TINY, "--backend", "ray", "--out", str(out)])
    assert "pip install 'ocgp[ray]'" in message
    assert not out.exists()


def test_grid_columns_and_a_resume_that_must_keep_the_grid(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]
                                                           ) -> None:
    out = tmp_path / "sweep"
    assert main([*TINY, "--grid", "safe.beta=2,3", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| straight | 2 | 0/1 | 0-79% |" in printed and "| straight | 3 | 0/1 |" in printed
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["safe.beta"], r["pair"], r["seed"]) for r in rows] == [
        ("2.0", "straight", "0"), ("3.0", "straight", "0")]
    message = _one_line_error(capsys, ["experiment", "plan-sweep", "--resume", "--out",
                                       str(out), "--grid", "safe.beta=2", "--quiet"])
    assert "grid" in message and "safe.beta=2,3" in message
    # the same grid (from its config.toml) resumes with nothing left to run
    assert main(["experiment", "plan-sweep", "--resume", "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / "metrics.json").read_text())["resumed_episodes"] == 2


def test_an_arm_sweep_has_the_arm_columns(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """``--robot panda`` runs the episodes with the arm; results.csv adds arm_contacts,
    ik_error_m_median and unreachable_steps (a floating sweep keeps its columns)."""
    out = tmp_path / "arm"
    assert main([*TINY, "--robot", "panda", "--out", str(out)]) == 0
    capsys.readouterr()
    with (out / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 1 and rows[0]["pair"] == "straight"
    assert int(rows[0]["arm_contacts"]) >= 0 and int(rows[0]["unreachable_steps"]) >= 0
    assert 0.0 <= float(rows[0]["ik_error_m_median"]) < 0.01
    logged = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()
              if line.strip()]
    assert [r["robot"] for r in logged if "pair" in r] == ["panda"]


def test_episode_keys_in_either_spelling_in_set_and_grid(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    """--set safe.threshold_deg=7 is --set episode.safe.threshold_deg=7, --grid
    episode.safe.beta=2,3 is --grid safe.beta=2,3: the same config.toml (which says what ran)
    and the same table; a sweep resumes with the grid spelled the other way."""
    short, long = tmp_path / "short", tmp_path / "long"
    code, printed_short, err = run([*TINY, "--set", "safe.threshold_deg=7", "--grid",
                                    "episode.safe.beta=2,3", "--out", short], capsys)
    assert code == 0, err
    code, printed_long, err = run([*TINY, "--set", "episode.safe.threshold_deg=7", "--grid",
                                   "safe.beta=2,3", "--out", long], capsys)
    assert code == 0, err
    cfg = load_config(SweepConfig, short / "config.toml")
    assert cfg == load_config(SweepConfig, long / "config.toml")
    assert 'grid = ["safe.beta=2,3"]' in (short / "config.toml").read_text()
    assert cfg.grid == ["safe.beta=2,3"] and cfg.episode.safe.threshold_deg == 7.0
    assert cfg.pairs == ["straight"] and cfg.jobs == 1  # the sweep's own keys stay its own
    def table(printed: str) -> list[list[str]]:  # the rows up to mean steps (not timings)
        return [line.split("|")[1:8] for line in printed.splitlines()
                if line.startswith("| straight")]

    assert len(table(printed_short)) == 2 and table(printed_short) == table(printed_long)
    with open(short / "results.csv") as fh:
        assert [r["safe.beta"] for r in csv.DictReader(fh)] == ["2.0", "3.0"]
    code, _, err = run(["experiment", "plan-sweep", "--resume", "--out", short, "--quiet",
                        *TINY[2:-1], "--set", "episode.safe.threshold_deg=7",
                        "--grid", "safe.beta=2,3"], capsys)
    assert code == 0, err
    assert json.loads((short / "metrics.json").read_text())["resumed_episodes"] == 2
