"""scripts/coverage_parts.py, the decomposition of docs/uncertainty.md: it records the parts of
real prequential predictions and scores them as the calibration report does."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "coverage_parts.py"


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("coverage_parts", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_calibrated_gaussian_reads_its_nominal_shares(script, capsys):
    rng = np.random.default_rng(0)
    n = 20000
    latent, noise = np.full(n, 0.5e-4), np.full(n, 0.5e-4)
    y = np.where(rng.random(n) < 0.5, 0.1, 0.0)  # half of them "in contact" (> 1 deg)
    mu = y + rng.normal(0.0, np.sqrt(latent + noise))
    script.report(np.stack([y, mu, latent, latent, noise, noise], axis=1))
    row = next(line for line in capsys.readouterr().out.splitlines() if "as run" in line)
    pooled = [float(v) for v in row.split("|")[2].split("/")]
    assert pooled[0] == pytest.approx(0.683, abs=0.01)
    assert pooled[1] == pytest.approx(0.954, abs=0.01)


def test_an_episode_gives_finite_parts_and_changes_nothing_it_listens_to(script):
    import ocgp.experiments.plan.episode as planning

    before = planning.predict_before_learning
    parts = script.record(0, ["safe.max_steps=25", *script.PRESETS["3mm"]])
    assert planning.predict_before_learning is before
    assert parts.ndim == 2 and parts.shape[1] == 6 and len(parts) > 0
    assert np.all(np.isfinite(parts))
    y, mu, latent, plain, noise, base = parts.T
    assert np.all(latent >= plain - 1e-15) and np.all(noise >= base - 1e-15)
