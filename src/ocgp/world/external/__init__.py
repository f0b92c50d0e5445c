"""Worlds in simulators ocgp did not write: Meta-World and gymnasium-robotics (docs/external.md).

Each is a :class:`~ocgp.world.base.World` over the package's own environment, which runs
under the MuJoCo that package pins (3.3.0) in its own venv (``make external``):

* ``metaworld-push``: Meta-World's ``push-v3`` (a puck on the Sawyer's table);
* ``fetch-push``: gymnasium-robotics' ``FetchPush-v4`` (a block on the Fetch's table);
* ``fetch-tallbox``: the same with a tall, tippable box in place of the block, edited
  through ``mujoco.MjSpec`` as the model loads.

Modules:

* :mod:`~ocgp.world.external.world`: :class:`ExternalWorld`, the World over any
  :class:`~ocgp.world.external.world.Backend` (pose, covariance, tip angles, the step by a
  Cartesian target, the environment's success signal as the judge);
* :mod:`~ocgp.world.external.controller`: the small controller that turns a Cartesian
  target into the environments' displacement actions;
* :mod:`~ocgp.world.external.frames`: the packages' pose conventions in ocgp's;
* :mod:`~ocgp.world.external.metaworld_push`, :mod:`~ocgp.world.external.fetch_push`: the
  backends, which import their package only when a world is made;
* :mod:`~ocgp.world.external.registry`: :func:`make_world` by name;
* :mod:`~ocgp.world.external.baselines`: the scripted policies (Meta-World's expert, a
  scripted pusher for Fetch) and their success rates.
* :mod:`~ocgp.world.external.render`: a frame of a world for figures (needs OpenGL).

Importing this package imports neither package nor MuJoCo.
"""

from __future__ import annotations

from ocgp.world.external.registry import WORLD_NAMES, make_world
from ocgp.world.external.world import Backend, ExternalTask, ExternalWorld

__all__ = ["WORLD_NAMES", "Backend", "ExternalTask", "ExternalWorld", "make_world"]
