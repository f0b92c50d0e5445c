"""A simulated run directory as a robot log: what ``ocgp export-log RUN`` writes, and what
``ocgp fit RUN`` reads directly.

A run records its steps in ``data.npz`` (or, for a run that was cut short, ``steps.jsonl``).
Two layouts are understood:

* a **planning episode** (``ocgp experiment plan``): ``ee (T, 2)`` end-effector x-y,
  ``poses (T, N, 7)`` object poses, ``tips_obs (T, N)`` observed tip angles (and
  ``tips_true``), one row per snapshot (row 0: after reset). Its model learnt exactly
  ``(ee[k], poses[k - 1], tips_obs[k])``: the log's default previous-row pairing. The
  end effector moves at a fixed height (``ee_height``, the simulator's 0.12 m) with the
  identity orientation.
* an **open-loop run** (``ocgp experiment single | multi``): ``ee (T, 7)``,
  ``pre_poses (T, N, 7)`` (object poses before each step), ``y_obs (T, N)`` (and
  ``y_true``). Each row already holds the poses from before its move, and the objects were
  moved between probe and re-probe, so the log is written with ``pairing = same-row``; ``ocgp
  fit`` follows it without options.

A run whose objects are not all cylinders may hold ``object_shapes (N,)``: each object's
shape as JSON (:func:`~ocgp.robotlog.schema.shape_cell`, ``""`` for a cylinder), as an NPZ
log holds them; the log carries them on.

The run records no clock per step; ``t`` is the step index in seconds (one decision a
second), which only orders the rows. Objects are named by their kind and number
(``tipping1``, ``pushing4``) from ``metrics.json`` when it names them, else ``bottle1`` ...
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.io.limits import read_json
from ocgp.io.npz import npz_shapes, read_npz
from ocgp.io.steplog import read_steps
from ocgp.robotlog.schema import Floats, RobotLog, shape_from_cell, valid_name

__all__ = ["SIM_EE_HEIGHT", "is_run_data", "log_from_run", "run_data_hint", "run_kind"]

SIM_EE_HEIGHT = 0.12
"""The simulator's end-effector height (m), ``ocgp.sim.SceneConfig().ee_height`` (a test
holds the two equal); planning runs record only x-y."""

_PLAN_KEYS = ("ee", "poses", "tips_obs")
_OPEN_LOOP_KEYS = ("ee", "pre_poses", "y_obs")
_RUN_HINT = "convert it with: ocgp export-log RUN --out episode.csv"


def run_kind(data: Mapping[str, Any]) -> Literal["plan", "open-loop"] | None:
    """Which run layout the arrays ``data`` have (None: neither)."""
    if all(k in data for k in _PLAN_KEYS):
        return "plan"
    if all(k in data for k in _OPEN_LOOP_KEYS):
        return "open-loop"
    return None


def is_run_data(path: str | Path) -> bool:
    """Whether ``path`` is a run directory, a run's ``steps.jsonl`` next to its
    ``status.json``, or an ``.npz`` of a run's arrays (what :func:`log_from_run` reads); an
    ``.npz`` is judged by its array names alone, from the archive's headers."""
    path = Path(path)
    if path.is_dir():
        return (path / "data.npz").is_file() or (path / "steps.jsonl").is_file()
    if path.name == "steps.jsonl":
        return (path.parent / "status.json").is_file()
    if path.suffix.lower() == ".npz" and path.is_file():
        try:
            names = npz_shapes(path)
        except Exception:  # damaged (zip, zlib, npy header): reading it as a log says what
            return False
        return run_kind(dict.fromkeys(names)) is not None
    return False


def _steps_of(path: Path) -> tuple[dict[str, Any], Path, Path]:
    """The recorded steps of a run (directory, its ``data.npz`` or ``steps.jsonl``), the file
    they came from and the run directory."""
    if path.is_dir():
        run = path
        if (run / "data.npz").is_file():
            path = run / "data.npz"
        elif (run / "steps.jsonl").is_file():
            path = run / "steps.jsonl"  # a run cut short: its steps as they were written
        else:
            episodes = run / "episodes"
            hint = ""
            if episodes.is_dir():
                first = next(iter(sorted(p.name for p in episodes.iterdir() if p.is_dir())), None)
                if first is not None:
                    hint = f"; it is a sweep: export one episode, e.g. {episodes / first}"
            raise InvalidInputError(f"run directory {run} holds no data.npz or steps.jsonl{hint}")
    elif not path.is_file():
        raise InvalidInputError(f"run {path} does not exist")
    else:
        run = path.parent
    if path.suffix == ".jsonl":
        data: dict[str, Any] = read_steps(path)
    else:
        data = read_npz(path, "the data of an ocgp run", "run the experiment again",
                        error=LogFormatError)
    return data, path, run


