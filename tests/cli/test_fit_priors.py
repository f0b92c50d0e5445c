"""``ocgp fit --fit-hyperparameters`` with the physical priors (the default) and with
``--priors none``: the ``--help`` example on the demo's exported log, its warnings as one
line each, and one-line errors for bad values."""

from __future__ import annotations

from pathlib import Path

import pytest

from cli_runner import run

DEMO = Path(__file__).parents[1] / "robotlog" / "data" / "demo_episode.npz"
EXAMPLE = ["fit", DEMO, "--fit-hyperparameters", "--interaction-radius", "none"]


def _table(stdout: str) -> dict[str, list[str]]:
    return {line.split()[0]: line.split() for line in stdout.splitlines()
            if line.startswith(("tipping", "pushing"))}


def _warnings(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("ocgp: warning:")]


def test_the_help_example_without_priors_prints_the_over_confident_fit_in_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, stdout, stderr = run([*EXAMPLE, "--out", tmp_path / "m.npz", "--full-state",
                                tmp_path / "fs.npz", "--priors", "none"], capsys)
    assert code == 0, stderr
    assert "hyperparameters: maximum likelihood (--priors none)" in stdout
    assert float(_table(stdout)["tipping3"][5]) == pytest.approx(0.0064, abs=3e-4)
    lines = _warnings(stderr)
    assert any(line.startswith("ocgp: warning: tipping3: the fit is over-confident")
               for line in lines), stderr
    assert any(line.startswith("ocgp: warning: tipping1: the fitted signal_std ended at its "
                               "lower bound") for line in lines)
    assert all("\n" not in line for line in lines)
    assert len(stderr.splitlines()) == len(lines)  # nothing but those lines: no traceback


def test_the_help_example_with_the_default_priors_fits_no_6_mm_lengthscale(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, stdout, stderr = run([*EXAMPLE, "--out", tmp_path / "m.npz"], capsys)
    assert code == 0, stderr
    assert "hyperparameters: MAP with the physical priors (sensing resolution 0.003 m" in stdout
    assert float(_table(stdout)["tipping3"][5]) > 0.015
    assert not [line for line in _warnings(stderr) if "tipping3: the fit is over" in line]


@pytest.mark.parametrize(("args", "match"), [
    (["--priors", "strong"], "--priors: invalid choice: 'strong'"),
    (["--sensing-resolution", "0"], "--sensing-resolution"),
    (["--sensing-resolution", "0.5"], "--sensing-resolution"),
])
def test_bad_prior_options_are_one_line(args, match, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    code, _, stderr = run([*EXAMPLE, "--out", tmp_path / "m.npz", *args], capsys)
    assert code == 2
    assert match in stderr and "Traceback" not in stderr
