"""A self-contained ``report.html`` for a run directory.

The report opens straight from disk in a browser, with no server: images are embedded as
base64 data URIs, the style is inline, and the run's other files are linked relatively. It
shows a header (run time, seed, ...), the metrics as tables, one section per figure with a
sentence on how to read it, and the resolved config. All text is HTML-escaped. Only the
run's own files are embedded: a figure that is a symbolic link, not a regular file, outside
the run directory or too large is a one-line note instead (:mod:`ocgp.io.embed`).
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ocgp.errors import InvalidInputError, describe
from ocgp.io.embed import is_own_file
from ocgp.io.limits import CONFIG_BYTES, read_text

__all__ = ["format_value", "reproduce_command", "write_report"]

Section = tuple[str, "str | Path | Sequence[str | Path] | None", str]

_MIME = {
    ".png": "image/png",
    ".gif": "image/gif",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
    ".svg": "image/svg+xml",
    ".webp": "image/webp",
}

MAX_REPORT_IMAGE_BYTES = 96 * 1024 * 1024
"""The most image bytes one report embeds, all figures together (each one at most
:data:`ocgp.io.embed.MAX_IMAGE_BYTES`); a figure past it is a note in its place."""

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2rem auto;
       max-width: 1200px; padding: 0 1rem; color: #222; line-height: 1.4; }
h1 { font-size: 1.6rem; margin-bottom: .2rem; }
h2 { font-size: 1.2rem; margin-top: 2rem; border-bottom: 1px solid #ddd; }
h3 { font-size: 1rem; margin: 1rem 0 .3rem; }
.header { color: #555; font-size: .9rem; }
.header span { margin-right: 1.5rem; }
table { border-collapse: collapse; margin: .3rem 0 1rem; font-size: .9rem; }
th, td { border: 1px solid #ddd; padding: .25rem .6rem; text-align: left; }
th { background: #f4f4f4; }
td.num { text-align: right; font-variant-numeric: tabular-nums; font-family: ui-monospace,
         monospace; }
figure { margin: .5rem 0 1.5rem; }
figure img { max-width: 100%; height: auto; border: 1px solid #eee; margin: .2rem 0; }
figcaption { color: #444; font-size: .92rem; }
pre { background: #f7f7f7; border: 1px solid #e3e3e3; padding: .8rem; overflow-x: auto;
      font-size: .85rem; }
.missing { color: #a00; }
.files a { margin-right: 1rem; }
"""


