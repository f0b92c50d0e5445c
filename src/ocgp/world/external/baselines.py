"""Scripted baselines through the external worlds: the push task's reference.

* ``metaworld-push``: Meta-World's own expert, ``metaworld.policies.SawyerPushV3Policy``
  (it reads the 39-D observation and sends raw actions: it lowers the hand onto the puck,
  closes the gripper round it and carries it to the goal), run through
  :meth:`ExternalControls.raw_step <ocgp.world.external.world.ExternalControls.raw_step>`
  so that the same world counts its steps and judges it.
* ``fetch-push``, ``fetch-tallbox``: :class:`ScriptedPusher`, a pusher that uses the World
  interface alone (``step(target_xy)`` at the pushing height): it goes round the object to
  the point behind it on the line from the goal, then pushes along that line, and goes
  round again when the object has turned off it.

:func:`run_baseline` runs one episode and :func:`baseline_rates` a range of seeds; the
judge is the environment's own success signal, read at every world step from the truth's
``env_success``: an episode succeeds, and stops, at the first step within the environment's
step limit where the signal is set, as Meta-World's own evaluation counts it (it terminates
on success). FetchPush never terminates, and evaluations in the HER tradition read its
``is_success`` at the last step instead; this runner does not wait for that.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ocgp.errors import InvalidInputError
from ocgp.world.external.registry import make_world
from ocgp.world.external.world import ExternalWorld

__all__ = ["Episode", "ScriptedPusher", "baseline_rates", "run_baseline"]

Float = NDArray[np.float64]


@dataclass(frozen=True)
class Episode:
    """One scripted episode.

    Attributes:
        seed: the environment's seed.
        success: the environment's success signal was set within its step limit.
        env_steps: environment steps until the first success (or all of them).
        final_distance: the object's distance to the goal at the end (m, 3-D, as the
            environment measures it).
        max_tip_deg: the largest true tip angle of the episode (deg).
    """

    seed: int
    success: bool
    env_steps: int
    final_distance: float
    max_tip_deg: float


@dataclass
class ScriptedPusher:
    """Push the object to the goal with end-effector targets only (module docstring).

    Attributes:
        clearance: gap (m) kept between the pusher and the object while going round it.
        realign: lateral offset (m) of the object from the pushing line beyond which the
            pusher goes round again.
    """

    clearance: float = 0.03
    realign: float = 0.02

    def target(self, world: ExternalWorld, ee: Float, obj: Float, goal: Float) -> Float:
        """The next end-effector target ``(2,)`` from the hand, object and goal ``(2,)``."""
        d = goal - obj
        dist = float(np.linalg.norm(d))
        if dist < 1e-6:
            return ee
        d /= dist
        desc = world.description
        reach = float(desc.object_radii[0]) + desc.ee_radius
        behind = obj - d * (reach + 0.01)
        rel = ee - obj
        along = float(rel @ d)
        lateral = float(rel @ np.array([-d[1], d[0]]))
        if along < -0.5 * reach and abs(lateral) < self.realign:
            return obj + d * min(dist, desc.max_step)  # pushing: through the object's centre
        normal = np.array([-d[1], d[0]]) * (1.0 if lateral >= 0 else -1.0)
        out = reach + self.clearance
        if along <= -(reach + 0.005):
            return behind  # behind the object already: straight to the pushing point
        if abs(lateral) < out - 0.005:
            return obj + normal * out + d * max(along, 0.0)  # beside or ahead: out first
        return obj + normal * out - d * (reach + 0.01)  # round the side, to behind it


def _expert() -> object:
    from metaworld.policies import SawyerPushV3Policy

    return SawyerPushV3Policy()


def run_baseline(name: str, seed: int, **options: object) -> Episode:
    """One episode of the scripted baseline of world ``name`` on ``seed``."""
    expert = name == "metaworld-push"
    world = make_world(name, approach=not expert, **options)  # type: ignore[arg-type]
    try:
        obs = world.reset(seed=seed)
        limit = world.backend.step_limit
        success, steps, peak = False, world.env_steps, 0.0
        pusher = ScriptedPusher()
        policy = _expert() if expert else None
        while not world.truncated:
            if policy is not None:
                action = policy.get_action(world.controls.raw_observation())  # type: ignore[attr-defined]
                obs = world.controls.raw_step(np.clip(action, -1.0, 1.0))
            else:
                goal = world.task.goal[:2]
                obs = world.step(pusher.target(world, obs.ee_xy, obs.object_poses[0, :2],
                                               goal))
            truth = world.evaluation.truth()
            peak = max(peak, float(truth.tip_peaks[0]))
            if truth.extras["env_success"]:
                success, steps = True, world.env_steps
                break
            steps = world.env_steps
        truth = world.evaluation.truth()
        distance = float(np.linalg.norm(truth.object_poses[0, :3] - world.task.goal))
        return Episode(seed=seed, success=success, env_steps=min(steps, limit),
                       final_distance=distance, max_tip_deg=float(np.degrees(peak)))
    finally:
        world.close()


def baseline_rates(name: str, seeds: Sequence[int], **options: object) -> list[Episode]:
    """The baseline of world ``name`` on every seed of ``seeds``."""
    if not seeds:
        raise InvalidInputError("seeds must name at least one seed; got none")
    return [run_baseline(name, int(s), **options) for s in seeds]


def _write_frame(name: str, seed: int, folder: str) -> str:
    """``folder/name.png``: world ``name`` after its reset on ``seed``; the path."""
    from pathlib import Path

    import imageio.v3 as iio

    from ocgp.world.external.render import render_frame

    world = make_world(name)
    try:
        world.reset(seed=seed)
        path = Path(folder) / f"{name}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        iio.imwrite(path, render_frame(world))
    finally:
        world.close()
    return str(path)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m ocgp.world.external.baselines [WORLD ...] [--seeds A-B]``: each world's
    success rate, mean environment steps and final distance, one line a world."""
    import argparse

    from ocgp.world.external.registry import WORLD_NAMES

    parser = argparse.ArgumentParser(prog="python -m ocgp.world.external.baselines")
    parser.add_argument("worlds", nargs="*", metavar="WORLD",
                        help=f"any of {', '.join(WORLD_NAMES)} (default: all)")
    parser.add_argument("--seeds", default="0-9", help="first-last (contiguous)")
    parser.add_argument("--frames", metavar="DIR", default=None,
                        help="also write DIR/WORLD.png, each world after its reset on the "
                             "first seed (needs OpenGL: MUJOCO_GL=egl)")
    args = parser.parse_args(argv)
    try:
        first, last = (int(v) for v in args.seeds.split("-"))
    except ValueError:
        parser.error(f"--seeds must be FIRST-LAST; got {args.seeds!r}")
    for name in args.worlds:
        if name not in WORLD_NAMES:
            parser.error(f"WORLD must be one of {', '.join(WORLD_NAMES)}; got {name!r}")
    for name in args.worlds or WORLD_NAMES:
        if args.frames is not None:
            print(f"{name}: frame {_write_frame(name, first, args.frames)}")
        eps = baseline_rates(name, range(first, last + 1))
        wins = sum(e.success for e in eps)
        print(f"{name}: success {wins}/{len(eps)} on seeds {first}-{last}; env steps mean "
              f"{np.mean([e.env_steps for e in eps]):.1f}; final distance mean "
              f"{np.mean([e.final_distance for e in eps]):.3f} m; max tip mean "
              f"{np.mean([e.max_tip_deg for e in eps]):.1f} deg; tipped past 45 deg "
              f"{sum(e.max_tip_deg > 45 for e in eps)}/{len(eps)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
