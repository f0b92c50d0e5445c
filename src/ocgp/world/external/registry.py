"""The external worlds by name: :func:`make_world` (``--world`` of the push task)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ocgp.errors import InvalidInputError, MissingExtraError
from ocgp.world.external.world import Backend, ExternalWorld
from ocgp.world.perception import PerceptionConfig

__all__ = ["MUJOCO_VERSION", "WORLD_NAMES", "make_backend", "make_world", "require_world"]


def _metaworld(**options: Any) -> Backend:
    from ocgp.world.external.metaworld_push import MetaWorldPush

    return MetaWorldPush(**options)


def _fetch(**options: Any) -> Backend:
    from ocgp.world.external.fetch_push import FetchPush

    return FetchPush(**options)


def _tallbox(**options: Any) -> Backend:
    from ocgp.world.external.fetch_push import FetchTallBox

    return FetchTallBox(**options)


_BACKENDS: dict[str, Callable[..., Backend]] = {
    "metaworld-push": _metaworld, "fetch-push": _fetch, "fetch-tallbox": _tallbox}

WORLD_NAMES = tuple(_BACKENDS)
"""``metaworld-push``, ``fetch-push``, ``fetch-tallbox``."""


MUJOCO_VERSION = "3.3.0"
"""The MuJoCo these worlds run under (Meta-World pins it; FetchPush fails in reset under 4.x)."""

_PACKAGES = {"metaworld-push": ("metaworld", "metaworld"),
             "fetch-push": ("gymnasium_robotics", "gymnasium-robotics"),
             "fetch-tallbox": ("gymnasium_robotics", "gymnasium-robotics")}


def require_world(name: str) -> None:
    """Check, without importing them, that world ``name``'s package and MuJoCo
    :data:`MUJOCO_VERSION` are installed here: one line saying where to run it otherwise
    (before a run writes anything)."""
    import importlib.metadata
    import importlib.util

    if name not in _BACKENDS:
        raise InvalidInputError(f"world must be one of {', '.join(WORLD_NAMES)}; got {name!r}")
    module, package = _PACKAGES[name]
    where = "run it from .venv-external (make external; docs/external.md)"
    if importlib.util.find_spec(module) is None:
        raise MissingExtraError(f"the world {name!r} needs {package} ({module} is not "
                                f"installed): {where}")
    try:
        found = importlib.metadata.version("mujoco")
    except importlib.metadata.PackageNotFoundError:
        found = "none"
    if found != MUJOCO_VERSION:
        raise MissingExtraError(f"the world {name!r} needs MuJoCo {MUJOCO_VERSION} (found "
                                f"{found}): {where}")


def make_backend(name: str, **options: Any) -> Backend:
    """The backend ``name`` with its options (``push_z``, ``push_height``, ...)."""
    require_world(name)
    return _BACKENDS[name](**options)


def make_world(name: str, perception: PerceptionConfig | None = None, seed: int | None = None,
               max_step: float | None = None, env_steps_per_step: int | None = None,
               approach: bool = True, gain: float = 1.0, **options: Any) -> ExternalWorld:
    """The external world ``name`` (:data:`WORLD_NAMES`); ``options`` go to its backend,
    the rest to :class:`~ocgp.world.external.world.ExternalWorld` (None: the backend's
    defaults)."""
    return ExternalWorld(make_backend(name, **options), perception=perception, seed=seed,
                         max_step=max_step, env_steps_per_step=env_steps_per_step,
                         approach=approach, gain=gain)
