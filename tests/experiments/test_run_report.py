"""``ocgp report RUN`` writes a page whose rerun command the ``ocgp`` parser accepts as
written (issue 14)."""

from __future__ import annotations

import re
import shlex
from html import unescape

from ocgp.cli.app import build_parser
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.plan.report import report_run
from ocgp.experiments.runfiles import write_config
from ocgp.io.rundir import RunDir


def test_report_page_names_a_command_the_cli_takes(tmp_path) -> None:
    with RunDir(tmp_path / "run") as run:
        write_config(run, PlanConfig(seed=4))
    done = report_run(run.path)
    page = unescape(done["report"].read_text(encoding="utf-8"))
    found = re.search(r"<pre>(ocgp [^<]+)</pre>", page)
    assert found, "the page names no ocgp command"
    command = found.group(1)
    cfg = shlex.quote(str(run.path / "config.toml"))
    assert command == f"ocgp experiment plan --config {cfg} --out NEW_DIR"
    words = [w.replace("NEW_DIR", str(tmp_path / "new")) for w in shlex.split(command)[1:]]
    args = build_parser().parse_args(words)
    assert args.config == run.path / "config.toml" and args.out == tmp_path / "new"
    from ocgp.cli.common import config

    assert config(PlanConfig, args, {"scene": args.scene, "planner": args.planner,
                                     "model": args.model}) == PlanConfig(seed=4)


def test_report_points_to_the_recording_when_there_is_one(tmp_path) -> None:
    with RunDir(tmp_path / "run") as run:
        write_config(run, PlanConfig(seed=4))
        run.claim("episode.rrd").write_bytes(b"recording")
    page = unescape(report_run(run.path)["report"].read_text(encoding="utf-8"))
    assert f"episode.rrd (open it with: ocgp view {run.path})" in page


def test_ocgp_report_run_embeds_no_file_from_outside_the_run(tmp_path) -> None:
    """Issue 21, item 2: a shared run directory whose figure, config or metrics were replaced
    by symbolic links leaks nothing into the report; each is a one-line note."""
    import base64
    import os

    with RunDir(tmp_path / "run") as run:
        write_config(run, PlanConfig(seed=4))
    secret = tmp_path / "secret.txt"
    secret.write_bytes(b"PRIVATE-KEY-MATERIAL")
    os.symlink(secret, run.path / "paths.png")
    os.symlink(secret, run.path / "metrics.json")
    (run.path / "config.toml").unlink()
    os.symlink(secret, run.path / "config.toml")
    done = report_run(run.path)
    page = done["report"].read_text(encoding="utf-8")
    assert "PRIVATE-KEY" not in page
    assert base64.b64encode(secret.read_bytes()).decode() not in page
    assert "not embedded: paths.png is a symbolic link" in unescape(page)
    assert "# not shown: config.toml is a symbolic link" in unescape(page)
    assert any("metrics.json not shown: metrics.json is a symbolic link" in n
               for n in done["notices"])
    assert any(n.startswith("figure not embedded: paths.png is a symbolic link")
               for n in done["notices"])