def format_value(value: Any) -> str:
    """A metric value as short text: floats to 4 significant digits (scientific when very
    large or small), NaN/None as 'n/a', short lists inline, long lists summarised."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if hasattr(value, "item") and hasattr(value, "dtype") and getattr(value, "ndim", 1) == 0:
        value = value.item()
    if isinstance(value, int):
        return f"{value:,}" if abs(value) >= 10_000 else str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        if value == 0:
            return "0"
        if 1e-3 <= abs(value) < 1e5:
            return f"{value:.4g}"
        return f"{value:.3e}"
    if isinstance(value, (list, tuple)) or (hasattr(value, "tolist") and hasattr(value, "ndim")):
        items = list(value.tolist() if hasattr(value, "tolist") else value)
        if len(items) <= 6 and all(not isinstance(v, (list, tuple, Mapping)) for v in items):
            return "[" + ", ".join(format_value(v) for v in items) + "]"
        shown = ", ".join(format_value(v) for v in items[:3])
        return f"[{shown}, ...] ({len(items)} values)"
    return str(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _cell(value: Any) -> str:
    cls = ' class="num"' if _is_number(value) or value is None else ""
    return f"<td{cls}>{html.escape(format_value(value))}</td>"


def _flatten(data: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    rows: list[tuple[str, Any]] = []
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            rows.extend(_flatten(value, name + "."))
        else:
            rows.append((name, value))
    return rows


def _key_value_table(rows: list[tuple[str, Any]]) -> str:
    body = "".join(f"<tr><th>{html.escape(str(k))}</th>{_cell(v)}</tr>" for k, v in rows)
    return f"<table>{body}</table>"


def _matrix_table(data: Mapping[str, Mapping[str, Any]]) -> str:
    """Rows are the outer keys (e.g. models), columns the union of inner keys (metrics)."""
    columns: list[str] = []
    for inner in data.values():
        for key in inner:
            if key not in columns:
                columns.append(key)
    head = "<tr><th></th>" + "".join(f"<th>{html.escape(str(c))}</th>" for c in columns)
    rows = []
    for name, inner in data.items():
        cells = "".join(_cell(inner.get(c)) if c in inner else "<td></td>" for c in columns)
        rows.append(f"<tr><th>{html.escape(str(name))}</th>{cells}</tr>")
    return f"<table>{head}</tr>{''.join(rows)}</table>"


def _is_matrix(value: Mapping[str, Any]) -> bool:
    return bool(value) and all(
        isinstance(v, Mapping) and v and not any(isinstance(x, Mapping) for x in v.values())
        for v in value.values()
    )


def _metrics_html(metrics: Mapping[str, Any]) -> str:
    """Top-level scalars in one table; each nested dict a titled table (a dict of flat
    dicts, such as metrics per model, becomes a models x metrics grid)."""
    if not metrics:
        return "<p>No metrics were recorded.</p>"
    parts = []
    scalars = [(k, v) for k, v in metrics.items() if not isinstance(v, Mapping)]
    if scalars:
        parts.append(_key_value_table(scalars))
    for key, value in metrics.items():
        if not isinstance(value, Mapping):
            continue
        parts.append(f"<h3>{html.escape(str(key))}</h3>")
        if _is_matrix(value):
            parts.append(_matrix_table(value))
        else:
            parts.append(_key_value_table(_flatten(value)) if value else "<p>(empty)</p>")
    return "".join(parts)


def _image_html(run_dir: Path, rel: str | Path, budget: list[int]) -> str:
    """An ``<img>`` of the run's own image file ``rel``, or a one-line note in its place: a
    link, a file that is not regular, outside ``run_dir`` or larger than the caps is never
    read (:func:`ocgp.io.embed.read_run_file`). ``budget`` holds the bytes the report may
    still embed; the image's size is taken from it."""
    from ocgp.io.embed import MAX_IMAGE_BYTES, EmbedRefused, read_run_file

    rel_text = str(rel)
    path = Path(rel)
    if path.is_absolute():  # accepted only as a path inside the run directory
        try:
            path = path.relative_to(run_dir)
        except ValueError:
            pass
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        return (
            f'<p class="missing">cannot embed {html.escape(rel_text)}: unknown image type '
            f"(expected one of {', '.join(sorted(_MIME))})</p>"
        )
    if not (run_dir / path).exists() and not (run_dir / path).is_symlink():
        return f'<p class="missing">image {html.escape(rel_text)} is missing</p>'
    try:
        data = read_run_file(run_dir, path, min(MAX_IMAGE_BYTES, budget[0]))
    except EmbedRefused as exc:
        return f'<p class="missing">not embedded: {html.escape(str(exc))}</p>'
    budget[0] -= len(data)
    encoded = base64.b64encode(data).decode("ascii")
    alt = html.escape(Path(rel_text).name, quote=True)
    return f'<img src="data:{mime};base64,{encoded}" alt="{alt}">'


def _section_html(run_dir: Path, index: int, section: Any, budget: list[int]) -> str:
    if not isinstance(section, Sequence) or isinstance(section, str) or len(section) != 3:
        raise InvalidInputError(
            f"sections[{index}] is {describe(section)}; expected (heading, image path or list "
            "of paths or None, caption)"
        )
    heading, images, caption = section
    if images is None:
        paths: list[str | Path] = []
    elif isinstance(images, (str, Path)):
        paths = [images]
    else:
        paths = list(images)
    imgs = "".join(_image_html(run_dir, p, budget) for p in paths)
    return (
        f"<section><h2>{html.escape(str(heading))}</h2><figure>{imgs}"
        f"<figcaption>{html.escape(str(caption))}</figcaption></figure></section>"
    )


