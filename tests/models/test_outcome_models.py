"""Models of several outputs (``gp.outcome``): one multi-output GP equals ``k`` single-output
models with each output's kernel and noise scale; tip-only models and files stay as they
were; model files carry ``k``, the outcome and the shape."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Box, Compound, pose_from_xy_yaw
from ocgp.geometry.outcomes import TIP_DISPLACEMENT, displacement
from ocgp.gp import OnlineGP
from ocgp.gp.kernels import RBF
from ocgp.models import (
    DEFAULT_GP,
    FORMAT_VERSION,
    FullStateModel,
    GatedFullStateModel,
    MultiObjectModel,
    ObjectCentricModel,
    model_from_arrays,
)
from ocgp.models.format import OUTCOME_FORMAT_VERSION
from ocgp.models.outcome_map import outcome_names

SCALES = DEFAULT_GP.output_scale(TIP_DISPLACEMENT.output_names)


def single_gp(scale: float, dim: int) -> OnlineGP:
    """The single-output GP output ``j`` of the default multi-output GP equals: kernel and
    noise scaled by ``c_j``."""
    var, noise = DEFAULT_GP.signal_std**2, DEFAULT_GP.noise_std**2
    return OnlineGP(RBF(lengthscale=DEFAULT_GP.lengthscale, variance=scale * var),
                    noise_variance=scale * noise, input_dim=dim)


def scene(rng: np.random.Generator, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``m`` robot poses near an object at a random pose, and random targets ``(m, 4)``."""
    obj = pose_from_xy_yaw(0.1, -0.05, 0.0, float(rng.uniform(-np.pi, np.pi)))
    robots = pose_from_xy_yaw(0.1 + rng.uniform(-0.08, 0.08, m),
                              -0.05 + rng.uniform(-0.08, 0.08, m), 0.12)
    y = rng.normal(size=(m, 4)) * np.sqrt(SCALES) * 0.1
    return obj, robots, y


@pytest.mark.parametrize("shape", [None, Box((0.04, 0.03, 0.08))])
def test_object_centric_outputs_equal_single_output_models(shape):
    rng = np.random.default_rng(0)
    obj, robots, y = scene(rng, 25)
    multi = ObjectCentricModel(outcome="tip+displacement", shape=shape, interaction_radius=0.1)
    singles = [ObjectCentricModel(single_gp(c, 2), shape=shape, interaction_radius=0.1)
               for c in SCALES]
    multi.initialise_boundary(0.12)
    for single in singles:
        single.initialise_boundary(0.12)
    for j in range(25):
        multi.observe(robots[j], obj, y[j])
        for i, single in enumerate(singles):
            single.observe(robots[j], obj, y[j, i])
    queries = pose_from_xy_yaw(rng.uniform(-0.1, 0.3, 40), rng.uniform(-0.2, 0.1, 40), 0.12)
    mean, var = multi.predict_outcome(queries, obj)
    assert mean.shape == var.shape == (40, 4)
    for i, single in enumerate(singles):
        m1, v1 = single.predict(queries, obj)
        np.testing.assert_allclose(mean[:, i], m1, rtol=0, atol=1e-10)
        np.testing.assert_allclose(var[:, i], v1, rtol=0, atol=1e-10)
    tip_mean, tip_var = multi.predict(queries, obj)  # the planners' answer: the tip output
    np.testing.assert_array_equal(tip_mean, mean[:, 0])
    np.testing.assert_array_equal(tip_var, var[:, 0])


@pytest.mark.parametrize("gated", [False, True])
def test_full_state_outputs_equal_single_output_models(gated):
    rng = np.random.default_rng(1)
    n = 2
    names = outcome_names("tip+displacement", n)
    assert names == ("tip", "dx[0]", "dy[0]", "dyaw[0]", "dx[1]", "dy[1]", "dyaw[1]")
    scales = DEFAULT_GP.output_scale(names)
    extra = {"interaction_radius": 0.1} if gated else {}
    cls = GatedFullStateModel if gated else FullStateModel
    multi = cls(n, outcome="tip+displacement", **extra)
    singles = [cls(n, single_gp(c, 2 + 2 * n), **extra) for c in scales]
    before = np.stack([pose_from_xy_yaw(0.0, 0.0, 0.0, 0.3), pose_from_xy_yaw(0.0, 0.13)])
    for _ in range(20):
        robot = pose_from_xy_yaw(*rng.uniform(-0.1, 0.1, 2), 0.12)
        after = before.copy()
        after[:, :2] += rng.normal(scale=0.005, size=(n, 2))
        tips = np.abs(rng.normal(scale=0.1, size=n))
        multi.observe_step(robot, before, after, tips)
        moved = displacement(before, after)
        target = np.concatenate([[tips.max()], moved.reshape(-1)])
        for i, single in enumerate(singles):
            single._observe_value(robot, before, float(target[i]), None)
        before = after
    queries = pose_from_xy_yaw(rng.uniform(-0.12, 0.12, 30), rng.uniform(-0.1, 0.2, 30), 0.12)
    mean, var = multi.predict_outcome(queries, before)
    assert mean.shape == (30, len(names))
    for i, single in enumerate(singles):
        m1, v1 = single.predict(queries, before)
        np.testing.assert_allclose(mean[:, i], m1, rtol=0, atol=1e-10)
        np.testing.assert_allclose(var[:, i], v1, rtol=0, atol=1e-10)


