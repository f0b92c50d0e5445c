"""The run directory every experiment writes: config, data, metrics, figures, report.

A run directory holds ``status.json`` (state, times, command, version and the files the run
wrote; :mod:`ocgp.io.status`), ``config.toml`` (the resolved config; ``--config`` of it
reproduces the run), ``steps.jsonl`` (observations appended as the run goes,
:mod:`ocgp.io.steplog`), ``data.npz`` (all observations), ``metrics.json``, figures (``*.png``,
``*.gif``) and ``report.html``. Every file is written atomically (a temporary file in the same
directory, then :func:`os.replace`), so a crash mid-write never leaves a half-written file and
never touches what was already written. ``overwrite=True`` first removes the files that the
previous run there wrote (named in its ``status.json``) and refuses a directory holding
anything else.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import traceback
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from ocgp.errors import InvalidInputError, describe
from ocgp.io.atomic import (
    atomic_open,
    atomic_write_bytes,
    atomic_write_text,
    to_jsonable,
    write_npz,
)
from ocgp.io.limits import read_json
from ocgp.io.ownership import owned_files
from ocgp.io.status import STATUS_FILE, is_live, new_status, now_iso, read_status
from ocgp.io.steplog import StepLog
from ocgp.io.versions import runtime_versions

__all__ = ["RunDir"]


class RunDir:
    """A run directory: create it, then write its files atomically.

    ``RunDir(path)`` creates ``path`` (and parents) and writes ``status.json`` with state
    ``running``. It refuses an existing non-empty directory unless ``overwrite=True``, which
    first removes the previous run's files (those its ``status.json`` names, nested run
    directories included) and refuses, deleting nothing, if anything else is there or that run
    is still going. ``resume=True`` continues a run directory in place (a sweep's ``--resume``).

    Used as a context manager, leaving the block sets the state: ``complete``, ``failed`` (the
    exception is also recorded in ``error.txt`` and re-raised) or ``interrupted`` (Ctrl-C or a
    termination signal). :meth:`finish` does the same without a ``with`` block.

    Example::

        with RunDir("runs/planning-seed0") as run:
            run.write_config(toml_text)
            run.save_arrays(ee_xy=ee_xy, tips=tips)
            run.save_figure(fig, "maps.png")
            run.write_metrics({"success": True, "max_tip_deg": 12.3})
    """

    def __init__(self, path: str | Path, overwrite: bool = False, resume: bool = False) -> None:
        self.path = Path(path)
        self.started = _dt.datetime.now().astimezone()
        if self.path.exists() and not self.path.is_dir():
            raise InvalidInputError(
                f"run directory '{self.path}' exists and is a file, not a directory; "
                "choose another output path"
            )
        previous = self._previous_status() if self.path.is_dir() else None
        if resume:
            if previous is None:
                raise InvalidInputError(
                    f"cannot resume '{self.path}': it holds no status.json of an ocgp run")
            self._refuse_live(previous, "resume")
        elif self.path.is_dir() and any(self.path.iterdir()):
            if not overwrite:
                raise InvalidInputError(
                    f"run directory '{self.path}' already exists and is not empty; choose "
                    "another output path or pass overwrite=True (CLI: --overwrite) to replace "
                    "the previous run's files"
                )
            self._remove_previous_run()
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InvalidInputError(
                f"cannot create run directory '{self.path}': {exc.strerror or exc}"
            ) from exc
        self._metrics: dict[str, Any] = {}
        self._failed: dict[str, str] = {}
        self._amending = False
        self.status = new_status()
        if resume and previous is not None:
            self.status["files"] = list(previous.get("files", []))
            self.status["resumed"] = int(previous.get("resumed", 0)) + 1
            self.status["first_started"] = previous.get("first_started",
                                                      previous.get("started"))
            metrics = self.path / "metrics.json"
            if metrics.is_file():
                with contextlib.suppress(ValueError, OSError):
                    self._metrics = read_json(metrics, "metrics file")
        self._write_status()

    @classmethod
    def amend(cls, path: str | Path) -> RunDir:
        """An existing run directory, to add files to without changing its recorded state
        (``ocgp report RUN`` on an interrupted run keeps it ``interrupted``)."""
        run = cls.__new__(cls)
        run.path = Path(path)
        previous = read_status(run.path)
        if previous is None:
            raise InvalidInputError(f"'{run.path}' holds no status.json of an ocgp run")
        if previous.pop("stale", False):
            previous["error"] = previous.get("error") or (
                "the process ended without recording how (killed)")
        run.status = previous
        run.started = _dt.datetime.now().astimezone()
        run._metrics = {}
        run._failed = {}
        run._amending = True
        return run

    # -- status ---------------------------------------------------------------------------

    def _previous_status(self) -> dict[str, Any] | None:
        try:
            return read_status(self.path)
        except InvalidInputError as exc:
            raise InvalidInputError(f"run directory '{self.path}': {exc}") from None

    def _refuse_live(self, previous: dict[str, Any], what: str) -> None:
        if previous["state"] == "running" and previous.get("pid") != os.getpid() \
                and is_live(previous):
            raise InvalidInputError(
                f"cannot {what} '{self.path}': its run is still going (pid "
                f"{previous.get('pid')} on {previous.get('host')}, started "
                f"{previous.get('started')}); stop it first or choose another output path")

    def _remove_previous_run(self) -> None:
        """Delete the files the previous run wrote, after checking that nothing else is
        there; a foreign file means the directory is not ours to empty."""
        owned = owned_files(self.path)
        for rel in sorted(owned, key=lambda r: r.count("/"), reverse=True):
            with contextlib.suppress(FileNotFoundError):
                (self.path / rel).unlink()
        for sub in sorted((p for p in self.path.rglob("*") if p.is_dir()),
                          key=lambda p: len(p.parts), reverse=True):
            with contextlib.suppress(OSError):
                sub.rmdir()  # only empty folders go

    def _write_status(self) -> None:
        text = json.dumps(self.status, indent=2, ensure_ascii=False) + "\n"
        atomic_write_text(self.path / STATUS_FILE, text)

    def _register(self, name: str | Path) -> None:
        rel = Path(name).as_posix()
        if rel not in self.status["files"] and rel != STATUS_FILE:
            self.status["files"].append(rel)
            self._write_status()

    def finish(self, state: str, error: str | None = None) -> None:
        """Record how the run ended: ``complete``, ``failed`` or ``interrupted``."""
        if state not in ("complete", "failed", "interrupted"):
            raise InvalidInputError(f"state is {state!r}; expected complete, failed or "
                                    "interrupted")
        self.status.update(state=state, ended=now_iso(), error=error,
                           versions={**self.status.get("versions", {}), **runtime_versions()})
        self._keep_written()
        self._write_status()

    def _keep_written(self) -> None:
        """``files`` cut to the files that exist, and ``not_written`` naming each one that
        was begun but is not there, with why (a full disk, a figure that failed): the record
        claims nothing that is not on disk."""
        files = self.status.get("files", [])
        missing = [f for f in files if not (self.path / f).exists()]
        if missing:
            self.status["files"] = [f for f in files if f not in missing]
            self.status["not_written"] = {f: self._failed.get(f, "not written") for f in missing}

    @contextlib.contextmanager
    def _writing(self, name: str | Path) -> Iterator[None]:
        """Note why writing ``name`` failed, for ``not_written`` in status.json."""
        try:
            yield
        except Exception as exc:
            text = str(exc).splitlines()[0] if str(exc) else ""
            self._failed[Path(name).as_posix()] = f"{type(exc).__name__}: {text}".rstrip(": ")
            raise

    def note_versions(self, versions: Mapping[str, str]) -> None:
        """Add ``versions`` to what ``status.json`` records (the versions of libraries that
        the run uses in other processes); the end of the run adds this process's own."""
        self.status["versions"] = {**self.status.get("versions", {}), **versions}
        self._write_status()

    @property
    def state(self) -> str:
        """The state this run has recorded so far."""
        return str(self.status["state"])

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
        if self._amending:
            return
        with contextlib.suppress(Exception):
            if exc is None:
                if self.state == "running":
                    self.finish("complete")
            elif isinstance(exc, KeyboardInterrupt):
                self.finish("interrupted", f"{type(exc).__name__}: {exc}".rstrip(": "))
            elif isinstance(exc, SystemExit):
                self.finish("complete" if not exc.code else "failed", f"exit {exc.code}")
            else:
                text = "".join(traceback.format_exception(exc_type, exc, tb))
                self.write_text("error.txt", f"run failed at {_now()}\n\n{text}")
                line = str(exc).splitlines()[0] if str(exc) else ""
                self.finish("failed", f"{type(exc).__name__}: {line}".rstrip(": "))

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
        target = self.file(name)
        self._register(name)
        with self._writing(name):
            return atomic_write_text(target, text)

    def write_bytes(self, name: str | Path, data: bytes) -> Path:
        """Write bytes atomically; returns the file's path."""
        target = self.file(name)
        self._register(name)
        with self._writing(name):
            return atomic_write_bytes(target, data)

    def stream(self, name: str = "steps.jsonl") -> StepLog:
        """An append-only step log in the run directory (:class:`ocgp.io.steplog.StepLog`):
        each step reaches disk as it is recorded, so a killed run keeps its observations."""
        log = StepLog(self.file(name))
        self._register(name)  # after the file exists: status.json never names a missing one
        return log

    def claim(self, name: str | Path) -> Path:
        """The path of ``name``, recorded as written by this run: for files that a library
        writes itself (an animation), so that ``--overwrite`` later knows them as ours."""
        target = self.file(name)
        self._register(name)
        return target

    def write_config(self, text: str, name: str = "config.toml") -> Path:
        """Write the resolved config, as TOML text (the experiments render it, see
        :mod:`ocgp.experiments.runfiles`)."""
        if not isinstance(text, str):
            raise InvalidInputError(f"write_config takes TOML text; got {describe(text)}")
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
        """Save named arrays as a compressed ``.npz``, atomically and reproducibly.

        The archive is what :func:`numpy.savez_compressed` writes, except that every entry
        carries a fixed timestamp, so the same arrays give the same bytes (a run repeated
        from its seed and config gives a byte-identical ``data.npz``). Object arrays are
        refused (they would need pickle to read back)."""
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
        self._register(name)
        with self._writing(name), atomic_open(target, "wb") as fh:
            write_npz(fh, checked)
        return target

    def save_figure(self, fig: Any, name: str, dpi: int = 120, close: bool = True) -> Path:
        """Save a matplotlib figure atomically (format from the suffix, e.g. ``.png``); with
        ``close`` the figure is released from pyplot if pyplot holds it."""
        target = self.file(name)
        fmt = target.suffix.lstrip(".").lower() or "png"
        self._register(name)
        try:
            with self._writing(name), atomic_open(target, "wb") as fh:
                fig.savefig(fh, format=fmt, dpi=dpi)
        finally:
            if close:
                _close_figure(fig)
        return target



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
