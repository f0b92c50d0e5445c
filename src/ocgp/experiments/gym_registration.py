"""``gymnasium.make("ocgp/TabletopPush-v0", scene="paper", seed=0, ...)``: the planning
scenes as a registered gymnasium environment.

The id is registered when this module is imported, by :func:`register_envs`, which is also
the package's entry point in the group ``gymnasium.envs`` (``pyproject.toml``): gymnasium
0.29 calls every entry point of that group when it is imported. Gymnasium 1.x no longer
loads plugins (its ``envs/registration.py`` reads no entry points), so there the module is
imported by name, either directly or through gymnasium's ``"module:id"`` form::

    import ocgp.experiments.gym_registration  # registers ocgp/TabletopPush-v0
    env = gymnasium.make("ocgp/TabletopPush-v0", scene="paper", seed=0)
    env = gymnasium.make("ocgp.experiments.gym_registration:ocgp/TabletopPush-v0")

The registration lives in the experiments layer, not in ``ocgp.sim``, because the scene
families (:mod:`ocgp.experiments.scene.catalog`) do: the simulator knows bottles and a workspace,
not the paper's scenes.
"""

from __future__ import annotations

from typing import Any

from ocgp.errors import InvalidInputError, describe

__all__ = ["ENV_ID", "ROBOTS", "make_tabletop_push", "register_envs", "tabletop_push"]

ENV_ID = "ocgp/TabletopPush-v0"
"""The registered id (a contract: scripts and the README use it)."""

ROBOTS = ("floating", "panda")
"""The robots of :class:`ocgp.sim.SceneConfig` (``robot=``): the floating end effector at a
fixed height, or the Panda arm pushing with a rod; the simulator checks the name."""

MAX_EPISODE_STEPS = 1500
"""gymnasium's TimeLimit: the planning experiments' default step budget."""


def make_tabletop_push(scene: Any = "paper", seed: int | None = 0, robot: str = "floating",
                       render_mode: str | None = None, **kwargs: Any) -> Any:
    """A :class:`ocgp.sim.TabletopPushEnv` of a planning scene.

    Args:
        scene: a scene family of :func:`ocgp.experiments.scene.catalog.make_scene` (``"paper"``,
            ``"random"``, ``"crowded"``, ``"clutter"``), drawn for ``seed``, or an
            :class:`ocgp.sim.SceneConfig` used as it is.
        seed: seeds the scene's draw and the observation noise.
        robot: ``"floating"`` (the end effector alone) or ``"panda"`` (the arm), see
            :data:`ROBOTS`.
        render_mode: ``None`` or ``"rgb_array"`` (``env.render()`` returns an RGB frame).
        **kwargs: any other keyword of ``TabletopPushEnv`` (``max_step=``,
            ``obs_noise_std=``, ``render_size=``, ...).
    """
    from ocgp.experiments.scene.catalog import make_scene
    from ocgp.sim import SceneConfig, TabletopPushEnv

    kwargs["robot"] = robot  # a SceneConfig field: the simulator checks it by name
    if isinstance(scene, SceneConfig):
        return TabletopPushEnv(scene, seed, render_mode=render_mode,  # type: ignore[arg-type]
                               **kwargs)
    if not isinstance(scene, str):
        raise InvalidInputError(f"scene={describe(scene)} is not a planning scene; expected "
                                "a scene family's name or an ocgp.sim.SceneConfig")
    if seed is None or isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidInputError(f"seed={describe(seed)}: a scene family is drawn from a seed; "
                                "expected an int >= 0")
    drawn = make_scene(scene, seed)
    kwargs.setdefault("workspace", drawn.workspace)
    kwargs.setdefault("ee_start", drawn.start_xy)
    kwargs.setdefault("goal_x", drawn.goal_x)  # reaching it ends the episode with success
    return TabletopPushEnv(objects=list(drawn.specs), seed=seed,
                           render_mode=render_mode,  # type: ignore[arg-type]
                           **kwargs)


def _metadata() -> dict[str, Any]:
    from ocgp.sim import TabletopPushEnv

    return dict(TabletopPushEnv.metadata)


class _Creator:
    """The registered entry point, :data:`tabletop_push`: :func:`make_tabletop_push` with the
    environment's ``metadata`` (gymnasium reads ``render_modes`` from the creator before it
    makes the environment, and maps ``render_mode="human"`` onto ``"rgb_array"`` with it)."""

    @property
    def metadata(self) -> dict[str, Any]:
        return _metadata()

    def __call__(self, **kwargs: Any) -> Any:
        return make_tabletop_push(**kwargs)


def register_envs() -> None:
    """Register :data:`ENV_ID` with gymnasium (once; calling again changes nothing)."""
    import gymnasium

    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(id=ENV_ID, entry_point=f"{__name__}:tabletop_push",
                       max_episode_steps=MAX_EPISODE_STEPS,
                       kwargs={"scene": "paper", "seed": 0, "robot": "floating"})


tabletop_push = _Creator()
"""What ``gymnasium.make(ENV_ID, ...)`` calls (by name, so the spec stays plain text)."""
register_envs()
