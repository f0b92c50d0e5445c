"""SafePlanner with a model that keeps its grid answers (predict_grid), and the one BLAS thread
of a decision."""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_info

from ocgp.geometry import pose_from_xy_yaw
from ocgp.models import MultiObjectModel
from ocgp.planning import HalfPlaneGoal, SafePlanner, SafePlannerConfig, Workspace
from ocgp.planning.blas import one_blas_thread
from ocgp.planning.stubs import FieldModel, bottle_row_field

WS = Workspace(-0.25, 0.25, 0.0, 0.6)
GOAL = HalfPlaneGoal.y_at_least(0.5)
CFG = SafePlannerConfig(threshold_deg=10.0)
EE_Z = 0.12
OBJECTS = pose_from_xy_yaw(np.array([-0.2, -0.1, 0.0, 0.1, 0.2]), np.full(5, 0.3), 0.0)


class GridField(FieldModel):
    """A stub field that also answers predict_grid, recording the poses and BLAS threads."""

    def __init__(self, inner: FieldModel) -> None:
        super().__init__(inner.mean_fn, inner.std_fn, inner.noise_variance)
        self.grid_calls: list[np.ndarray] = []
        self.threads: list[int] = []

    def predict(self, robot_poses, object_poses):
        self.threads.append(max(i["num_threads"] for i in threadpool_info()
                                if i["user_api"] == "blas"))
        return super().predict(robot_poses, object_poses)

    def predict_grid(self, robot_poses, object_poses):
        self.grid_calls.append(np.asarray(robot_poses).copy())
        return self.predict(robot_poses, object_poses)


def _run(model, steps: int = 6):
    planner = SafePlanner(model, WS, GOAL, CFG, ee_height=EE_Z)
    ee = np.array([0.0, 0.06])
    out = []
    for _ in range(steps):
        d = planner.decide(ee, OBJECTS, np.zeros(5))
        out.append((d.mode, d.target_xy.copy(), d.n_queried))
        ee = d.target_xy
    return planner, out


def test_the_grid_goes_through_predict_grid_and_decisions_stay_the_same():
    field = bottle_row_field(peak=0.5, known_center=(0.0, 0.08), known_radius=0.08)
    _, plain = _run(field)
    cached = GridField(field)
    planner, with_grid = _run(cached)
    assert len(cached.grid_calls) == 6  # once per decision, the same poses each time
    for poses in cached.grid_calls:
        np.testing.assert_array_equal(poses[:, :2], planner.grid.points)
        np.testing.assert_array_equal(poses[:, 2], EE_Z)
    for (m0, t0, n0), (m1, t1, n1) in zip(plain, with_grid, strict=True):
        assert m0 == m1 and n0 == n1
        np.testing.assert_array_equal(t0, t1)
    assert set(cached.threads) == {1}  # every prediction ran on one BLAS thread


def test_decisions_on_the_object_centric_model_match_its_plain_predict():
    """The real model: predict_grid (cached per object) gives the decisions predict gives."""

    def build():
        multi = MultiObjectModel.build(5, 0.04, interaction_radius=0.1, beta=CFG.beta)
        multi.initialise_boundary(EE_Z, spacing=0.02)
        rng = np.random.default_rng(0)
        start = rng.uniform([-0.04, 0.02], [0.04, 0.1], size=(20, 2))
        multi.initialise(pose_from_xy_yaw(start[:, 0], start[:, 1], EE_Z), OBJECTS)
        return multi

    class PlainOnly:
        def __init__(self, model):
            self.model = model
            self.noise_variance = model.noise_variance

        def predict(self, robot_poses, object_poses):
            return self.model.predict(robot_poses, object_poses)

    for model in (build(), PlainOnly(build())):
        planner = SafePlanner(model, WS, GOAL, CFG, ee_height=EE_Z)
        ee = np.array([0.0, 0.06])
        trace = []
        for _ in range(5):
            d = planner.decide(ee, OBJECTS, np.zeros(5))
            trace.append(d.target_xy.copy())
            ee = d.target_xy
            inner = model if isinstance(model, MultiObjectModel) else model.model
            inner.observe(pose_from_xy_yaw(ee[0], ee[1], EE_Z), OBJECTS, np.zeros(5))
        if isinstance(model, MultiObjectModel):
            cached_trace = trace
            maps = planner.evaluate_grid(OBJECTS)
        else:
            np.testing.assert_allclose(np.array(trace), np.array(cached_trace), rtol=0,
                                       atol=1e-12)
            np.testing.assert_allclose(planner.evaluate_grid(OBJECTS).upper, maps.upper,
                                       rtol=0, atol=1e-9)


def test_one_blas_thread_restores_the_limits():
    before = [i["num_threads"] for i in threadpool_info()]
    with one_blas_thread():
        assert all(i["num_threads"] == 1 for i in threadpool_info() if i["user_api"] == "blas")
    assert [i["num_threads"] for i in threadpool_info()] == before
