"""The World contract for the external worlds: what tests/world/test_world_contract.py asks
of ocgp's own worlds (one-line errors, reproducibility from the seed, the truth's shapes)."""

from __future__ import annotations

import numpy as np
import pytest

from external_checks import EXTERNAL_ONLY

pytest.importorskip("metaworld", reason=EXTERNAL_ONLY)

from ocgp.errors import InvalidInputError  # noqa: E402
from ocgp.world import Truth, World, WorldDescription  # noqa: E402
from ocgp.world.external import WORLD_NAMES, make_world  # noqa: E402
from ocgp.world.perception import PerceptionConfig  # noqa: E402

MOVES = [np.array([0.02, 0.0]), np.array([0.0, 0.02]), np.array([-0.02, 0.01])]


def _run(name: str, seed: int, perception: PerceptionConfig | None = None) -> np.ndarray:
    world = make_world(name, perception=perception, seed=seed)
    obs = world.reset(seed=seed)
    rows = [obs]
    for move in MOVES:
        obs = world.step(obs.ee_xy + move)
        rows.append(obs)
    world.close()
    return np.concatenate([np.concatenate([m.robot_pose, m.object_poses.ravel(),
                                           m.pose_cov.ravel(), m.tip_angles, [m.time]])
                           for m in rows])


@pytest.mark.parametrize("name", WORLD_NAMES)
def test_protocol_errors_and_truth(name: str) -> None:
    world = make_world(name)
    assert isinstance(world, World) and isinstance(world.description, WorldDescription)
    with pytest.raises(InvalidInputError, match="before reset"):
        world.step(np.zeros(2))
    obs = world.reset(seed=0)
    assert world.description.workspace.contains(obs.ee_xy)
    with pytest.raises(InvalidInputError, match="target_xy"):
        world.step(np.array([np.nan, 0.0]))
    with pytest.raises(InvalidInputError, match="action"):
        world.controls.raw_step([0.0, 0.0, 0.0])
    truth = world.evaluation.truth()
    assert isinstance(truth, Truth)
    assert truth.object_poses.shape == (1, 7) and truth.tip_peaks[0] >= truth.tip_angles[0]
    assert truth.fallen.dtype == np.bool_ and not truth.fallen[0]
    assert truth.extras["env_success"] is False and truth.extras["goal"].shape == (3,)
    world.close()


@pytest.mark.parametrize("name", ["metaworld-push", "fetch-push"])
def test_reproducible_from_the_seed(name: str) -> None:
    assert np.array_equal(_run(name, 7), _run(name, 7))
    noisy = PerceptionConfig(pose_noise_m=0.003, latency_steps=1)
    a, b = _run(name, 7, noisy), _run(name, 7, noisy)
    assert np.array_equal(a, b) and not np.array_equal(a, _run(name, 7))


def test_render_frame_shows_the_scene() -> None:
    from ocgp.errors import RenderUnavailableError
    from ocgp.world.external.render import render_frame

    world = make_world("fetch-tallbox")
    world.reset(seed=0)
    try:
        frame = render_frame(world, width=160, height=120)
    except RenderUnavailableError as exc:
        pytest.skip(str(exc))
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8 and frame.std() > 10
    with pytest.raises(InvalidInputError, match="camera must name"):
        render_frame(world, camera="nowhere")
    world.close()
