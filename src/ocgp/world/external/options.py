"""How an experiment drives an external world (``external.*`` of ``ocgp experiment push
--world ...``): :class:`ExternalOptions`.

The worlds' own defaults (:mod:`~ocgp.world.external.world`) move the hand at most one
action's reach per world step with the controller's gain 1. gymnasium-robotics' Fetch gripper
covers about 64 % of a commanded displacement in one environment step (measured: 3.2 cm of a
5 cm action, 1.5 cm of 2.5 cm), and the mocap is re-centred on it before the next, so a task
that must fit in Fetch's 50 steps is better served by a gain that asks for the lag
(``gain = 1.6``) and a step the gripper covers in one environment step (``max_step_m =
0.03``). These are the robot's side (ocgp's controller), not the environment's.
"""

from __future__ import annotations

from typing import Any

from ocgp.io.config import config_class, setting

__all__ = ["ExternalOptions"]


@config_class
class ExternalOptions:
    """The world's step and controller options (module docstring; none: the world's own)."""

    max_step_m: float | None = setting(
        default=None, gt=0, le=0.2, unit="m",
        help="the longest hand move per world step (none: the world's, 2 cm Meta-World, "
             "5 cm Fetch)")
    env_steps_per_step: int | None = setting(
        default=None, ge=1, le=100,
        help="the most environment steps per world step (none: the world's, 8 Meta-World, "
             "1 Fetch)")
    gain: float = setting(default=1.0, gt=0, le=5,
                          help="the Cartesian controller's gain (1: command the error)")
    box_friction: float | None = setting(
        default=None, gt=0, le=5,
        help="fetch-tallbox: the box's sliding friction (none: 1.0, where it pivots rather "
             "than slides; about 0.15 and below it slides)")
    push_height_m: float | None = setting(
        default=None, gt=0, le=0.3, unit="m",
        help="fetch-push, fetch-tallbox: the gripper's height above the table while pushing "
             "(none: 1.5 cm for the block, 13 cm for the tall box)")

    def world_options(self) -> dict[str, Any]:
        """The keyword arguments of :func:`~ocgp.world.external.make_world` (the backend's
        only where set)."""
        out: dict[str, Any] = {"max_step": self.max_step_m,
                               "env_steps_per_step": self.env_steps_per_step,
                               "gain": self.gain}
        if self.box_friction is not None:
            out["friction"] = self.box_friction
        if self.push_height_m is not None:
            out["push_height"] = self.push_height_m
        return out

    def check_world(self, world: str) -> None:
        """Refuse, in one line, a backend option ``world`` does not take."""
        if self.box_friction is not None and world != "fetch-tallbox":
            raise ValueError(f"external.box_friction is for world 'fetch-tallbox' (got "
                             f"world={world!r})")
        if self.push_height_m is not None and world not in ("fetch-push", "fetch-tallbox"):
            raise ValueError(f"external.push_height_m is for the Fetch worlds (got "
                             f"world={world!r})")
