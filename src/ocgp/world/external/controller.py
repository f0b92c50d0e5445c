"""A Cartesian target turned into the displacement actions of a mocap-driven arm.

Meta-World and gymnasium-robotics' Fetch move the hand through a mocap body: action
``a[:3]`` in ``[-1, 1]`` moves the mocap target by ``a[:3] * action_scale`` metres (0.01 for
Meta-World's Sawyer, 0.05 for the Fetch), and the arm follows it through a weld, some
centimetres behind while it moves. Commanding the hand's own remaining error would let the
mocap run ahead and overshoot (an integrator behind a lag), so the controller steers the
command: it moves the mocap towards the target plus the weld's offset (the mocap's position
less the hand's, measured where the hand last came to rest), as far as the action box
allows, and stops once the hand is within ``tolerance`` of the target or the step's budget
of environment steps is spent, or the command is at its goal and the hand has come to rest
short of it (a sag of the weld: the offset is measured again there). Where the
environment re-centres the mocap on the hand before every action (gymnasium-robotics'
Fetch), the command is the hand itself and the offset zero. It needs nothing of either
package.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError

__all__ = ["CartesianController", "Drive"]

Float = NDArray[np.float64]


@dataclass(frozen=True)
class Drive:
    """What one drive to a target did.

    Attributes:
        env_steps: environment steps taken.
        reached: the hand ended within the tolerance of the target.
        error: the hand's distance to the target at the end (m).
    """

    env_steps: int
    reached: bool
    error: float


@dataclass(frozen=True)
class CartesianController:
    """Proportional control of a mocap hand (module docstring).

    Attributes:
        action_scale: metres the mocap moves per unit of action.
        gain: fraction of the remaining error commanded per environment step (1: all of it,
            as far as the action box allows).
        tolerance: distance (m) at which the hand has reached its target.
        settle: the hand's motion per environment step (m) below which it has come to rest.
    """

    action_scale: float
    gain: float = 1.0
    tolerance: float = 0.004
    settle: float = 5e-4

    def __post_init__(self) -> None:
        for name in ("action_scale", "gain", "tolerance", "settle"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise InvalidInputError(f"CartesianController.{name} must be a number > 0; "
                                        f"got {value!r}")

    def action(self, command: ArrayLike, target: ArrayLike) -> Float:
        """``(3,)`` the displacement action taking the mocap at ``command (3,)`` towards
        ``target (3,)`` (both in the mocap's coordinates)."""
        error = np.asarray(target, dtype=np.float64) - np.asarray(command, dtype=np.float64)
        out: Float = np.clip(self.gain * error / self.action_scale, -1.0, 1.0)
        return out

    def drive(self, hand: Callable[[], Float], command: Callable[[], Float],
              act: Callable[[Float], None], target: ArrayLike, max_env_steps: int,
              min_env_steps: int = 0, offset: ArrayLike | None = None) -> Drive:
        """Step until the hand is within the tolerance of ``target`` (after at least
        ``min_env_steps``) or ``max_env_steps``.

        Args:
            hand: reads the hand's position ``(3,)`` now.
            command: reads the mocap's position ``(3,)`` now (the robot's own command).
            act: takes one environment step with a displacement action ``(3,)``.
            target: ``(3,)`` where the hand should go (m).
            max_env_steps: most environment steps to take (0 takes none).
            min_env_steps: fewest (a world step holds the hand one step at least, so that
                its clock moves).
            offset: ``(3,)`` the mocap's position less the hand's at rest (default: as
                measured now).
        """
        goal = np.asarray(target, dtype=np.float64)
        weld = command() - hand() if offset is None else np.asarray(offset, dtype=np.float64)
        steps = 0
        error = float(np.linalg.norm(goal - hand()))
        while steps < max_env_steps and (error > self.tolerance or steps < min_env_steps):
            before = hand()
            act(self.action(command(), goal + weld))
            steps += 1
            now = hand()
            error = float(np.linalg.norm(goal - now))
            commanded = float(np.linalg.norm(command() - goal - weld)) < 1e-9
            if steps >= min_env_steps and commanded and \
                    float(np.linalg.norm(now - before)) < self.settle:
                break  # the command is there and the hand has stopped: as near as it gets
        return Drive(env_steps=steps, reached=error <= self.tolerance, error=error)