def _names(run: Path, n: int) -> list[str]:
    """``<kind><i>`` per object from the run's ``metrics.json`` (planning: ``kinds``;
    open-loop: ``scene.objects``), else ``bottle1`` .. ``bottleN``."""
    kinds: Any = None
    try:
        metrics = read_json(run / "metrics.json", "metrics file")
        kinds = metrics.get("kinds")
        if kinds is None and isinstance(metrics.get("scene"), dict):
            kinds = metrics["scene"].get("objects")
    except (OSError, ValueError, AttributeError):
        kinds = None
    if (isinstance(kinds, list) and len(kinds) == n
            and all(isinstance(k, str) and valid_name(f"{k}1") for k in kinds)):
        return [f"{k}{i + 1}" for i, k in enumerate(kinds)]
    return [f"bottle{i + 1}" for i in range(n)]


def _array(data: dict[str, Any], key: str, shape: tuple[int | None, ...], src: str) -> Floats:
    """``data[key]`` as float64 of ``shape`` (None: any size), or a LogFormatError."""
    if key not in data:
        raise LogFormatError(f"{src}: missing array '{key}'")
    arr = np.asarray(data[key])
    if arr.dtype.kind not in "fiub" or arr.ndim != len(shape) or any(
            s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)):
        want = ", ".join("?" if s is None else str(s) for s in shape)
        raise LogFormatError(f"{src}: array '{key}' is {arr.dtype} of shape {arr.shape}; "
                             f"expected numbers of shape ({want})")
    return arr.astype(np.float64)


def log_from_run(run: str | Path, *, ee_height: float = SIM_EE_HEIGHT,
                 values: Literal["observed", "true"] = "observed") -> RobotLog:
    """The robot log of a simulated run: a run directory, its ``data.npz`` or its
    ``steps.jsonl`` (module docstring: which runs and how their rows map).

    Args:
        run: the run directory or one of its two step files.
        ee_height: end-effector height (m) of a planning run, which records only x-y.
        values: ``observed`` (the noisy tip angles the model learnt) or ``true`` (the
            simulator's).
    """
    if values not in ("observed", "true"):
        raise InvalidInputError(f"values must be 'observed' or 'true'; got {values!r}")
    if not (isinstance(ee_height, int | float) and np.isfinite(ee_height) and ee_height > 0):
        raise InvalidInputError(f"ee_height must be a finite height > 0 m; got {ee_height!r}")
    data, path, run_dir = _steps_of(Path(run))
    src = str(path)
    kind = run_kind(data)
    if kind is None:
        raise LogFormatError(
            f"{src}: not the data of a planning or open-loop run (expected arrays "
            f"{', '.join(_PLAN_KEYS)} or {', '.join(_OPEN_LOOP_KEYS)}; it has "
            f"{', '.join(sorted(data)) or 'none'})")
    if kind == "plan":
        objects = _array(data, "poses", (None, None, 7), src)
        T, n = objects.shape[:2]
        xy = _array(data, "ee", (T, 2), src)
        ee = np.zeros((T, 7))
        ee[:, :2], ee[:, 2], ee[:, 6] = xy, float(ee_height), 1.0
        vals = _array(data, "tips_obs" if values == "observed" else "tips_true", (T, n), src)
        pairing = "previous-row"
    else:
        objects = _array(data, "pre_poses", (None, None, 7), src)
        T, n = objects.shape[:2]
        ee = _array(data, "ee", (T, 7), src)
        vals = _array(data, "y_obs" if values == "observed" else "y_true", (T, n), src)
        pairing = "same-row"
    if T < 1 or n < 1:
        raise LogFormatError(f"{src}: holds {T} step(s) of {n} object(s); nothing to export")
    radii = None
    if "radii" in data:
        radii = _array(data, "radii", (n,), src)
    shapes = None
    if "object_shapes" in data:
        texts = np.asarray(data["object_shapes"])
        if texts.dtype.kind != "U" or texts.shape != (n,):
            raise LogFormatError(f"{src}: object_shapes has dtype {texts.dtype} and shape "
                                 f"{texts.shape}; expected ({n},) strings (a shape's JSON or '')")
        shapes = [shape_from_cell(str(v), f"object_shapes[{i}]", src)
                  for i, v in enumerate(texts)]
    return RobotLog(np.arange(T, dtype=np.float64), ee, objects, vals, _names(run_dir, n),
                    object_radii=radii, source=src, pairing=pairing, object_shapes=shapes)


def run_data_hint(path: str | Path) -> str:
    """The message for a run's data given where a log is expected."""
    return f"{path} is a run's data, not a robot log; {_RUN_HINT}"
