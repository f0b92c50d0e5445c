"""The run directory every experiment writes: config, data, metrics, figures, report.

A run directory holds ``config.toml`` (the resolved config; ``--config`` of it reproduces
the run), ``data.npz`` (all observations), ``metrics.json``, figures (``*.png``, ``*.gif``)
and ``report.html``. Every file is written atomically (a temporary file in the same
directory, then :func:`os.replace`), so a crash mid-write never leaves a half-written file
and never touches what was already written; nothing here ever deletes a finished file.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import math
import os
import tempfile
import traceback
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np

from ocgp.errors import InvalidInputError, describe

__all__ = [
    "RunDir",
    "atomic_open",
    "atomic_write_bytes",
    "atomic_write_text",
    "to_jsonable",
]


def _current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "wb") -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path``; on success it replaces ``path`` atomically.

    If the body raises, the temporary file is removed and ``path`` (if it existed) is left
    untouched. ``mode`` is ``"wb"`` or ``"w"`` (UTF-8 text).
    """
    if mode not in ("wb", "w"):
        raise InvalidInputError(f"mode is {mode!r}; expected 'wb' or 'w'")
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **({"encoding": "utf-8"} if mode == "w" else {})) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and return the path."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically and return the path."""
    with atomic_open(path, "w") as fh:
        fh.write(text)
    return Path(path)


