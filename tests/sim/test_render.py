"""Offscreen frames of the tabletop, and the soft failure without OpenGL."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ocgp.errors import RenderUnavailableError
from ocgp.sim import ObjectSpec, TabletopPushEnv


def _frame_or_skip(env: TabletopPushEnv, camera: str) -> np.ndarray:
    try:
        return env.render_camera(camera)
    except RenderUnavailableError as exc:
        pytest.skip(f"no OpenGL here: {exc}")


def test_top_and_oblique_frames_show_the_scene() -> None:
    specs = [ObjectSpec.tipping(x=-0.1), ObjectSpec.pushing(x=0.1)]
    env = TabletopPushEnv(objects=specs, seed=0, render_mode="rgb_array", render_size=(120, 160))
    env.reset()
    try:
        top = _frame_or_skip(env, "top")
        oblique = env.render()
        assert top.shape == (120, 160, 3) and top.dtype == np.uint8
        assert oblique is not None and oblique.shape == (120, 160, 3)
        assert top.std() > 5 and oblique.std() > 5  # not a blank image
        # Upright bottles are drawn green (the top-view figures' tip-angle colour at 0).
        rgb = top.astype(int)
        green = (rgb[..., 1] > rgb[..., 0] + 40) & (rgb[..., 1] > rgb[..., 2] + 40)
        assert green.sum() > 10
    finally:
        env.close()
        env.close()  # closing twice is allowed


def test_bottles_turn_red_at_the_given_angle() -> None:
    """``red_at`` is the top views' scale (red at the planner's threshold): a bottle pushed to
    a few degrees is red with ``red_at`` at that angle, not with the fall angle's scale."""
    env = TabletopPushEnv(objects=[ObjectSpec.tipping(x=0.0)], seed=0,
                          render_size=(120, 160))
    env.reset(seed=0, options={"ee_xy": (-0.1, 0.0)})
    for _ in range(7):
        env.step([0.01, 0.0])
    tip = float(env.physics.tip_angles()[0])
    assert tip > 0.02
    try:
        try:
            red = env.render_camera("top", red_at=tip)
        except RenderUnavailableError as exc:
            pytest.skip(f"no OpenGL here: {exc}")
        default = env.render_camera("top").astype(int)
        rgb = red.astype(int)
        reddish = (rgb[..., 0] > rgb[..., 1] + 60) & (rgb[..., 0] > rgb[..., 2] + 60)
        assert reddish.sum() > 10
        assert ((default[..., 0] > default[..., 1] + 60)
                & (default[..., 0] > default[..., 2] + 60)).sum() < reddish.sum()
        with pytest.raises(Exception, match="red_at"):
            env.render_camera("top", red_at=-1.0)
    finally:
        env.close()


def _run_cli(tmp_path: Path, gl: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, MUJOCO_GL=gl)
    out = tmp_path / f"frame_{gl}.png"
    return subprocess.run(
        [sys.executable, "-m", "ocgp.sim.render", "--out", str(out), "--height", "96",
         "--width", "128"],
        env=env, capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip


def test_cli_writes_a_png(tmp_path: Path) -> None:
    result = _run_cli(tmp_path, os.environ.get("MUJOCO_GL", "egl"))
    assert result.returncode == 0, result.stderr
    if "rendering unavailable" in result.stderr:
        pytest.skip(result.stderr.strip())
    import imageio.v3 as iio

    frame = iio.imread(tmp_path / f"frame_{os.environ.get('MUJOCO_GL', 'egl')}.png")
    assert frame.shape[:2] == (96, 256)


def test_without_gl_the_cli_says_so_and_the_physics_still_runs(tmp_path: Path) -> None:
    result = _run_cli(tmp_path, "no-such-backend")
    assert result.returncode == 0
    assert "rendering unavailable" in result.stderr
    assert not (tmp_path / "frame_no-such-backend.png").exists()


def test_object_pixels_put_each_bottle_where_the_frame_draws_it() -> None:
    """The top camera looks straight down at the workspace centre: a bottle there projects to
    the image centre, one at +x to the right of it, one at +y above it (rows grow down)."""
    specs = [ObjectSpec.tipping(x=0.0, y=0.0), ObjectSpec.tipping(x=0.15, y=0.0),
             ObjectSpec.tipping(x=0.0, y=0.12)]
    env = TabletopPushEnv(objects=specs, seed=0, render_size=(120, 160),
                          workspace=(-0.3, 0.3, -0.2, 0.2))
    env.reset(seed=0)
    px = env.object_pixels("top")
    assert px.shape == (3, 2)
    np.testing.assert_allclose(px[0], [80.0, 60.0], atol=1.0)
    assert px[1, 0] > px[0, 0] + 10 and abs(px[1, 1] - px[0, 1]) < 1.0
    assert px[2, 1] < px[0, 1] - 10 and abs(px[2, 0] - px[0, 0]) < 1.0
    with pytest.raises(Exception, match="camera"):
        env.object_pixels("nowhere")
