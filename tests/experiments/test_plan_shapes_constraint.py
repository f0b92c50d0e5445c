"""Planning end to end on a scene of shapes (a bottle, two boxes, an L): the figures and the
rerun recording draw each object's outline; and ``displacement_bound``, the same safe planner
keeping how far the objects move in a step below a bound."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ocgp.cli import main


def _run(tmp_path, name, *extra):
    out = tmp_path / name
    code = main(["experiment", "plan", "--scene-file", "mixed_row", "--seed", "3",
                 "--set", "safe.max_steps=40", *extra, "--out", str(out), "--quiet"])
    assert code == 0
    return out, json.loads((out / "metrics.json").read_text())


def test_a_scene_of_shapes_plans_and_draws_its_outlines(tmp_path, capsys):
    pytest.importorskip("rerun")
    from rerun.chunk import RrdReader

    from ocgp.experiments.plan.config import PlanConfig
    from ocgp.experiments.plan.figures import _yaws
    from ocgp.experiments.plan.outcome import episode_trace
    from ocgp.experiments.scene.catalog import episode_scene
    from ocgp.io.config import load_config

    out, metrics = _run(tmp_path, "shapes", "--rerun")
    assert metrics["figures"] == "written", metrics.get("figures_error")
    for name in ("paths.png", "maps.png", "tips.png", "episode.gif", "episode.rrd"):
        assert (out / name).is_file(), name
    # the figures' trace carries the outlines and every row's yaw
    cfg = load_config(PlanConfig, out / "config.toml")
    scene = episode_scene(cfg, base=out)[0]
    data = dict(np.load(out / "data.npz"))
    trace = episode_trace(scene, data, cfg.safe.threshold_deg)
    assert trace.outlines is not None and trace.outlines[0] is None  # the bottle: a circle
    assert all(o is not None for o in trace.outlines[1:])
    yaws = _yaws(trace)
    assert yaws.shape == data["poses"].shape[:2]
    np.testing.assert_allclose(yaws[0, 2], 0.2, atol=1e-6)  # tall_box's yaw in mixed_row
    # the recording has the bottle as a cylinder and the boxes and the L's two parts as boxes
    labels = None
    for chunk in RrdReader(str(out / "episode.rrd")).store().stream():
        if chunk.entity_path == "/world/shapes":
            table = chunk.to_record_batch()
            col = [c for c in table.schema.names if c.endswith("Boxes3D:labels")]
            if col:
                labels = table.column(col[0]).to_pylist()[0]
                break
    assert labels == ["1", "2", "3", "3"]


def test_displacement_bound_plans_with_the_same_planner_end_to_end(tmp_path, capsys):
    out, metrics = _run(tmp_path, "moved", "--set", "displacement_bound=0.005",
                        "--set", 'gp.outcome="tip+displacement"', "--set", "figures=false")
    assert metrics["displacement_bound_mm"] == 5.0
    assert {"max_displacement_mm", "displacement_violations", "success_displacement"} <= set(
        metrics)
    data = np.load(out / "data.npz")
    moved, poses = data["moved_true"], data["poses"]
    assert moved.shape == poses.shape[:2]
    # without perception the recorded poses are the true ones: moved_true is their step
    np.testing.assert_allclose(moved[1:], np.hypot(*np.moveaxis(
        poses[1:, :, :2] - poses[:-1, :, :2], -1, 0)), atol=1e-12)
    assert metrics["max_displacement_mm"] == pytest.approx(1e3 * moved.max(), abs=1e-3)
    assert metrics["displacement_violations"] == int(np.sum(moved.max(axis=1) > 0.005))
    assert metrics["observations"] == metrics["steps"] > 0


def test_a_tip_limited_run_records_nothing_new(tmp_path, capsys):
    out, metrics = _run(tmp_path, "tip", "--set", "figures=false")
    assert "moved_true" not in np.load(out / "data.npz").files
    assert not any("displacement" in k for k in metrics)


@pytest.mark.parametrize(("extra", "fragment"), [
    (["--model", "fs"], "displacement_bound = 0.005 needs a model of each object's outcome"),
    ([], 'needs gp.outcome = "tip+displacement"'),
])
def test_displacement_bound_refuses_what_cannot_keep_it_in_one_line(tmp_path, capsys, extra,
                                                                    fragment):
    code = main(["experiment", "plan", "--set", "displacement_bound=0.005",
                 *(["--set", 'gp.outcome="tip+displacement"'] if extra else []), *extra,
                 "--out", str(tmp_path / "x"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert fragment in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_a_sweep_keeps_the_bound_and_reports_its_columns(tmp_path, capsys):
    """safe/oc plans on the bound, straight is only judged by it; results.csv has the
    displacement columns."""
    out = tmp_path / "sweep"
    code = main(["experiment", "plan-sweep", "--seeds", "0", "--scene-file", "mixed_row",
                 "--set", 'pairs=["safe/oc", "straight"]', "--set", "displacement_bound=0.005",
                 "--set", 'gp.outcome="tip+displacement"', "--set", "safe.max_steps=30",
                 "--jobs", "1", "--out", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    import csv

    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [r["pair"] for r in rows] == ["safe/oc", "straight"]
    for row in rows:
        assert {"max_displacement_mm", "displacement_violations",
                "success_displacement"} <= set(row)
        assert row["max_displacement_mm"] != ""


def test_a_sweep_refuses_pairs_that_cannot_keep_the_bound_in_one_line(tmp_path, capsys):
    code = main(["experiment", "plan-sweep", "--seeds", "0", "--set",
                 "displacement_bound=0.005", "--set", 'gp.outcome="tip+displacement"',
                 "--out", str(tmp_path / "sweep"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "pairs has 'safe/fs', but episode.displacement_bound needs a model" in err


def test_the_planning_models_know_each_object_s_shape(tmp_path) -> None:
    """A box in a planning scene is a box to its object-centric model (its rest frame tips
    about its own edge), a bottle is the bottle's own path (shape None); the full-state
    models are built as before."""
    from ocgp.experiments.plan.config import PlanConfig
    from ocgp.experiments.plan.models import build_model
    from ocgp.experiments.scene.catalog import episode_scene
    from ocgp.geometry import Box, Compound, pose_from_xy_yaw
    from ocgp.io.config import load_config
    from ocgp.models.full_state import GatedFullStateModel

    cfg = load_config(PlanConfig, None, ["scene_file=mixed_row"])
    scene = episode_scene(cfg)[0]
    shapes = [spec.shape for spec in scene.specs]
    assert shapes[0] is None and isinstance(shapes[1], Box) and isinstance(shapes[3], Compound)
    poses = np.array([pose_from_xy_yaw(spec.x, spec.y, yaw=spec.yaw) for spec in scene.specs])
    radii = np.array([spec.radius for spec in scene.specs])
    rng = np.random.default_rng(0)
    model = build_model(cfg, radii, 0.12, scene.start_xy, poses, rng, shapes=shapes)
    assert [m.shape for m in model.models] == shapes
    gated = build_model(load_config(PlanConfig, None, ["scene_file=mixed_row", "model=fs_gated"]),
                        radii, 0.12, scene.start_xy, poses, rng, shapes=shapes)
    assert isinstance(gated, GatedFullStateModel)