def test_observe_step_learns_the_displacement_in_the_frame_before_the_step():
    model = ObjectCentricModel(outcome="displacement")
    before = pose_from_xy_yaw(0.2, 0.1, 0.0, math.radians(30))
    after = pose_from_xy_yaw(0.2 + 0.01 * math.cos(math.radians(30)),
                             0.1 + 0.01 * math.sin(math.radians(30)), 0.0, math.radians(33))
    model.observe_step(pose_from_xy_yaw(0.15, 0.1, 0.12), before, after)
    np.testing.assert_allclose(model.gp.y[0], [0.01, 0.0, math.radians(3)], atol=1e-12)
    with pytest.raises(InvalidInputError, match="no tip output; use predict_outcome"):
        model.predict(pose_from_xy_yaw(0.0, 0.0, 0.12), before)


def test_tip_models_and_their_files_stay_as_they_were():
    for model in (ObjectCentricModel(), FullStateModel(2), MultiObjectModel.build(2)):
        arrays = model.to_arrays()
        assert not any(k.endswith(("outcome", "symmetry", "shape")) for k in arrays)
        assert all(int(v) == FORMAT_VERSION for k, v in arrays.items()
                   if k.endswith("format_version"))
    assert FORMAT_VERSION == 1


def test_bad_targets_and_a_wrong_gp_are_one_line():
    model = ObjectCentricModel(outcome="tip+displacement")
    robot, obj = pose_from_xy_yaw(0.0, 0.0, 0.12), pose_from_xy_yaw(0.01, 0.0)
    with pytest.raises(InvalidInputError, match="must be 1 x 4 finite target"):
        model.observe(robot, obj, [0.1, 0.0])
    with pytest.raises(InvalidInputError, match="n_outputs=1 but outcome 'displacement' has 3"):
        ObjectCentricModel(DEFAULT_GP.make_gp(2), outcome="displacement")
    with pytest.raises(InvalidInputError, match="outcome is 'slide'; expected one of"):
        ObjectCentricModel(outcome="slide")
    with pytest.raises(InvalidInputError, match="before and after the step with observe_step"):
        FullStateModel(1, outcome="displacement").observe(robot, obj[None], [0.0])


@pytest.mark.parametrize("shape", [Box((0.03, 0.03, 0.08)),
                                   Compound.l_shape(0.1, 0.08, 0.04, 0.16)])
def test_files_carry_k_the_outcome_and_the_shape(shape):
    rng = np.random.default_rng(2)
    obj, robots, y = scene(rng, 12)
    model = MultiObjectModel.build(1, shape.circumradius, outcome="tip+displacement",
                                   shapes=[shape], symmetry=True, interaction_radius=0.1)
    for j in range(12):
        model.observe(robots[j], obj[None], y[j][None])
    fs = FullStateModel(1, outcome="displacement")
    fs.observe_step(robots[0], obj[None], obj[None])
    for original in (model, fs):
        arrays = original.to_arrays()
        assert int(arrays["format_version"] if "format_version" in arrays else 0) in (
            FORMAT_VERSION, OUTCOME_FORMAT_VERSION)
        loaded = model_from_arrays(arrays)
        queries = pose_from_xy_yaw(rng.uniform(0.0, 0.2, 9), rng.uniform(-0.1, 0.0, 9), 0.12)
        if isinstance(original, MultiObjectModel):
            assert int(arrays["obj0/format_version"]) == OUTCOME_FORMAT_VERSION
            assert loaded.models[0].shape == shape and loaded.models[0].outputs.symmetry
            a, b = original.predict_outcome_each(queries, obj[None]), \
                loaded.predict_outcome_each(queries, obj[None])
        else:
            assert int(arrays["format_version"]) == OUTCOME_FORMAT_VERSION
            a, b = original.predict_outcome(queries, obj[None]), \
                loaded.predict_outcome(queries, obj[None])
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
