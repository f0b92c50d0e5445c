"""``ocgp fit --gp-kind sparse --gp-budget N``: the bounded GP end to end (fit, save, load,
predict equal to the model in memory), its hyperparameter fit, the exact GP's size limit
lifted, and one-line errors for bad values."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cli_runner import run
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.gp import SparseOnlineGP
from ocgp.gp import online as gp_online
from ocgp.models import DEFAULT_GP, FullStateModel, GPDefaults, MultiObjectModel, load_model
from ocgp.robotlog import fit_full_state, fit_model, read_log, write_log
from robotlog.test_fit_sparse import raster_log

ROBOTS = ["-0.03,0,0.12", "0,0.01,0.12", "0.02,-0.02,0.12", "0.2,0,0.12"]


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 300-row raster over one bottle (299 training pairs), as CSV."""
    return write_log(raster_log(T=300), tmp_path_factory.mktemp("log") / "raster.csv")


def _predicted(stdout: str) -> tuple[np.ndarray, np.ndarray]:
    rows = json.loads(stdout)["predictions"]
    return np.array([r["mean"] for r in rows]), np.array([r["sigma"] for r in rows])


def test_sparse_fit_saves_loads_and_predicts_as_the_model_in_memory(
        log_csv: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, fs = tmp_path / "m.npz", tmp_path / "fs.npz"
    code, stdout, stderr = run(["fit", log_csv, "--out", out, "--gp-kind", "sparse",
                                "--gp-budget", "80", "--full-state", fs], capsys)
    assert code == 0, stderr
    assert "GP: bounded (--gp-kind sparse), budget 80 points each; held: bottle1 80" in stdout
    assert "(299 points, 80 held, input dim 4" in stdout
    log = read_log(log_csv)
    defaults = GPDefaults(kind="sparse", budget=80)
    want = fit_model(log, defaults=defaults)
    loaded = load_model(out)
    assert isinstance(loaded, MultiObjectModel)
    gp = loaded.models[0].gp
    assert isinstance(gp, SparseOnlineGP) and gp.sparse and gp.budget == 80
    assert gp.n == want.models[0].gp.n and gp.n_support == 80
    queries = np.array([[*map(float, r.split(",")), 0, 0, 0, 1.0] for r in ROBOTS])
    a, b = loaded.predict(queries, log.object_poses[-1]), want.predict(queries,
                                                                      log.object_poses[-1])
    np.testing.assert_allclose(a.mean, b.mean, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.var, b.var, rtol=0, atol=1e-12)
    code, stdout, stderr = run(["predict", out, "--json", *[f"--robot={r}" for r in ROBOTS]],
                               capsys)
    assert code == 0, stderr
    assert json.loads(stdout)["units"] == "rad"
    mean, sigma = _predicted(stdout)
    np.testing.assert_allclose(mean, b.mean, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sigma, np.sqrt(b.var), rtol=0, atol=1e-12)
    assert mean[1] > 0.2 and sigma[-1] == 0.0  # the bump learnt; 20 cm away: unaffected

    fs_model = load_model(fs)
    fs_want = fit_full_state(log, defaults=defaults)
    assert isinstance(fs_model, FullStateModel) and isinstance(fs_model.gp, SparseOnlineGP)
    np.testing.assert_allclose(fs_model.predict(queries, log.object_poses[-1])[0],
                               fs_want.predict(queries, log.object_poses[-1])[0], atol=1e-12)


def test_sparse_fit_of_hyperparameters_and_past_the_exact_limit(
        log_csv: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """--fit-hyperparameters fits the bounded GP on the points it holds before its budget
    fills (as fit_model does); a log over the exact GP's limit is refused for the exact GP
    and fitted by the bounded one."""
    out = tmp_path / "fitted.npz"
    code, stdout, stderr = run(["fit", log_csv, "--out", out, "--gp-kind", "sparse",
                                "--gp-budget", "120", "--fit-hyperparameters", "--seed", "2"],
                               capsys)
    assert code == 0, stderr
    want = fit_model(read_log(log_csv), defaults=GPDefaults(kind="sparse", budget=120),
                     fit_hyperparameters=True, rng=np.random.default_rng(2))
    got = load_model(out)
    assert isinstance(got, MultiObjectModel)
    np.testing.assert_allclose(got.models[0].gp.kernel.lengthscale,
                               want.models[0].gp.kernel.lengthscale, rtol=1e-12)
    assert got.models[0].gp.sparse

    monkeypatch.setattr(gp_online, "MAX_POINTS", 200)
    code, _, stderr = run(["fit", log_csv, "--out", tmp_path / "exact.npz"], capsys)
    assert code == 2 and "over the limit of 200 points" in stderr
    assert not (tmp_path / "exact.npz").exists()
    code, stdout, stderr = run(["fit", log_csv, "--out", tmp_path / "bounded.npz",
                                "--gp-kind", "sparse", "--gp-budget", "100"], capsys)
    assert code == 0, stderr
    assert load_model(tmp_path / "bounded.npz").models[0].gp.n_support <= 100


@pytest.mark.parametrize(("extra", "fragments"), [
    (["--gp-kind", "sparse", "--gp-budget", "1"], ["argument --gp-budget", "must be >= 2",
                                                    "'1'"]),
    (["--gp-kind", "sparse", "--gp-budget", "0"], ["argument --gp-budget", "'0'"]),
    (["--gp-kind", "sparse", "--gp-budget", "-5"], ["argument --gp-budget", "'-5'"]),
    (["--gp-kind", "sparse", "--gp-budget", "1.5"], ["argument --gp-budget",
                                                      "'1.5' is not an integer"]),
    (["--gp-kind", "sparse", "--gp-budget", "lots"], ["argument --gp-budget", "'lots'"]),
    (["--gp-kind", "sparse", "--gp-budget", "20001"], ["argument --gp-budget", "<= 20000"]),
    (["--gp-kind", "bounded"], ["argument --gp-kind", "'bounded'", "'sparse'"]),
    (["--gp-budget", "50"], ["--gp-budget 50", "--gp-kind sparse"]),
    (["--gp-kind", "sparse", "--gp-budget", "60", "--fit-hyperparameters"],
     ["--gp-budget 60", "--fit-hyperparameters", "63 boundary samples", "--gp-budget 73"]),
])
def test_bad_gp_options_are_one_line(log_csv: Path, tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str], extra: list[str],
                                     fragments: list[str]) -> None:
    out = tmp_path / "m.npz"
    code, stdout, stderr = run(["fit", log_csv, "--out", out, *extra], capsys)
    lines = stderr.strip().splitlines()
    assert code == 2 and len(lines) == 1 and not stdout, stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert not out.exists()


def test_help_and_default_budget_are_the_experiments(capsys: pytest.CaptureFixture[str]
                                                     ) -> None:
    assert DEFAULT_GP.budget == PlanConfig().gp.budget
    code, stdout, _ = run(["fit", "--help"], capsys)
    text = " ".join(stdout.split())
    assert code == 0
    for fragment in ["--gp-kind {exact,sparse}", "(default: exact)", "--gp-budget N",
                     f"(default: {PlanConfig().gp.budget})", "--gp-kind sparse --gp-budget 500"]:
        assert fragment in text, fragment
