"""The guard of an episode's library priors: a bottle unlike every bottle of its kind in the
library (here: the library's bottles never tipped where this one does) loses its prior at the
first observation that contradicts it by more than ``prior.guard_z`` predictive stds, and its
model is then the fresh one on its own data. Without the guard the library keeps the model
surer than a fresh one right where the bottle showed it is unlike its kind (docs/priors.md,
"An object unlike the library"). A bottle only a little unlike its kind at every step passes
the single-observation test and keeps a bound below what it shows; the cumulative test
(``prior.guard_cusum``) drops it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.plan.library import EpisodeLibrary
from ocgp.geometry import pose_from_xy_yaw
from ocgp.io.config import load_config
from ocgp.io.library import ModelLibrary
from ocgp.models import MultiObjectModel
from ocgp.models.object_centric import ObjectCentricModel
from ocgp.sim import ObjectSpec

KEY = "cylinder-r40-h200"


def _sliders(path: Path, count: int = 30) -> None:
    """A library of ``count`` bottles that never tipped in front of themselves (x < 0 in
    their frames, the contact region included): sliding bottles, all of one kind."""
    rng = np.random.default_rng(0)
    store = ModelLibrary(path)
    theta = ObjectCentricModel().gp.theta
    for i in range(count):
        X = rng.uniform([-0.09, -0.04], [-0.03, 0.04], (150, 2))
        store.add(KEY, {"X": X, "y": math.radians(0.1) * rng.normal(size=150),
                        "extra": np.zeros(150), "theta": theta, "features": np.array("xy"),
                        "frame": np.array("rest")},
                  {"scene": "sliders", "seed": i, "object": 0, "points": 150})


def _episode(path: Path, guard_z: float = 4.0, cusum: float = 0.0) -> EpisodeLibrary:
    cfg: PlanConfig = load_config(PlanConfig, None, [
        "prior.library=true", "prior.mean=true", f"prior.guard_z={guard_z}",
        f"prior.guard_cusum={cusum}"])
    model = ObjectCentricModel(interaction_radius=0.1)
    model.initialise_boundary(0.12, 0.01)
    return EpisodeLibrary(cfg, path, [ObjectSpec.tipping()], MultiObjectModel([model]))


def _upper_deg(model: ObjectCentricModel, robot: np.ndarray, obj: np.ndarray) -> float:
    mean, var = model.predict(robot[None], obj)[:2]
    return math.degrees(float(mean[0]) + 2 * math.sqrt(float(var[0])))


def test_an_unlike_bottle_loses_its_prior_and_is_a_fresh_model(tmp_path: Path) -> None:
    _sliders(tmp_path / "lib")
    obj = pose_from_xy_yaw(0.0, 0.0)
    robot = pose_from_xy_yaw(-0.05, 0.0, 0.12)  # touching it (radius 4 cm, end effector 1.2)
    deeper = pose_from_xy_yaw(-0.042, 0.0, 0.12)  # the next push, 8 mm further in
    tipped = math.radians(10.0)  # this bottle tips: 10 deg where its kind never moved
    fresh = ObjectCentricModel(interaction_radius=0.1)
    fresh.initialise_boundary(0.12, 0.01)

    guarded = _episode(tmp_path / "lib")
    model = guarded.model.models[0]
    assert guarded.installed[0].count > 0
    assert _upper_deg(model, robot, obj) < 6.0 < _upper_deg(fresh, robot, obj)  # trusted
    guarded.guard(robot, obj[None], np.array([tipped]))
    assert guarded.dropped == [0] and guarded.metrics()["dropped"] == [0]
    for m in (model, fresh):
        m.observe(robot, obj, tipped)
    q = pose_from_xy_yaw(np.linspace(-0.09, -0.03, 7), np.zeros(7), 0.12)
    np.testing.assert_allclose(model.predict(q, obj)[0], fresh.predict(q, obj)[0], atol=1e-9)
    np.testing.assert_allclose(model.predict(q, obj)[1], fresh.predict(q, obj)[1], atol=1e-9)
    assert _upper_deg(model, deeper, obj) > 20.0  # it does not know what comes next

    # without the guard (a threshold it never reaches) the library keeps the model sure where
    # the bottle has just shown it is unlike its kind: its bound on the next push is less than
    # half the fresh model's
    unguarded = _episode(tmp_path / "lib", guard_z=100.0)
    kept = unguarded.model.models[0]
    unguarded.guard(robot, obj[None], np.array([tipped]))
    assert unguarded.dropped == []
    kept.observe(robot, obj, tipped)
    assert _upper_deg(kept, deeper, obj) < 0.5 * _upper_deg(fresh, deeper, obj)


def _push(lib: EpisodeLibrary) -> list[tuple[float, float, bool]]:
    """Push the object 2 mm a step from first contact while it tips 2 deg a step (1, 3, 5,
    ... deg): per step, the model's 2-sigma bound just before (deg), the angle and whether
    the prior was dropped by then."""
    obj = pose_from_xy_yaw(0.0, 0.0)
    model = lib.model.models[0]
    out = []
    for k in range(6):
        robot = pose_from_xy_yaw(-0.052 + 0.002 * k, 0.0, 0.12)
        angle = 1.0 + 2.0 * k
        bound = _upper_deg(model, robot, obj)
        lib.guard(robot, obj[None], np.array([math.radians(angle)]))
        model.observe(robot, obj, math.radians(angle))
        out.append((bound, angle, bool(lib.dropped)))
    return out


def test_a_bottle_a_little_unlike_its_kind_trips_the_cumulative_guard(tmp_path: Path) -> None:
    _sliders(tmp_path / "lib")
    single = _push(_episode(tmp_path / "lib"))
    assert not any(dropped for *_, dropped in single)  # never 4 sigma off at once
    assert all(bound < angle for bound, angle, _ in single[1:])  # but always surer than true
    cumulative = _push(_episode(tmp_path / "lib", cusum=3.0))
    first = next(k for k, (*_, dropped) in enumerate(cumulative) if dropped)
    assert first <= 2  # by the third step (5 deg)
    assert all(bound > angle for bound, angle, _ in cumulative[first + 1:])
