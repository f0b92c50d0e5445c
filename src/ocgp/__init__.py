"""ocgp: interactive online learning of robot-object interactions with object-centric GPs.

The public API: geometry of the object-centric representation (:mod:`ocgp.geometry`), the
exact online GP (:mod:`ocgp.gp`), and, in subpackages, the models, the MuJoCo tabletop
(:mod:`ocgp.sim`), planners (:mod:`ocgp.planning`) and experiments.

The names below are imported on first use (PEP 562), so that ``import ocgp`` and the
``ocgp`` command start without loading numpy and scipy; ``from ocgp import OnlineGP`` works
as before.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
from typing import TYPE_CHECKING, Any

from ocgp.errors import (
    ConfigError,
    InvalidInputError,
    InvalidPoseError,
    LogFormatError,
    NumericalError,
    OcgpError,
    RenderUnavailableError,
    SimulationError,
)

if TYPE_CHECKING:
    from ocgp.experiments.gym_registration import register_envs
    from ocgp.geometry import (
        check_pose,
        feature_dim,
        features,
        from_object_frame,
        pose_from_xy_yaw,
        tip_angle,
        to_object_frame,
    )
    from ocgp.gp import RBF, ConstantMean, NumericalWarning, OnlineGP
    from ocgp.models import (
        CompositePrediction,
        FullStateModel,
        GPDefaults,
        MultiObjectModel,
        ObjectCentricModel,
        load_model,
    )

__version__ = "0.1.0"

__all__ = [
    "RBF",
    "CompositePrediction",
    "ConfigError",
    "ConstantMean",
    "FullStateModel",
    "GPDefaults",
    "MultiObjectModel",
    "ObjectCentricModel",
    "load_model",
    "InvalidInputError",
    "InvalidPoseError",
    "LogFormatError",
    "NumericalError",
    "NumericalWarning",
    "OcgpError",
    "OnlineGP",
    "RenderUnavailableError",
    "SimulationError",
    "__version__",
    "check_pose",
    "feature_dim",
    "features",
    "from_object_frame",
    "pose_from_xy_yaw",
    "register_envs",
    "tip_angle",
    "to_object_frame",
]

# Public name -> the module that defines it (imported on first access).
_LAZY = {
    **dict.fromkeys(("check_pose", "feature_dim", "features", "from_object_frame",
                     "pose_from_xy_yaw", "tip_angle", "to_object_frame"), "ocgp.geometry"),
    **dict.fromkeys(("RBF", "ConstantMean", "NumericalWarning", "OnlineGP"), "ocgp.gp"),
    **dict.fromkeys(("CompositePrediction", "FullStateModel", "GPDefaults", "MultiObjectModel",
                     "ObjectCentricModel", "load_model"), "ocgp.models"),
    "register_envs": "ocgp.experiments.gym_registration",
}

# Sub-modules that ``import ocgp`` used to load as a side effect, still reachable as
# attributes (``ocgp.geometry.tip_angle``) without an explicit import.
_SUBMODULES = ("geometry", "gp", "models")


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is not None:
        value = getattr(importlib.import_module(module), name)
        globals()[name] = value  # later look-ups skip this function
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | set(_SUBMODULES))


class _RegisterWithGymnasium:
    """An import hook: when ``gymnasium`` is imported after ``import ocgp``, register
    ``ocgp/TabletopPush-v0`` right after gymnasium's own ``__init__`` has run; the hook leaves
    ``sys.meta_path`` then. A mere look-up (``importlib.util.find_spec("gymnasium")``, as
    :func:`ocgp.extras.require_extras` does) gets the wrapped spec too and leaves it in place.

    gymnasium 1.x loads no plugins, so ``gymnasium.make("ocgp/TabletopPush-v0")`` works only
    once :mod:`ocgp.experiments.gym_registration` is imported. Importing it in ``import ocgp``
    would load numpy and gymnasium for every user of the core; this hook costs nothing until
    gymnasium is imported, in either order."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name != "gymnasium" or self not in sys.meta_path:
            return None
        index = sys.meta_path.index(self)
        sys.meta_path.remove(self)  # find the real spec without asking this hook again
        try:
            spec = importlib.util.find_spec(name)
        finally:
            sys.meta_path.insert(index, self)
        if spec is not None and spec.loader is not None:
            spec.loader = _ThenRegister(spec.loader, self)
        return spec


class _ThenRegister(importlib.abc.Loader):
    """gymnasium's own loader, then the registration (every other attribute is the
    loader's)."""

    def __init__(self, loader: Any, hook: _RegisterWithGymnasium) -> None:
        self._loader = loader
        self._hook = hook

    def __getattr__(self, name: str) -> Any:
        return getattr(self._loader, name)

    def create_module(self, spec: Any) -> Any:
        return self._loader.create_module(spec)

    def exec_module(self, module: Any) -> None:
        self._loader.exec_module(module)
        if self._hook in sys.meta_path:
            sys.meta_path.remove(self._hook)
        importlib.import_module("ocgp.experiments.gym_registration")


if "gymnasium" in sys.modules:
    importlib.import_module("ocgp.experiments.gym_registration")
elif not any(isinstance(f, _RegisterWithGymnasium) for f in sys.meta_path):
    sys.meta_path.insert(0, _RegisterWithGymnasium())
