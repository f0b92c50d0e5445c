"""SceneConfig: one default per parameter, declarative checks, the layout check."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ocgp.errors import InvalidInputError
from ocgp.geometry import Workspace as GeometryWorkspace
from ocgp.sim import DEFAULT_WORKSPACE, ObjectSpec, SceneConfig, Workspace


def test_defaults_are_the_values_the_experiments_run_with() -> None:
    scene = SceneConfig()
    assert scene.objects == (ObjectSpec.tipping(),)
    assert scene.workspace == DEFAULT_WORKSPACE == Workspace(-0.35, 0.35, -0.25, 0.25)
    assert (scene.ee_height, scene.ee_radius, scene.ee_mass) == (0.12, 0.012, 0.2)
    assert (scene.ee_kp, scene.ee_force_limit, scene.ee_friction) == (3000.0, 20.0, 0.1)
    assert (scene.table_margin, scene.timestep) == (0.10, 0.005)
    np.testing.assert_array_equal(scene.start_xy, [-0.35, 0.0])
    assert scene.table.as_tuple() == pytest.approx((-0.45, 0.45, -0.35, 0.35))
    assert scene.ee_kv == pytest.approx(2.0 * np.sqrt(3000.0 * 0.2))


def test_workspace_is_the_geometry_type_and_tuples_are_coerced() -> None:
    assert Workspace is GeometryWorkspace
    scene = SceneConfig(workspace=(-0.3, 0.3, -0.2, 0.2), ee_start=np.array([0.1, -0.1]))
    assert isinstance(scene.workspace, GeometryWorkspace)
    assert scene.workspace.as_tuple() == (-0.3, 0.3, -0.2, 0.2)
    assert scene.ee_start == (0.1, -0.1)
    assert SceneConfig(objects=ObjectSpec.pushing()).objects == (ObjectSpec.pushing(),)
    assert SceneConfig(objects=[]).objects == ()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"ee_mass": -1.0}, "SceneConfig.ee_mass must be > 0; got -1.0"),
        ({"table_margin": -0.1}, "SceneConfig.table_margin must be >= 0; got -0.1"),
        ({"timestep": float("nan")}, "SceneConfig.timestep must be finite; got nan"),
        ({"ee_kp": "stiff"}, "SceneConfig.ee_kp must be a real number; got 'stiff'"),
        ({"colour": "red"}, "SceneConfig has no field 'colour'"),
        ({"workspace": (0.3, -0.3, -0.2, 0.2)}, "Workspace needs x_min < x_max"),
        ({"workspace": (0.0, 1.0, 2.0)}, "SceneConfig.workspace must be a Workspace or"),
        ({"ee_start": (0.1, 0.2, 0.3)}, "SceneConfig.ee_start must have shape (2,)"),
        ({"ee_start": (2.0, 0.0)}, "SceneConfig.ee_start=(2.0, 0.0) is outside the workspace"),
        ({"ee_height": 0.01}, "SceneConfig.ee_height must exceed ee_radius=0.012"),
        ({"objects": [1]}, "SceneConfig.objects[0] must be an instance of ObjectSpec; got 1"),
        ({"objects": 3}, "SceneConfig.objects must be a sequence of ObjectSpec; got 3"),
        ({"objects": [ObjectSpec.tipping(x=0.6)]}, "SceneConfig.objects[0] at (0.6, 0.0) is off"),
        (
            {"objects": [ObjectSpec.tipping(), ObjectSpec.pushing(x=0.05)]},
            "SceneConfig.objects[1] at (0.05, 0.0) overlaps objects[0]",
        ),
    ],
)
def test_errors_name_the_field_and_the_value(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidInputError) as err:
        SceneConfig(**kwargs)  # type: ignore[arg-type]
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_replace_validates_and_summary_is_plain_data() -> None:
    scene = SceneConfig(objects=[ObjectSpec.tipping(), ObjectSpec.pushing(x=0.1)])
    assert scene.replace(ee_height=0.1).ee_height == 0.1
    with pytest.raises(InvalidInputError, match="SceneConfig.ee_height must be > 0"):
        scene.replace(ee_height=-0.1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.ee_height = 0.2  # type: ignore[misc]
    summary = scene.summary()
    assert summary["objects"][1]["x"] == 0.1 and summary["workspace"] == (-0.35, 0.35, -0.25, 0.25)
    assert hash(scene) == hash(scene.replace())
