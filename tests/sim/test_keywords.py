"""The env's keyword form: each keyword replaces one field of the scene, task or motion."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.sim import MotionConfig, ObjectSpec, SceneConfig, TabletopPushEnv, TaskConfig
from ocgp.sim.keywords import Overrides, resolve


def test_every_field_but_objects_has_a_keyword_and_nothing_else_does() -> None:
    declared = {
        f.name for cls in (SceneConfig, TaskConfig, MotionConfig) for f in dataclasses.fields(cls)
    }
    assert set(Overrides.__annotations__) == declared - {"objects"}


def test_keywords_replace_fields_of_the_given_descriptions() -> None:
    scene = SceneConfig(objects=[ObjectSpec.pushing()], ee_height=0.1)
    out_scene, out_task, out_motion = resolve(
        scene, TaskConfig(max_step=0.01), None, None, None,
        {"workspace": (-0.3, 0.3, -0.2, 0.2), "fall_angle": 0.4, "ee_speed": 0.04},
    )  # fmt: skip
    assert out_scene.objects == scene.objects and out_scene.ee_height == 0.1
    assert out_scene.workspace.as_tuple() == (-0.3, 0.3, -0.2, 0.2)
    assert (out_task.max_step, out_task.fall_angle) == (0.01, 0.4)
    assert out_motion == MotionConfig(ee_speed=0.04)
    same = resolve(scene, None, None, None, None, {})
    assert same[0] is scene and same[1] == TaskConfig() and same[2] == MotionConfig()


def test_unknown_keywords_and_wrong_descriptions_are_named() -> None:
    with pytest.raises(InvalidInputError, match="unexpected keyword 'ee_mas'; expected"):
        TabletopPushEnv(ee_mas=0.3)  # type: ignore[call-arg]
    with pytest.raises(InvalidInputError, match="scene must be a SceneConfig or None"):
        TabletopPushEnv([ObjectSpec.tipping()])  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="TaskConfig.max_step must be > 0; got -1.0"):
        TabletopPushEnv(max_step=-1.0)
    with pytest.raises(InvalidInputError, match="MotionConfig.max_substeps must be >= 1; got 0"):
        TabletopPushEnv(max_substeps=0)


def test_preferred_form_and_keyword_form_give_the_same_run() -> None:
    specs = [ObjectSpec.tipping(x=0.0, y=0.0), ObjectSpec.pushing(x=0.0, y=0.1)]
    by_keyword = TabletopPushEnv(
        objects=specs, seed=3, workspace=(-0.3, 0.3, -0.2, 0.2), ee_start=(-0.12, 0.03),
        fall_angle=math.radians(25.0), obs_noise_std=0.02, max_step=0.015,
    )  # fmt: skip
    by_description = TabletopPushEnv(
        SceneConfig(objects=specs, workspace=(-0.3, 0.3, -0.2, 0.2), ee_start=(-0.12, 0.03)),
        seed=3,
        task=TaskConfig(fall_angle=math.radians(25.0), obs_noise_std=0.02, max_step=0.015),
    )
    assert by_keyword.scene == by_description.scene
    runs = []
    for env in (by_keyword, by_description):
        obs, _ = env.reset()
        trace = [obs["tip_angles"]]
        for _ in range(12):
            obs, *_ = env.step([0.02, 0.0])
            trace += [obs["ee_pose"], obs["object_poses"], obs["tip_angles"]]
        runs.append(trace)
    for a, b in zip(*runs, strict=True):
        assert np.array_equal(a, b)
