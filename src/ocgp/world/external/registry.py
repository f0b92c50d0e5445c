"""The external worlds by name: :func:`make_world` (``--world`` of the push task)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ocgp.errors import InvalidInputError
from ocgp.world.external.world import Backend, ExternalWorld
from ocgp.world.perception import PerceptionConfig

__all__ = ["WORLD_NAMES", "make_backend", "make_world"]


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


def make_backend(name: str, **options: Any) -> Backend:
    """The backend ``name`` with its options (``push_z``, ``push_height``, ...)."""
    if name not in _BACKENDS:
        raise InvalidInputError(f"world must be one of {', '.join(WORLD_NAMES)}; got {name!r}")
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
