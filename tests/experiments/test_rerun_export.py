"""``write_episode_rrd(RUN)``: a planning run directory, as the run left it, becomes
``RUN/episode.rrd``; maps and arm links when the run stored them, without them otherwise."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from ocgp.errors import InvalidInputError  # noqa: E402
from ocgp.experiments.plan.episode import PlanConfig  # noqa: E402
from ocgp.experiments.plan.rerun_export import RECORDING, write_episode_rrd  # noqa: E402
from ocgp.experiments.runfiles import write_config  # noqa: E402
from ocgp.experiments.scene.catalog import make_scene  # noqa: E402
from ocgp.io.rundir import RunDir  # noqa: E402

STEPS = 8


def episode_arrays(seed: int = 0) -> dict[str, np.ndarray]:
    scene = make_scene("paper", seed)
    n, rows = len(scene.specs), STEPS + 1
    poses = np.zeros((rows, n, 7))
    poses[..., 0] = [s.x for s in scene.specs]
    poses[..., 1] = [s.y for s in scene.specs]
    poses[..., 6] = 1.0
    ee = np.stack([np.linspace(-0.25, -0.1, rows), np.zeros(rows)], axis=1)
    tips = np.tile(np.linspace(0, 0.05, rows)[:, None], (1, n))
    return {"ee": ee, "poses": poses, "tips_true": tips, "tips_obs": tips + 0.001,
            "mode": np.array(["start"] + ["explore"] * STEPS),
            "radii": np.array([s.radius for s in scene.specs])}


def entities(path) -> dict[str, int]:
    counts: dict[str, int] = {}
    for chunk in RrdReader(str(path)).store().stream():
        counts[chunk.entity_path] = counts.get(chunk.entity_path, 0) + chunk.num_rows
    return counts


def plan_run(tmp_path, **extra: np.ndarray):
    with RunDir(tmp_path / "run") as run:
        write_config(run, PlanConfig(seed=0))
        run.save_arrays("data.npz", **episode_arrays(), **extra)
    return run.path


def test_a_run_without_maps_gives_the_scene_and_series(tmp_path) -> None:
    out = write_episode_rrd(plan_run(tmp_path))
    assert out == tmp_path / "run" / RECORDING
    found = entities(out)
    assert found["/world/bottles"] == STEPS + 1 and found["/world/ee"] == STEPS + 1
    assert sum(k.startswith("/tips/true/") for k in found) == 5
    assert sum(k.startswith("/tips/observed/") for k in found) == 5
    assert not any(k.startswith("/maps") or k.startswith("/world/arm") for k in found)


def test_stored_maps_and_arm_links_are_recorded(tmp_path) -> None:
    arm = np.zeros((STEPS + 1, 6, 7))
    arm[..., 6] = 1.0
    run = plan_run(tmp_path, arm_link_poses=arm)
    X, Y = np.meshgrid(np.linspace(-0.3, 0.3, 9), np.linspace(-0.2, 0.2, 7))
    np.savez(run / "maps.npz", X=X, Y=Y, mean=0.1 * X, std=0.01 + 0 * X)
    found = entities(write_episode_rrd(run))
    assert found["/maps/mean"] == 1 and found["/maps/std"] == 1
    assert found["/world/arm/links"] == STEPS + 1


def test_an_interrupted_run_is_recorded_from_its_steps(tmp_path) -> None:
    run = tmp_path / "run"
    with RunDir(run) as rundir:
        write_config(rundir, PlanConfig(seed=0))
        log = rundir.stream("steps.jsonl")
        data = episode_arrays()
        for t in range(4):
            log.append(**{k: v[t] for k, v in data.items() if k != "radii"})
        log.close()
    assert entities(write_episode_rrd(run))["/world/bottles"] == 4


def test_what_is_not_a_planning_run_is_a_one_line_error(tmp_path) -> None:
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_episode_rrd(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(InvalidInputError, match="no config.toml"):
        write_episode_rrd(tmp_path / "empty")
    with RunDir(tmp_path / "nodata") as run:
        write_config(run, PlanConfig())
    with pytest.raises(InvalidInputError, match="neither data.npz nor steps.jsonl"):
        write_episode_rrd(run.path)
    other = tmp_path / "other"
    other.mkdir()
    (other / "config.toml").write_text("objects = 3\nrelocate = true\n", encoding="utf-8")
    with pytest.raises(InvalidInputError, match="not a planning run"):
        write_episode_rrd(other)
    bad = plan_run(tmp_path / "b")
    np.savez(bad / "maps.npz", X=np.zeros((2, 2)))
    with pytest.raises(InvalidInputError, match="maps.npz"):
        write_episode_rrd(bad)
    assert not (bad / RECORDING).exists()
    assert json.loads((bad / "status.json").read_text())["state"] == "complete"


def test_the_recording_is_the_runs_own_file(tmp_path) -> None:
    run = plan_run(tmp_path)
    write_episode_rrd(run)
    status = json.loads((run / "status.json").read_text())
    assert RECORDING in status["files"] and status["state"] == "complete"
    with RunDir(tmp_path / "run", overwrite=True):  # --overwrite may remove it
        pass
    assert not (run / RECORDING).exists()


def test_a_live_run_claims_the_recording_itself(tmp_path) -> None:
    with RunDir(tmp_path / "run") as run:
        write_config(run, PlanConfig(seed=0))
        run.save_arrays("data.npz", **episode_arrays())
        write_episode_rrd(run)
    assert RECORDING in json.loads((run.path / "status.json").read_text())["files"]