def to_jsonable(value: Any) -> Any:
    """Plain JSON data from metrics: numpy scalars/arrays to Python numbers/lists, tuples to
    lists, paths to strings, and NaN/inf to ``None`` (JSON has no NaN; ``null`` reads as
    "not available")."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise InvalidInputError(
        f"metric value {describe(value)} cannot be written to JSON; "
        "expected numbers, strings, bools, None, lists or dicts"
    )


class RunDir:
    """A run directory: create it, then write its files atomically.

    ``RunDir(path)`` creates ``path`` (and parents). It refuses an existing non-empty
    directory unless ``overwrite=True`` -- and even then deletes nothing: files are replaced
    one by one as the new run writes them. Used as a context manager, an exception escaping
    the block is recorded in ``error.txt`` (and re-raised) so a failed run still explains
    itself next to whatever it had written.

    Example::

        with RunDir("runs/planning-seed0") as run:
            run.write_config(cfg)
            run.save_arrays(ee_xy=ee_xy, tips=tips)
            run.save_figure(fig, "maps.png")
            run.write_metrics({"success": True, "max_tip_deg": 12.3})
    """

    def __init__(self, path: str | Path, overwrite: bool = False) -> None:
        self.path = Path(path)
        self.started = _dt.datetime.now().astimezone()
        if self.path.exists() and not self.path.is_dir():
            raise InvalidInputError(
                f"run directory '{self.path}' exists and is a file, not a directory; "
                "choose another output path"
            )
        if self.path.is_dir() and any(self.path.iterdir()) and not overwrite:
            raise InvalidInputError(
                f"run directory '{self.path}' already exists and is not empty; choose another "
                "output path or pass overwrite=True (CLI: --overwrite) to replace its files"
            )
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InvalidInputError(
                f"cannot create run directory '{self.path}': {exc.strerror or exc}"
            ) from exc
        self._metrics: dict[str, Any] = {}

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r})"

    def __enter__(self) -> RunDir:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc is not None and not isinstance(exc, (KeyboardInterrupt, SystemExit)):
            with contextlib.suppress(Exception):
                text = "".join(traceback.format_exception(exc_type, exc, tb))
                self.write_text("error.txt", f"run failed at {_now()}\n\n{text}")

    # -- paths ----------------------------------------------------------------------------

    def file(self, name: str | Path) -> Path:
        """The path of ``name`` inside the run directory (sub-folders are created); a name
        that would leave the directory (absolute, or with ``..``) is an error."""
        rel = Path(name)
        if rel.is_absolute() or ".." in rel.parts or not rel.parts:
            raise InvalidInputError(
                f"file name {str(name)!r} must be a relative path inside the run directory"
            )
        target = self.path / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        return target

    def files(self) -> list[str]:
        """Relative names of the finished files in the run directory, sorted."""
        return sorted(
            p.relative_to(self.path).as_posix()
            for p in self.path.rglob("*")
            if p.is_file() and not p.name.startswith(".")
        )

    # -- writers --------------------------------------------------------------------------

    def write_text(self, name: str | Path, text: str) -> Path:
        """Write UTF-8 text atomically; returns the file's path."""
        return atomic_write_text(self.file(name), text)

    def write_bytes(self, name: str | Path, data: bytes) -> Path:
        """Write bytes atomically; returns the file's path."""
        return atomic_write_bytes(self.file(name), data)

    def write_config(self, cfg: Any, name: str = "config.toml") -> Path:
        """Write the resolved config: a dataclass instance (as TOML via
        :func:`ocgp.experiments.config.config_to_toml`) or ready TOML text."""
        if isinstance(cfg, str):
            text = cfg
        else:
            from ocgp.experiments.config import config_to_toml

            text = config_to_toml(
                cfg,
                header=f"resolved config of {type(cfg).__name__}, written {_now()}\n"
                "reproduce the run with: --config this-file",
            )
        return self.write_text(name, text)

    def write_metrics(
        self, metrics: Mapping[str, Any], name: str = "metrics.json", merge: bool = True
    ) -> Path:
        """Write metrics as JSON (NaN/inf as ``null``). With ``merge`` (the default) the new
        keys are added to those written before by this RunDir, so a run can write its
        metrics step by step and a later failure keeps the earlier ones."""
        data = to_jsonable(dict(metrics))
        if merge:
            self._metrics.update(data)
            data = self._metrics
        else:
            self._metrics = dict(data)
        text = json.dumps(data, indent=2, allow_nan=False, ensure_ascii=False) + "\n"
        return self.write_text(name, text)

    @property
    def metrics(self) -> dict[str, Any]:
        """The metrics written so far by this RunDir (JSON-ready copy)."""
        return json.loads(json.dumps(self._metrics))

    def save_arrays(self, name: str = "data.npz", /, **arrays: Any) -> Path:
        """Save named arrays with :func:`numpy.savez_compressed`, atomically.

        Object arrays are refused (they would need pickle to read back)."""
        if not arrays:
            raise InvalidInputError("save_arrays needs at least one named array")
        checked: dict[str, np.ndarray] = {}
        for key, value in arrays.items():
            arr = np.asarray(value)
            if arr.dtype == object:
                raise InvalidInputError(
                    f"array '{key}' has dtype object ({describe(value)}); expected numbers, "
                    "bools or strings of one shape"
                )
            checked[key] = arr
        target = self.file(name)
        if target.suffix != ".npz":
            raise InvalidInputError(f"array file name {name!r} must end in .npz")
        with atomic_open(target, "wb") as fh:
            np.savez_compressed(fh, **checked)  # type: ignore[arg-type]
        return target

    def save_figure(self, fig: Any, name: str, dpi: int = 120, close: bool = True) -> Path:
        """Save a matplotlib figure atomically (format from the suffix, e.g. ``.png``); with
        ``close`` the figure is released from pyplot if pyplot holds it."""
        target = self.file(name)
        fmt = target.suffix.lstrip(".").lower() or "png"
        try:
            with atomic_open(target, "wb") as fh:
                fig.savefig(fh, format=fmt, dpi=dpi)
        finally:
            if close:
                _close_figure(fig)
        return target

    def write_report(self, title: str, **kwargs: Any) -> Path:
        """:func:`ocgp.viz.report.write_report` into this directory, with the run's start
        time in the header and ``config.toml`` as the config text if it was written."""
        from ocgp.viz.report import write_report

        if "config_text" not in kwargs:
            cfg = self.path / "config.toml"
            kwargs["config_text"] = cfg.read_text(encoding="utf-8") if cfg.exists() else ""
        kwargs.setdefault("metrics", self._metrics)
        info = dict(kwargs.pop("info", None) or {})
        info.setdefault("started", self.started.strftime("%Y-%m-%d %H:%M:%S %Z"))
        return write_report(self.path, title, info=info, **kwargs)


def _close_figure(fig: Any) -> None:
    """Release ``fig`` from pyplot's registry if it is there (figures made with
    ``matplotlib.figure.Figure`` directly are not, and are freed by garbage collection)."""
    import sys

    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        with contextlib.suppress(Exception):
            plt.close(fig)


def _now() -> str:
    return _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M:%S %Z")
