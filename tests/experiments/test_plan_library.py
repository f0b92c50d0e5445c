"""The model library in planning episodes: off changes nothing (data.npz bytes), bad settings
are one line, episodes extend the library and the next one uses it, and a two-scene lifelong
chain runs end to end."""

from __future__ import annotations

import csv
import hashlib
import json
from dataclasses import replace
from pathlib import Path

import pytest

from ocgp.cli import main
from ocgp.errors import ConfigError, InvalidInputError
from ocgp.experiments.plan.episode import PlanConfig, run_episode
from ocgp.experiments.sweep.run import SweepConfig, run_sweep
from ocgp.io.config import load_config
from ocgp.io.library import ModelLibrary

TINY = ["safe.max_steps=40", "figures=false"]


def _cfg(*extra: str) -> PlanConfig:
    cfg: PlanConfig = load_config(PlanConfig, None, [*TINY, *extra])
    return cfg


def _sha(path: Path) -> str:
    return hashlib.sha256((path / "data.npz").read_bytes()).hexdigest()


@pytest.mark.parametrize(("items", "needle"), [
    (["prior.mean=true"], "prior.mean = true needs prior.library = true"),
    (["prior.library=true"], "uses nothing"),
    (["prior.library=true", "prior.mean=true", "model=\"fs\""], "object-centric model"),
    (["prior.library=true", "prior.mean=true", "gp.kind=\"sparse\""], "gp.kind"),
])
def test_bad_prior_settings_are_one_line(items: list[str], needle: str) -> None:
    with pytest.raises(ConfigError, match=needle) as exc:
        _cfg(*items)
    assert "\n" not in str(exc.value)


def test_library_needs_a_directory(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="--library DIR"):
        run_episode(_cfg("prior.library=true", "prior.mean=true"), tmp_path / "run",
                    progress=False)
    cfg: SweepConfig = load_config(SweepConfig, None, ['pairs=["safe/oc", "safe/fs"]'])
    with pytest.raises(InvalidInputError, match="'safe/fs' keeps no object-centric"):
        run_sweep(cfg, tmp_path / "sweep", library=tmp_path / "lib", progress=False)


def test_library_off_changes_nothing_and_episodes_extend_it(tmp_path: Path) -> None:
    plain = run_episode(_cfg(), tmp_path / "plain", progress=False)
    lib = tmp_path / "lib"
    kept = run_episode(_cfg(), tmp_path / "kept", progress=False, library=lib)
    assert _sha(tmp_path / "plain") == _sha(tmp_path / "kept")  # recording changes no model
    assert "prior" not in plain.metrics
    prior = kept.metrics["prior"]
    assert prior["objects"] == 0 and prior["written"] > 0
    entries = ModelLibrary(lib).entries()
    assert len(entries) == prior["written"]
    for e in entries:  # what the robot knew of each object: its kind, never its physics
        assert e.key.startswith("cylinder-r")
        assert not {"mass", "friction", "com_height", "kind"} & set(e.meta)
        assert e.arrays["X"].shape[1] == 2 and e.arrays["X"].shape[0] == e.meta["points"]
    used = run_episode(replace(_cfg("prior.library=true", "prior.mean=true",
                                    "prior.hyperparameters=true"), seed=1),
                       tmp_path / "used", progress=False, library=lib)
    p = used.metrics["prior"]
    assert p["objects"] == len(entries) and sum(p["kinds"].values()) == len(entries)
    assert p["fits"] and all("lengthscale_m" in f for f in p["fits"].values())
    written = json.loads((tmp_path / "used" / "metrics.json").read_text())["prior"]["written"]
    assert len(ModelLibrary(lib).entries()) == len(entries) + written


def test_two_scene_lifelong_chain(tmp_path: Path) -> None:
    out = tmp_path / "ll"
    code = main(["experiment", "plan-sweep", "--lifelong", "--scene", "paper", "--seeds", "0-1",
                 "--chains", "1", "--jobs", "2", "--set", "episode.safe.max_steps=40",
                 "--set", "prior.library=true", "--set", "prior.mean=true", "--out", str(out),
                 "--quiet"])
    assert code == 0
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["arm"], r["index"], r["seed"]) for r in rows] == [
        ("library", "0", "0"), ("library", "1", "1"), ("fresh", "0", "0"), ("fresh", "1", "1")]
    assert rows[0]["prior_objects"] == "0" and int(rows[1]["prior_objects"]) > 0
    assert all(r["prior_objects"] == "0" for r in rows[2:])
    # the chain's first scene has no library yet: it is the fresh episode, bit for bit
    first = out / "chains"
    assert _sha(first / "library-0" / "000-s0") == _sha(first / "fresh-0" / "000-s0")
    assert (out / "lifelong.png").stat().st_size > 0
    text = (out / "lifelong.md").read_text()
    assert "| library | 1-2 |" in text and "| fresh | 2-2 |" in text
    assert ModelLibrary(out / "libraries" / "chain-0").entries()
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["arms"]["library"]["all"]["episodes"] == 2


@pytest.mark.parametrize(("extra", "needle"), [
    (["--chains", "2"], "--chains is for --lifelong"),
    (["--lifelong", "--resume", "--out", "x"], "does not resume"),
    (["--lifelong", "--chains", "3", "--seeds", "0-1"], "chains = 3 needs at least as many"),
    (["--lifelong", "--grid", "safe.beta=2,3"], "takes no --grid"),
])
def test_lifelong_refusals_are_one_line(extra: list[str], needle: str,
                                        capsys: pytest.CaptureFixture[str],
                                        tmp_path: Path) -> None:
    code = main(["experiment", "plan-sweep", "--quiet", *extra,
                 *([] if "--out" in extra else ["--out", str(tmp_path / "s")])])
    err = capsys.readouterr().err.strip()
    assert code == 2 and needle in err and len(err.splitlines()) == 1, err
