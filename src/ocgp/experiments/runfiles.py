"""The two run-directory files that need more than the io layer: the resolved config (TOML
from the config engine) and ``report.html`` (drawn by :mod:`ocgp.viz.report`).

:class:`ocgp.io.rundir.RunDir` writes bytes and text; it knows neither the config classes nor
the report's layout, so the experiments combine them here.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from ocgp.io.config import config_to_toml
from ocgp.io.rundir import RunDir
from ocgp.io.status import now_iso
from ocgp.io.versions import describe_versions, runtime_versions

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = ["config_class_of", "config_text", "figures_done", "figures_pending", "write_config",
           "write_report"]


def config_class_of(run: Path, name: str = "config.toml") -> str | None:
    """The config class whose resolved config the run's ``config.toml`` is, from its first
    line (``# resolved config of PlanConfig, ...``, as :func:`write_config` writes it); ``None``
    when the file is missing, not the run's own or has no such line."""
    import re

    from ocgp.io.embed import EmbedRefused, read_run_text

    try:
        first = read_run_text(run, name).split("\n", 1)[0]
    except EmbedRefused:
        return None
    found = re.match(r"#\s*resolved config of (\w+)", first)
    return found.group(1) if found else None


def config_text(run: Path, name: str = "config.toml") -> str:
    """The run's ``config.toml`` as the report shows it: its text, ``""`` when there is none,
    or a one-line note when it is not the run's own file (a link, not a regular file, too
    large: :func:`ocgp.io.embed.read_run_text`)."""
    from ocgp.io.embed import EmbedRefused, read_run_text

    if not (run / name).exists() and not (run / name).is_symlink():
        return ""
    try:
        return read_run_text(run, name)
    except EmbedRefused as exc:
        return f"# not shown: {exc}\n"


def write_config(rundir: RunDir, cfg: DataclassInstance, name: str = "config.toml") -> Path:
    """Write ``cfg`` (an instance of a config class, :mod:`ocgp.io.config`) as the run's
    resolved ``config.toml``: ``--config`` of it reproduces the run."""
    text = config_to_toml(cfg, header=f"resolved config of {type(cfg).__name__}, written "
                          f"{now_iso()}\nreproduce the run with: --config this-file")
    return rundir.write_config(text, name)


def write_report(rundir: RunDir, title: str, **kwargs: Any) -> Path:
    """:func:`ocgp.viz.report.write_report` into ``rundir``, with the run's start time in the
    header, its ``config.toml`` as the config text and its metrics unless given."""
    if "config_text" not in kwargs:
        kwargs["config_text"] = config_text(rundir.path)
    kwargs.setdefault("metrics", rundir.metrics)
    info = dict(kwargs.pop("info", None) or {})
    info.setdefault("started", rundir.started.strftime("%Y-%m-%d %H:%M:%S %Z"))
    info.setdefault("versions", describe_versions(runtime_versions()))
    from ocgp.viz.report import write_report as _write_html  # matplotlib only when drawing

    rundir.claim(kwargs.get("name", "report.html"))
    return _write_html(rundir.path, title, info=info, **kwargs)


def figures_pending(metrics: dict[str, Any], enabled: bool) -> None:
    """Mark ``metrics["figures"]`` before a run's figures are drawn: ``pending``, or ``off``
    when the run draws none (so that a run killed while drawing says so in its metrics)."""
    metrics["figures"] = "pending" if enabled else "off"


def figures_done(metrics: dict[str, Any], errors: list[str]) -> None:
    """Mark ``metrics["figures"]`` after drawing: ``written``, or ``failed`` with each
    figure's error joined into ``figures_error`` (a figure that fails loses no data)."""
    metrics["figures"] = "failed" if errors else "written"
    if errors:
        metrics["figures_error"] = "; ".join(errors)
