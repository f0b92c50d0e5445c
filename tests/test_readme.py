"""Every command the README shows is run here: its Python blocks as written, its ``ocgp``
commands parsed (each must be a valid command line today) and the cheap ones run for real.
The same holds for the docs pages the README's longer sections moved to (``PAGES``); the
tutorials are executed by the docs build itself (tests/test_docs_site.py).

``make demo`` and ``make test`` are the CI itself; the sweeps over 20 seeds are run at a small
size by tests/experiments/test_run_integrity.py with the same flags.
"""

from __future__ import annotations

import math
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from ocgp.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = (README, *(ROOT / "docs" / f"{name}.md"
                   for name in ("quickstart", "results", "runs", "benchmarks", "outcomes")))
"""The README, the pages its sections moved to when it was made short, and the guide to
shapes and outcomes (its Python cheap and without side effects)."""
SCENES = ROOT / "docs" / "scenes.md"
"""The scene-file guide: its Python registers a scene family, so it runs in its own process."""
GUIDES = (*(ROOT / "docs" / f"{name}.md" for name in
            ("gp_fitting", "kernels", "perception", "planning", "robot_logs", "sim", "world")),
          *(ROOT / "docs" / "tutorials" / f"{name}.md" for name in ("own_scene",
                                                                    "perception_noise")))
"""The guides with Python blocks or commands, and the tutorials' commands (their executed
blocks, ``python exec="on"``, run as the site builds)."""


def _blocks(language: str, pages: tuple[Path, ...] = PAGES) -> list[str]:
    return [block for page in pages for block in
            re.findall(rf"```{language}\n(.*?)```", page.read_text(encoding="utf-8"), re.S)]


def _block_ids(language: str) -> list[str]:
    return [f"{page.name}:{k}" for page in PAGES for k in range(len(_blocks(language, (page,))))]


def _commands(pages: tuple[Path, ...] = PAGES) -> list[list[str]]:
    """The ``ocgp`` command lines of the pages' bash blocks, comments cut."""
    out = []
    for block in _blocks("bash", pages):
        block = re.sub(r"\\\n\s*", " ", block)  # continuation lines join their command
        for line in block.splitlines():
            line = line.split("#", 1)[0].strip()
            if line.startswith("ocgp "):
                out.append(shlex.split(line)[1:])
    return out


@pytest.fixture(scope="module")
def episode_csv(tmp_path_factory) -> Path:
    """A short real episode as a robot log: the end effector pushes a tipping bottle."""
    from ocgp.robotlog import RobotLog, write_log
    from ocgp.sim import ObjectSpec, TabletopPushEnv

    env = TabletopPushEnv(objects=[ObjectSpec.tipping(x=0.0, y=0.0)], seed=0,
                          obs_noise_std=math.radians(0.5))
    obs, info = env.reset(seed=0, options={"ee_xy": (-0.1, 0.0)})
    rows = [(obs["ee_pose"], obs["object_poses"], obs["tip_angles"])]
    for action in [(0.01, 0.0)] * 9 + [(-0.01, 0.0)] * 9:
        obs, _, _, _, info = env.step(action)
        rows.append((obs["ee_pose"], obs["object_poses"], obs["tip_angles"]))
    env.close()
    log = RobotLog(np.arange(len(rows)) * 0.1, np.array([r[0] for r in rows]),
                   np.array([r[1] for r in rows]), np.array([r[2] for r in rows]),
                   ["bottle1"], object_radii=[0.04])
    return write_log(log, tmp_path_factory.mktemp("log") / "episode.csv")


def test_the_readme_shows_python_and_ocgp_commands():
    assert len(_blocks("python", (README,))) >= 1 and len(_commands((README,))) >= 4
    assert len(_blocks("python")) >= 8 and len(_commands()) >= 20  # with the pages


@pytest.mark.parametrize("index", range(len(_blocks("python"))), ids=_block_ids("python"))
def test_every_python_block_runs(index, episode_csv, tmp_path, monkeypatch, capsys):
    (tmp_path / "episode.csv").write_bytes(episode_csv.read_bytes())
    monkeypatch.chdir(tmp_path)
    code = _blocks("python")[index]
    name = _block_ids("python")[index]
    exec(compile(code, f"{name} (python block)", "exec"), {"__name__": "readme"})


@pytest.mark.parametrize("argv", _commands(), ids=" ".join)
def test_every_ocgp_command_is_valid(argv):
    args = build_parser().parse_args(argv)
    assert callable(args.func)


def test_the_own_data_commands_run_as_written(episode_csv, tmp_path, monkeypatch, capsys):
    (tmp_path / "episode.csv").write_bytes(episode_csv.read_bytes())
    monkeypatch.chdir(tmp_path)
    own = [c for c in _commands() if c[0] in ("fit", "predict", "report") and
           not c[1].startswith("runs/")]
    assert [c[0] for c in own] == ["fit", "fit", "predict", "report"]  # exact, bounded
    for argv in own:
        assert main(argv) == 0, argv
    assert "bottle1" in capsys.readouterr().out


def test_report_of_a_run_directory_runs(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["experiment", "plan", "--planner", "straight", "--set", "figures=false",
                 "--out", str(out), "--quiet"]) == 0
    assert main(["report", str(out)]) == 0
    assert "complete" in capsys.readouterr().out


@pytest.mark.parametrize("argv", _commands((SCENES,)), ids=" ".join)
def test_every_scene_guide_command_is_valid(argv):
    args = build_parser().parse_args(argv)
    assert callable(args.func)


def test_the_scene_guides_python_runs_as_written(tmp_path):
    """Its blocks in one fresh interpreter (a registration is per process), then the family
    it registered and the file it wrote are there."""
    import subprocess
    import sys

    code = "\n".join(_blocks("python", (SCENES,))) + (
        "\nfrom ocgp.experiments.scene.catalog import SCENE_FAMILIES\n"
        "assert 'lone' in SCENE_FAMILIES.names(), SCENE_FAMILIES.names()\n"
        "print(make_scene('lone', 2).name)\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["lone/2"]
    assert (tmp_path / "paper3.toml").read_text().startswith("name = ")


def _guide_block_ids() -> list[str]:
    return [f"{page.name}:{k}" for page in GUIDES
            for k in range(len(_blocks("python", (page,))))]


def _expected_output(code: str) -> list[str]:
    """What a block says it prints: its ``# -> text`` comments (up to a double space, after
    which a remark may follow)."""
    return [line.split("# -> ", 1)[1].split("  ")[0].strip()
            for line in code.splitlines() if "# -> " in line]


@pytest.mark.parametrize("argv", _commands(GUIDES), ids=" ".join)
def test_every_guide_command_is_valid(argv):
    args = build_parser().parse_args(argv)
    assert callable(args.func)


def test_the_guides_show_python_and_commands():
    assert len(_blocks("python", GUIDES)) >= 11 and len(_commands(GUIDES)) >= 15


@pytest.mark.parametrize("index", range(len(_blocks("python", GUIDES))),
                         ids=_guide_block_ids())
def test_every_guide_python_block_runs_and_prints_what_it_says(index, episode_csv, tmp_path,
                                                              monkeypatch, capsys):
    (tmp_path / "episode.csv").write_bytes(episode_csv.read_bytes())
    monkeypatch.chdir(tmp_path)
    code = _blocks("python", GUIDES)[index]
    name = _guide_block_ids()[index]
    exec(compile(code, f"{name} (python block)", "exec"), {"__name__": "guide"})
    printed = capsys.readouterr().out
    for expected in _expected_output(code):
        assert expected in printed, (name, expected, printed)
