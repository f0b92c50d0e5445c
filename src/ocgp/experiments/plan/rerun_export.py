"""``episode.rrd``: a planning run directory as a rerun recording.

:func:`write_episode_rrd` reads only what the run left on disk: ``data.npz`` (``ee``,
``poses``, ``tips_true``, ``tips_obs``, ``mode``, ``radii``; ``arm_link_poses`` when the run
drove an arm), ``config.toml`` (scene, seed, threshold) and, when present, ``maps.npz``
(``X``, ``Y``, ``mean``, ``std``: the final worst-case maps). It rebuilds the episode's trace
as the figures do, draws the scene again from its family and seed for the bottles' heights,
and writes the recording with :func:`ocgp.viz.rerun_log.log_episode`. Runs that stored no
maps get a recording without them. It is self-contained, so ``ocgp experiment plan
--rerun`` (after the figures) and ``ocgp view RUN`` (afterwards, on any finished or
interrupted episode) write the same file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ocgp.errors import ConfigError, InvalidInputError
from ocgp.io.rundir import RunDir
from ocgp.io.status import read_status

__all__ = ["RECORDING", "write_episode_rrd"]

RECORDING = "episode.rrd"
"""The recording's file name in the run directory (a contract: ``ocgp view`` opens it)."""

_NEEDED = ("ee", "poses", "tips_true", "mode")


def _own(run: Path, name: str) -> Path:
    """``run / name`` when it is the run's own regular file (no link: a recording of a shared
    run directory holds only what the run wrote); else one line naming it."""
    from ocgp.io.embed import EmbedRefused, check_own_file

    try:
        return check_own_file(run, name)
    except EmbedRefused as exc:
        raise InvalidInputError(f"{run}: {exc}") from None


def _plan_config(run: Path) -> Any:
    from ocgp.experiments.plan.config import PlanConfig
    from ocgp.experiments.runfiles import config_class_of
    from ocgp.io.config import load_config

    if not (run / "config.toml").exists() and not (run / "config.toml").is_symlink():
        raise InvalidInputError(f"{run} has no config.toml; a recording is made of a "
                                "planning run directory (ocgp experiment plan --out DIR)")
    path = _own(run, "config.toml")
    kind = config_class_of(run)
    if kind is not None and kind != "PlanConfig":
        from ocgp.viz.report import COMMAND_OF_CONFIG

        made_by = COMMAND_OF_CONFIG.get(kind)
        raise InvalidInputError(
            f"{run} is not a planning run: it is a run of {made_by or kind}; ocgp view shows "
            "planning episodes (ocgp experiment plan or ocgp demo)")
    try:
        return load_config(PlanConfig, path)
    except ConfigError:
        raise InvalidInputError(f"{run} is not a planning run: its config.toml is not a "
                                "planning episode's config; ocgp view shows planning episodes "
                                "(ocgp experiment plan or ocgp demo)") from None


def _episode_data(run: Path) -> dict[str, np.ndarray]:
    """``data.npz``, or the steps an interrupted run streamed to ``steps.jsonl``."""
    if (run / "data.npz").is_file() or (run / "data.npz").is_symlink():
        from ocgp.io.npz import read_npz

        data = read_npz(_own(run, "data.npz"), "the data of an ocgp run", "run the episode again")
    elif (run / "steps.jsonl").is_file() or (run / "steps.jsonl").is_symlink():
        from ocgp.io.steplog import read_steps

        data = read_steps(_own(run, "steps.jsonl"))
    else:
        raise InvalidInputError(f"{run} holds neither data.npz nor steps.jsonl: the episode "
                                "recorded no steps")
    missing = [k for k in _NEEDED if k not in data]
    if missing:
        raise InvalidInputError(f"{run}: the episode's data has no {missing[0]!r} (keys: "
                                f"{sorted(data)})")
    return data


def _maps(run: Path) -> tuple[np.ndarray, ...] | None:
    if not (run / "maps.npz").is_file() and not (run / "maps.npz").is_symlink():
        return None
    from ocgp.io.npz import read_npz

    stored = read_npz(_own(run, "maps.npz"), "the worst-case maps of an ocgp run",
                      "run the episode again")
    keys = ("X", "Y", "mean", "std")
    if any(k not in stored for k in keys):
        raise InvalidInputError(f"{run / 'maps.npz'} has keys {sorted(stored)}; expected "
                                f"{list(keys)}")
    return tuple(stored[k] for k in keys)


def _shapes(scene: Any) -> list[Any] | None:
    """Each object's shape (None: a bottle, drawn as its cylinder), or None when every object
    is a bottle (the recording of a bottle scene is as it always was)."""
    shapes = [s.shape for s in scene.specs]
    return shapes if any(s is not None for s in shapes) else None


def write_episode_rrd(run_dir: str | Path | RunDir) -> Path:
    """Write ``RUN/episode.rrd`` from the planning run directory ``run_dir`` and return its
    path (an existing recording is replaced).

    The file is recorded in the run's ``status.json`` as one of its own (so ``--overwrite``
    may remove it): through ``run_dir`` itself when it is the live :class:`RunDir` of the run
    being written, else by amending the finished run's status (its state is kept).

    Raises :class:`InvalidInputError` (one line naming the file) for a directory that is no
    planning run or holds no steps, and :class:`ocgp.errors.OcgpError` naming ``pip install
    'ocgp[rerun]'`` when rerun is not installed.
    """
    from ocgp.experiments.plan.outcome import episode_trace
    from ocgp.experiments.scene.catalog import episode_scene
    from ocgp.geometry import Workspace
    from ocgp.sim import SceneConfig
    from ocgp.viz.rerun_log import SceneSolids, import_rerun, log_episode

    live = run_dir if isinstance(run_dir, RunDir) else None
    run = live.path if live is not None else Path(str(run_dir))
    if not run.is_dir():
        raise InvalidInputError(f"run directory {str(run)!r} does not exist")
    import_rerun()  # before any work: say at once that it is missing
    cfg = _plan_config(run)
    data = _episode_data(run)
    scene = episode_scene(cfg, base=run)[0]  # a file scene: the run's own scene.toml
    trace = episode_trace(scene, data, cfg.safe.threshold_deg)
    defaults = SceneConfig(workspace=Workspace(*scene.workspace))
    table = defaults.table
    solids = SceneSolids(heights=np.array([s.height for s in scene.specs]),
                         ee_height=float(defaults.ee_height),
                         ee_radius=float(defaults.ee_radius),
                         table=(table.x_min, table.x_max, table.y_min, table.y_max),
                         shapes=_shapes(scene))
    if live is not None:
        live.claim(RECORDING)
    elif read_status(run) is not None:
        RunDir.amend(run).claim(RECORDING)
    return log_episode(trace, run / RECORDING, solids, tips_obs=data.get("tips_obs"),
                       maps=_maps(run), arm_links=data.get("arm_link_poses"),
                       name=f"{run.name} ({scene.name}, {cfg.planner})")
