"""experiments.runfiles: the resolved config and the report of a run directory."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from ocgp.experiments.runfiles import figures_done, figures_pending, write_config, write_report
from ocgp.io.config import config_class, load_config, setting
from ocgp.io.rundir import RunDir


@config_class
class Sub:
    beta: float = 2.0


@config_class
class Cfg:
    seed: int = 0
    sub: Sub = setting(default_factory=Sub)


def test_config_round_trip(tmp_path: Path) -> None:
    cfg = load_config(Cfg, overrides=["seed=4", "sub.beta=0.5"])
    run = RunDir(tmp_path / "run")
    path = write_config(run, cfg)
    assert path.name == "config.toml"
    assert load_config(Cfg, path) == cfg  # --config of the run's file reproduces the run
    assert path.read_text().startswith("# resolved config of Cfg")


def test_write_report_helper(tmp_path: Path) -> None:
    run = RunDir(tmp_path / "run")
    write_config(run, Cfg())
    run.write_metrics({"score": 0.75})
    fig = Figure(figsize=(1, 1))
    fig.subplots().plot([0, 1])
    run.save_figure(fig, "fig.png")
    out = write_report(run, "Run", sections=[("Figure", "fig.png", "How to read it.")], seed=0)
    text = out.read_text()
    assert "0.75" in text and "seed = 0" in text and "started" in text
    assert "data:image/png;base64," in text


def test_the_figures_state_says_pending_off_written_or_failed_with_each_error():
    metrics: dict = {}
    figures_pending(metrics, False)
    assert metrics == {"figures": "off"}
    figures_pending(metrics, True)
    assert metrics == {"figures": "pending"}
    figures_done(metrics, [])
    assert metrics == {"figures": "written"}
    figures_done(metrics, ["tips.png: ValueError: x", "maps.png: OSError: y"])
    assert metrics == {"figures": "failed",
                       "figures_error": "tips.png: ValueError: x; maps.png: OSError: y"}