def _format_duration(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, sec = divmod(seconds, 60)
    if minutes < 60:
        return f"{int(minutes)} min {sec:.0f} s"
    hours, minutes = divmod(minutes, 60)
    return f"{int(hours)} h {int(minutes)} min"


COMMAND_OF_CONFIG = {
    "PlanConfig": "ocgp experiment plan",
    "SweepConfig": "ocgp experiment plan-sweep",
    "SingleObjectConfig": "ocgp experiment single",
    "MultiObjectConfig": "ocgp experiment multi",
}
"""The command that takes each config class's ``config.toml`` (named in its header line,
``# resolved config of PlanConfig, ...``). The demo writes a PlanConfig: ``ocgp experiment
plan --config`` of it reruns the demo's episode."""


def reproduce_command(run_dir: str | Path, command: str | None = None) -> str:
    """The command that reruns the run in ``run_dir`` from its resolved ``config.toml`` into a
    new directory, e.g. ``ocgp experiment plan --config runs/x/config.toml --out NEW_DIR``.

    The experiment is the one whose config class the ``config.toml`` header names (a sweep's
    episodes record the sweep's command line, but their config is a PlanConfig); else the
    sub-command of ``command`` (default: the command line ``status.json`` recorded), the words
    before its first option; else ``ocgp experiment plan``.
    """
    import re
    import shlex

    run = Path(run_dir)
    head = ""
    try:  # through io.limits: a FIFO or device named config.toml cannot hang the report
        first = read_text(run / "config.toml", "config file", CONFIG_BYTES).split("\n", 1)[0]
        found = re.match(r"#\s*resolved config of (\w+)", first)
        head = COMMAND_OF_CONFIG.get(found.group(1), "") if found else ""
    except InvalidInputError:
        pass
    if not head:
        if command is None:
            from ocgp.io.status import read_status

            try:
                status = read_status(run)
            except InvalidInputError:
                status = None
            command = str((status or {}).get("command") or "")
        try:
            words = shlex.split(command)
        except ValueError:
            words = []
        sub: list[str] = []
        for word in words:
            if word.startswith("-"):
                break
            sub.append(word)
        head = " ".join(sub) if len(sub) >= 2 and sub[0] == "ocgp" else "ocgp experiment plan"
    return f"{head} --config {shlex.quote(str(run / 'config.toml'))} --out NEW_DIR"


def write_report(
    run_dir: str | Path,
    title: str,
    config_text: str,
    metrics: Mapping[str, Any],
    sections: Sequence[Section],
    *,
    seed: int | None = None,
    run_time_s: float | None = None,
    info: Mapping[str, Any] | None = None,
    summary: str | None = None,
    notices: Sequence[str] = (),
    name: str = "report.html",
    reproduce: str | None = None,
) -> Path:
    """Write ``run_dir/report.html``, self-contained, and return its path.

    Args:
        run_dir: the run directory; image paths are relative to it.
        title: page title.
        config_text: the resolved config (TOML text), shown verbatim.
        metrics: possibly nested dict of metric values; see :func:`format_value`.
        sections: ``(heading, image path | list of paths | None, caption)`` per figure; the
            caption is one sentence on how to read the figure. PNG, GIF, JPEG and SVG images
            are embedded when they are the run's own regular files (no symbolic link, inside
            ``run_dir``, within the size caps); a missing or refused image is a one-line
            note in its place instead of a failure.
        seed, run_time_s, info: shown in the header (``info`` as ``key: value`` items).
        summary: optional paragraph under the header.
        notices: warnings shown in red under the header (an interrupted run, a figure that
            could not be drawn), one item each.
        reproduce: the command that reruns this run from its ``config.toml`` (default:
            :func:`reproduce_command` of the run's recorded command line).
    """
    run_path = Path(run_dir)
    if not run_path.is_dir():
        raise InvalidInputError(f"run_dir '{run_path}' is not a directory")
    if not isinstance(metrics, Mapping):
        raise InvalidInputError(f"metrics is {describe(metrics)}; expected a dict")
    header_items: list[tuple[str, str]] = [
        ("written", _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M:%S %Z"))
    ]
    if seed is not None:
        header_items.append(("seed", str(seed)))
    if run_time_s is not None:
        header_items.append(("run time", _format_duration(float(run_time_s))))
    for key, value in (info or {}).items():
        header_items.append((str(key), format_value(value)))
    header = "".join(
        f"<span><b>{html.escape(k)}:</b> {html.escape(v)}</span>" for k, v in header_items
    )
    budget = [MAX_REPORT_IMAGE_BYTES]
    section_html = "".join(_section_html(run_path, i, s, budget)
                           for i, s in enumerate(sections))
    files = sorted(  # the run's own files only: no link is offered as one of them
        p.name
        for p in run_path.iterdir()
        if not p.name.startswith(".") and p.name != name and is_own_file(run_path, p.name)
    )
    file_links = "".join(
        f'<a href="{html.escape(f, quote=True)}">{html.escape(f)}</a>' for f in files
    )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f'<div class="header">{header}</div>',
        f"<p>{html.escape(summary)}</p>" if summary else "",
        ('<ul class="missing">' + "".join(f"<li>{html.escape(str(n))}</li>" for n in notices)
         + "</ul>") if notices else "",
        "<h2>Metrics</h2>",
        _metrics_html(metrics),
        section_html,
        "<h2>Configuration</h2>",
        "<p>The resolved configuration (<code>config.toml</code>); reproduce this run into "
        f"a new directory with:</p><pre>{html.escape(reproduce or reproduce_command(run_path))}"
        "</pre>",
        f"<pre>{html.escape(config_text)}</pre>",
        f'<h2>Files</h2><p class="files">{file_links}</p>' if files else "",
        "</body></html>",
    ]
    from ocgp.io.atomic import atomic_write_text

    return atomic_write_text(run_path / name, "\n".join(p for p in parts if p) + "\n")
