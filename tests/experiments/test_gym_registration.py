"""``gymnasium.make("ocgp/TabletopPush-v0", ...)`` for each scene family: registration,
make, gymnasium's own checker and its synchronous vector environment, without a warning."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ocgp.experiments.gym_registration as reg
from ocgp.errors import InvalidInputError, RenderUnavailableError
from ocgp.experiments.scene.catalog import make_scene


@pytest.fixture
def no_warnings():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield caught
    assert [str(w.message) for w in caught] == []


def test_the_id_is_registered_once() -> None:
    assert reg.ENV_ID == "ocgp/TabletopPush-v0" and reg.ENV_ID in gymnasium.registry
    spec = gymnasium.spec(reg.ENV_ID)
    reg.register_envs()  # a second call changes nothing
    assert gymnasium.spec(reg.ENV_ID) is spec
    assert spec.entry_point == "ocgp.experiments.gym_registration:tabletop_push"
    assert spec.max_episode_steps == reg.MAX_EPISODE_STEPS


@pytest.mark.parametrize("scene", ["paper", "random", "crowded", "clutter"])
def test_make_builds_the_scene_family_and_passes_check_env(scene, no_warnings) -> None:
    env = gymnasium.make(reg.ENV_ID, scene=scene, seed=2, robot="floating")
    drawn = make_scene(scene, 2)
    obs, info = env.reset(seed=2)
    assert obs["object_poses"].shape == (len(drawn.specs), 7)
    np.testing.assert_allclose(obs["ee_pose"][:2], drawn.start_xy, atol=2e-3)
    assert env.unwrapped.workspace.as_tuple() == pytest.approx(drawn.workspace)
    obs, reward, terminated, truncated, info = env.step(np.array([0.01, 0.0]))
    assert obs["ee_pose"][0] > drawn.start_xy[0] and not truncated
    check_env(env.unwrapped)
    env.close()


def test_render_mode_is_honoured(no_warnings) -> None:
    env = gymnasium.make(reg.ENV_ID, scene="paper", seed=0, render_mode="rgb_array",
                         render_size=(120, 160))
    env.reset(seed=0)
    try:
        frame = env.render()
    except RenderUnavailableError as exc:
        pytest.skip(f"no OpenGL here: {exc}")
    assert isinstance(frame, np.ndarray) and frame.shape == (120, 160, 3)
    assert frame.dtype == np.uint8 and frame.std() > 0
    env.close()
    plain = gymnasium.make(reg.ENV_ID)
    plain.reset(seed=0)
    with warnings.catch_warnings(record=True):  # gymnasium warns: render_mode is None
        assert plain.render() is None


def test_make_vec_sync_resets_and_steps(no_warnings) -> None:
    envs = gymnasium.make_vec(reg.ENV_ID, num_envs=2, vectorization_mode="sync",
                              scene="paper", seed=1)
    obs, info = envs.reset(seed=[1, 2])
    assert obs["object_poses"].shape == (2, 5, 7)
    obs, reward, terminated, truncated, info = envs.step(np.full((2, 2), 0.01))
    assert reward.shape == (2,) and not terminated.any() and not truncated.any()
    assert np.all(obs["ee_pose"][:, 0] > -0.25)
    envs.close()


def test_the_module_id_form_imports_the_registration() -> None:
    env = gymnasium.make("ocgp.experiments.gym_registration:ocgp/TabletopPush-v0")
    assert env.unwrapped.n_objects == 5
    env.close()


def test_bad_arguments_are_one_line_errors() -> None:
    with pytest.raises(InvalidInputError, match="scene='kitchen' is not a scene"):
        reg.make_tabletop_push(scene="kitchen")
    with pytest.raises(InvalidInputError, match="seed=-1"):
        reg.make_tabletop_push(scene="paper", seed=-1)
    with pytest.raises(InvalidInputError, match="robot must be one of"):
        reg.make_tabletop_push(robot="hexapod")


@pytest.mark.parametrize("robot", reg.ROBOTS)
def test_each_robot_is_made_and_checked(robot, no_warnings) -> None:
    env = gymnasium.make(reg.ENV_ID, scene="paper", seed=0, robot=robot)
    assert env.unwrapped.robot == robot
    env.reset(seed=0)
    env.step(np.array([0.01, 0.0]))
    check_env(env.unwrapped)
    env.close()


def test_the_registered_env_has_the_scene_family_goal() -> None:
    env = gymnasium.make(reg.ENV_ID, scene="crowded", seed=3)
    assert env.unwrapped.scene.goal_x == pytest.approx(make_scene("crowded", 3).goal_x)
    env.close()


def test_a_scene_config_is_used_as_given() -> None:
    from ocgp.sim import ObjectSpec, SceneConfig

    env = reg.make_tabletop_push(scene=SceneConfig(objects=(ObjectSpec.tipping(),)), seed=5)
    assert env.n_objects == 1
    env.close()


def _python_runs(code: str) -> None:
    """``code`` runs in a fresh interpreter (import order matters only in a new process)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize(("first", "other"), [
    ("ocgp", "gymnasium"), ("gymnasium", "ocgp"), ("ocgp", "ocgp.sim"),
    ("ocgp", "importlib.util; importlib.util.find_spec('gymnasium')"),
    ("ocgp.sim", "gymnasium")])
def test_make_works_after_importing_ocgp_in_either_order(first: str, other: str) -> None:
    """gymnasium 1.x loads no plugins: ``import gymnasium, ocgp`` registers the id at once,
    ``import ocgp, gymnasium`` when gymnasium's import completes (``import ocgp`` alone still
    loads no numpy), also after a look-up of gymnasium's spec or ``import ocgp.sim``."""
    _python_runs(f"import sys\nimport {first}\n"
                 "assert 'numpy' not in sys.modules or 'gymnasium' in sys.modules\n"
                 f"import {other}\n"
                 "import gymnasium\n"
                 "env = gymnasium.make('ocgp/TabletopPush-v0', scene='paper', seed=0)\n"
                 "assert env.reset(seed=0)[0]['tip_angles'].shape == (5,)\n")


def test_the_explicit_idioms_still_register() -> None:
    _python_runs("import sys, ocgp\n"
                 "assert 'numpy' not in sys.modules\n"
                 "ocgp.register_envs()\n"
                 "import gymnasium\n"
                 "gymnasium.register_envs(ocgp)\n"
                 "assert 'ocgp/TabletopPush-v0' in gymnasium.registry\n")
