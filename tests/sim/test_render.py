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
