"""scripts/lifelong_compare.py: the library rows of lifelong sweeps against a plain sweep's
fresh episodes on the chosen scenes, matched by seed, pooled as the lifelong table is; and
scripts/episodes_table.py: arms of sweeps and single runs pooled the same way."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from typing import Any

import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def _load(name: str) -> Any:
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def script() -> Any:
    return _load("lifelong_compare")


def _metrics(success: bool, explore: int, violations: int = 0) -> dict[str, Any]:
    return {"success": success, "steps": explore + 10, "violations": violations,
            "modes": {"explore": explore, "exploit": 10},
            "calibration": {"coverage_2sigma": 0.95, "n": 100,
                            "contact": {"coverage_2sigma": 0.9, "n": 10}}}


def _write(path: Path, rows: list[dict[str, Any]]) -> Path:
    path.mkdir(parents=True)
    (path / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


def test_scenes_are_matched_by_seed_and_pooled(script: Any, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    from ocgp.experiments.sweep.lifelong import episode_row

    # two chains of four scenes: seeds 0-3 and 4-7; the library probes 10, fresh 40
    lib = [episode_row("library", c, i, 4 * c + i, _metrics(True, 10))
           for c in range(2) for i in range(4)]
    fresh = [{"pair": "safe/oc", "seed": s, **_metrics(s != 7, 40, violations=int(s == 6))}
             for s in (2, 3, 6, 7)]
    fresh.append({"pair": "safe/fs", "seed": 2, **_metrics(False, 99)})  # another pair
    fresh.append({"pair": "safe/oc", "seed": 99, **_metrics(False, 99)})  # not in a chain
    script.main(["--lifelong", str(_write(tmp_path / "ll", lib)),
                 "--fresh", str(_write(tmp_path / "fresh", fresh)), "--scenes", "3-4",
                 "--png", str(tmp_path / "curve.png")])
    out = capsys.readouterr().out
    assert "| library | 3-4 | 4 | 1.00 (0.51-1.00) | 20.0 | 10.0 | 0 (0) | 0.950 | 0.900 |" in out
    assert "| fresh | 3-4 | 4 | 0.75 (0.30-0.95) | 50.0 | 40.0 | 1 (1) |" in out
    assert "saved by the library: 75% (10.0 against 40.0)" in out
    assert "on the 3 scenes both arms succeeded in: 10.0 against 40.0" in out
    assert "one arm only" not in out
    assert (tmp_path / "curve.png").stat().st_size > 0


def test_two_sweeps_keep_their_chains_apart(script: Any, tmp_path: Path) -> None:
    from ocgp.experiments.sweep.lifelong import episode_row

    a = _write(tmp_path / "a", [episode_row("library", 0, 0, 0, _metrics(True, 1))])
    b = _write(tmp_path / "b", [episode_row("library", 0, 0, 1, _metrics(True, 1))])
    assert [r["chain"] for r in script.library_rows([a, b])] == [0, 1]
    twice = _write(tmp_path / "twice", [{"pair": "safe/oc", "seed": 0, **_metrics(True, 1)}])
    with pytest.raises(SystemExit, match="seed 0 is in the fresh sweeps twice"):
        script.fresh_rows([twice, twice], {0: (0, 0)})


def test_episodes_table_pools_sweeps_and_runs(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    table = _load("episodes_table")
    sweep = _write(tmp_path / "sweep", [{"pair": "safe/oc", "seed": s, "max_tip_deg": 1.0 + s,
                                         **_metrics(True, 30)} for s in range(3)])
    runs = []
    for s in range(2):
        run = tmp_path / f"s{s}"
        run.mkdir()
        prior = {"objects": 21, "dropped": [2] if s else []}
        run.joinpath("metrics.json").write_text(json.dumps(
            {"seed": s, "max_tip_deg": 0.5, "prior": prior, **_metrics(s == 0, 10)}))
        runs.append(str(run))
    table.main(["--arm", "fresh", str(sweep), "--arm", "library", *runs])
    out = capsys.readouterr().out.splitlines()
    assert out[2] == ("| fresh | 3 | 1.00 (0.44-1.00) | 40.0 | 30.0 | 0 (0) | 3.00 | 0.950 | "
                      "0.900 | 0 | 0 |")
    assert out[3] == ("| library | 2 | 0.50 (0.09-0.91) | 20.0 | 10.0 | 0 (0) | 0.50 | 0.950 | "
                      "0.900 | 1 | 21 |")
    with pytest.raises(SystemExit, match="neither a sweep"):
        table.main(["--arm", "x", str(tmp_path)])
