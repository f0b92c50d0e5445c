"""The paper's baseline: one GP on the world-frame states of the robot and every object.

Its input changes whenever any object moves, so what it learnt about one arrangement says
little about another: the contrast to the object-centric model.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import features
from ocgp.gp import FitResult, OnlineGP
from ocgp.io.npz import write_npz
from ocgp.models.defaults import DEFAULT_GP
from ocgp.models.format import FORMAT_VERSION, model_record, part
from ocgp.models.inputs import check_angles, object_batch, robot_batch

__all__ = ["STATE_DIMS", "FullStateModel", "ObjectState", "RobotState"]

Float = NDArray[np.float64]
ObjectState = Literal["xy", "xyz", "pose"]
RobotState = Literal["xy", "xyz"]

STATE_DIMS: dict[str, int] = {"xy": 2, "xyz": 3, "pose": 7}
"""Size of each object (or robot) state in the full-state GP's input."""


class FullStateModel:
    """The paper's baseline: one GP on world-frame robot and object states.

    The input is the robot's world position (``robot_state``) followed by every object's
    world state (``object_state``: positions ``"xy"``/``"xyz"``, or ``"pose"`` with the
    sign-canonicalised quaternion); the target is the largest tip angle in the scene.
    """

    def __init__(
        self,
        n_objects: int,
        gp: OnlineGP | None = None,
        object_state: ObjectState = "xy",
        robot_state: RobotState = "xy",
    ) -> None:
        if n_objects < 1:
            raise InvalidInputError(f"n_objects must be >= 1; got {n_objects!r}")
        if object_state not in STATE_DIMS:
            raise InvalidInputError(
                f"object_state must be one of {sorted(STATE_DIMS)}; got {object_state!r}"
            )
        if robot_state not in ("xy", "xyz"):
            raise InvalidInputError(f"robot_state must be 'xy' or 'xyz'; got {robot_state!r}")
        self.n_objects = int(n_objects)
        self.object_state = object_state
        self.robot_state = robot_state
        dim = self.input_dim
        self.gp = DEFAULT_GP.make_gp(dim) if gp is None else gp
        if self.gp.input_dim not in (None, dim):
            raise InvalidInputError(f"gp has input_dim={self.gp.input_dim}; expected {dim}")

    @property
    def input_dim(self) -> int:
        """Size of the GP's input: the robot's state and every object's."""
        return STATE_DIMS[self.robot_state] + self.n_objects * STATE_DIMS[self.object_state]

    @property
    def noise_variance(self) -> float:
        """Observation noise variance of the GP (rad^2)."""
        return self.gp.noise_variance

    def inputs(self, robot_poses: ArrayLike, object_poses: ArrayLike) -> Float:
        """GP inputs ``(m, input_dim)`` for robot poses ``(m, 7)`` and one scene ``(N, 7)``."""
        robots = robot_batch(robot_poses)
        objects = object_batch(object_poses, self.n_objects)
        robot_part = features(robots, self.robot_state)
        object_part = features(objects, self.object_state).reshape(-1)
        return np.hstack([robot_part, np.broadcast_to(object_part,
                                                      (robots.shape[0], object_part.size))])

    def observe(self, robot_pose: ArrayLike, object_poses: ArrayLike,
                tip_angles: ArrayLike) -> bool:
        """Learn the largest tip angle of the scene at this robot pose and object state."""
        angles = check_angles(tip_angles, self.n_objects, "tip_angles")
        self.gp.add(self.inputs(robot_pose, object_poses), [float(np.max(angles))])
        return True

    def initialise(self, robot_poses: ArrayLike, object_poses: ArrayLike) -> int:
        """Zero-angle samples at robot poses ``(m, 7)`` known to leave the scene untouched;
        returns ``m``."""
        X = self.inputs(robot_poses, object_poses)
        self.gp.add(X, np.zeros(X.shape[0]))
        return int(X.shape[0])

    def predict(self, robot_poses: ArrayLike, object_poses: ArrayLike) -> tuple[Float, Float]:
        """Mean and latent variance ``(m,)`` of the scene's largest tip angle."""
        return self.gp.predict(self.inputs(robot_poses, object_poses))

    def fit_hyperparameters(self, n_restarts: int = 0,
                            rng: np.random.Generator | int | None = None) -> FitResult:
        """Maximum-likelihood hyperparameters from the data gathered so far."""
        return self.gp.fit_hyperparameters(n_restarts=n_restarts, rng=rng)

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """The model as plain arrays (its GP under ``gp/``), for a model file."""
        arrays = {f"gp/{k}": v for k, v in self.gp.to_arrays().items()}
        arrays.update(kind=np.array("full_state"), format_version=np.array(FORMAT_VERSION),
                      n_objects=np.array(self.n_objects),
                      object_state=np.array(self.object_state),
                      robot_state=np.array(self.robot_state))
        return arrays

    @classmethod
    def from_arrays(cls, data: Mapping[str, ArrayLike], source: str = "arrays", *,
                    prefix: str = "") -> FullStateModel:
        """Rebuild a model from :meth:`to_arrays`, checking every array (InvalidInputError
        naming ``source`` and the key, ``prefix + key`` in the file)."""
        rec = model_record(data, source, prefix, "full_state")
        n = int(rec.number("n_objects", integer=True, low=1))
        object_state = cast(ObjectState, rec.text("object_state", sorted(STATE_DIMS)))
        robot_state = cast(RobotState, rec.text("robot_state", ("xy", "xyz")))
        gp = OnlineGP.from_arrays(part(data, "gp/"), source=source, prefix=f"{prefix}gp/")
        with rec.checking():
            return cls(n, gp, object_state, robot_state)

    def save(self, path: str | Path) -> None:
        """Write the GP and the state settings to one ``.npz`` (no pickle)."""
        write_npz(path, self.to_arrays())
