"""Optional dependencies: which extra of ``pip install 'ocgp[...]'`` brings which module, and
one-line errors when a part of ocgp needs one that is missing.

The core (GPs, models, planners, robot-log fitting) needs only numpy, scipy, pydantic,
tomli-w, threadpoolctl and tqdm. Everything else is an extra (``pyproject.toml``), so that
ocgp can live beside packages that pin their own MuJoCo. :func:`needs_extra` wraps the
imports of a module that needs one; the CLI maps any other missing module with
:func:`missing_extra`.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from ocgp.errors import MissingExtraError

__all__ = ["EXTRA_OF_MODULE", "EXTRAS", "install_hint", "missing_extra", "needs_extra",
           "require_extras"]

EXTRAS = ("sim", "arm", "viz", "sklearn", "ray", "rerun", "ros", "all")
"""The extras of ``pyproject.toml`` (a contract: their names are used outside this repository)."""

EXTRA_OF_MODULE = {
    "mujoco": "sim",
    "gymnasium": "sim",
    "imageio": "sim",
    "mink": "arm",
    "daqp": "arm",
    "qpsolvers": "arm",
    "gymnasium_robotics": "arm",
    "matplotlib": "viz",
    "PIL": "viz",
    "sklearn": "sklearn",
    "ray": "ray",
    "rerun": "rerun",
    "rosbags": "ros",
}
"""Top-level module -> the extra that installs it."""

_DISTRIBUTION = {"sklearn": "scikit-learn", "PIL": "pillow", "rerun": "rerun-sdk",
                 "gymnasium_robotics": "gymnasium-robotics"}
"""Module -> the name it is installed under, where the two differ (for the messages)."""


def install_hint(extra: str) -> str:
    """``pip install 'ocgp[EXTRA]'``."""
    return f"pip install 'ocgp[{extra}]'"


def missing_extra(exc: ModuleNotFoundError, what: str | None = None) -> MissingExtraError | None:
    """The one-line error for a module of an extra that is not installed, or ``None`` when the
    missing module belongs to no extra (a genuine bug, to be raised as it is).

    ``what`` names the part of ocgp that needs it (``"ocgp.sklearn"``, ``"robot='panda'"``)."""
    if isinstance(exc, MissingExtraError):
        return exc
    name = (exc.name or "").split(".")[0]
    extra = EXTRA_OF_MODULE.get(name)
    if extra is None:
        return None
    needs = f"{what} needs" if what else "this needs"
    error = MissingExtraError(f"{needs} the '{extra}' extra ({_DISTRIBUTION.get(name, name)} "
                              "is not installed): "
                              f"{install_hint(extra)}")
    error.name = exc.name
    return error


@contextmanager
def needs_extra(what: str) -> Iterator[None]:
    """Imports inside this block that fail for a module of an extra raise a
    :class:`~ocgp.errors.MissingExtraError` naming the extra; ``what`` names the part of ocgp
    that needs them."""
    try:
        yield
    except ModuleNotFoundError as exc:
        error = missing_extra(exc, what)
        if error is None:
            raise
        raise error from exc


def require_extras(*extras: str, what: str) -> None:
    """Check, without importing them, that the modules of ``extras`` are installed: a run
    refuses to start (before it writes anything) rather than fail half-way."""
    import importlib.util

    for extra in extras:
        for module, owner in EXTRA_OF_MODULE.items():
            if owner == extra and module != "PIL" and importlib.util.find_spec(module) is None:
                with needs_extra(what):
                    raise ModuleNotFoundError(f"No module named {module!r}", name=module)
