"""The versions a run ran with, recorded in ``status.json`` (``versions``) so that its numbers
can be reproduced: ocgp, Python, numpy, scipy, the BLAS they call, and every simulator, GP or
planning library the run imported.

numpy and scipy are always listed (the core runs on them); the others only when this process
imported them, so that a record never names a library the run did not use.
"""

from __future__ import annotations

import platform
import sys
from importlib.metadata import PackageNotFoundError, version

__all__ = ["LIBRARIES", "describe_versions", "package_version", "runtime_versions"]

LIBRARIES = {
    "numpy": "numpy",
    "scipy": "scipy",
    "mujoco": "mujoco",
    "gymnasium": "gymnasium",
    "gymnasium_robotics": "gymnasium-robotics",
    "mink": "mink",
    "daqp": "daqp",
    "sklearn": "scikit-learn",
    "pydantic": "pydantic",
    "threadpoolctl": "threadpoolctl",
    "matplotlib": "matplotlib",
    "ray": "ray",
    "rerun": "rerun-sdk",
    "rosbags": "rosbags",
}
"""Module -> its distribution's name, for the libraries a run's numbers can depend on."""

_ALWAYS = ("numpy", "scipy")


def package_version() -> str:
    """The installed ocgp version (``unknown`` outside an installed package)."""
    try:
        return version("ocgp")
    except PackageNotFoundError:  # pragma: no cover - running from a bare source tree
        return "unknown"


def _version_of(module: str, distribution: str) -> str | None:
    loaded = sys.modules.get(module)
    text = getattr(loaded, "__version__", None) if loaded is not None else None
    if isinstance(text, str):
        return text
    try:
        return version(distribution)
    except PackageNotFoundError:
        return None


def _blas() -> str | None:
    """``"openblas 0.3.31 (numpy), openblas 0.3.30 (scipy)"``: the BLAS libraries loaded, each
    with the package that ships it, when numpy and threadpoolctl are loaded (numpy and scipy
    each bring their own; last bits of the GP's linear algebra depend on them)."""
    if "numpy" not in sys.modules or "threadpoolctl" not in sys.modules:
        return None
    from threadpoolctl import threadpool_info

    found = []
    for info in threadpool_info():
        if info.get("user_api") != "blas":
            continue
        path = str(info.get("filepath", ""))
        owner = next((name for name in ("numpy", "scipy") if f"{name}.libs" in path), "")
        text = f"{info.get('internal_api', 'blas')} {info.get('version', '?')}"
        found.append(f"{text} ({owner})" if owner else text)
    return ", ".join(sorted(set(found))) or None


def runtime_versions(include: tuple[str, ...] = ()) -> dict[str, str]:
    """``{"ocgp": ..., "python": ..., "numpy": ..., "scipy": ..., "mujoco": ..., ...}`` for
    this process now (a library it has not imported is absent; numpy and scipy never are,
    when installed). ``include`` names modules of :data:`LIBRARIES` to list when installed
    though not imported here (a sweep's episodes import MuJoCo in their workers)."""
    found = {"ocgp": package_version(), "python": platform.python_version()}
    for module, distribution in LIBRARIES.items():
        if module in _ALWAYS or module in include or module in sys.modules:
            text = _version_of(module, distribution)
            if text is not None:
                found[module] = text
    blas = _blas()
    if blas is not None:
        found["blas"] = blas
    return found


def describe_versions(versions: object) -> str:
    """``"ocgp 0.1.0, python 3.11.7, numpy 2.4.6, ..."``: a recorded ``versions`` object as one
    line for reports (``-`` when there is none, as in runs older than the record)."""
    if not isinstance(versions, dict) or not versions:
        return "-"
    return ", ".join(f"{name} {text}" for name, text in versions.items()
                     if isinstance(name, str) and isinstance(text, str))
