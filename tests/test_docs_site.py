"""The docs site builds as ``make docs`` builds it: strict (a warning, a broken link or a
tutorial that raises fails it), every tutorial executed with its figures on the page, the API
reference generated for every public package; and the strictness itself is pinned on a small
site of its own (a raising tutorial, a broken link)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MKDOCS = [sys.executable, "-m", "mkdocs", "build", "--strict"]
TUTORIALS = ("own_robot_log", "frames", "own_scene", "gym_policy", "long_interaction",
             "perception_noise")
API = {"ocgp": ["ocgp.errors.OcgpError", "ocgp.errors.InvalidInputError",
                "ocgp.experiments.gym_registration.register_envs"],
       "geometry": ["ocgp.geometry.check_pose", "ocgp.geometry.to_object_frame",
                    "ocgp.geometry.rest_pose", "ocgp.geometry.Box", "ocgp.geometry.Outcome"],
       "world": ["ocgp.world.Observation", "ocgp.world.sim_world.SimWorld",
                 "ocgp.world.perception.PerceptionConfig",
                 "ocgp.world.tracking.StaticTracker"],
       "experiments": ["ocgp.experiments.plan.config.PlanConfig",
                       "ocgp.experiments.plan.episode.run_episode",
                       "ocgp.experiments.scene.io.read_scene_file",
                       "ocgp.experiments.registry.Registry"],
       "gp": ["ocgp.gp.OnlineGP", "ocgp.gp.SparseOnlineGP", "ocgp.gp.make_kernel"],
       "models": ["ocgp.models.ObjectCentricModel", "ocgp.models.MultiObjectModel",
                  "ocgp.models.ObjectCentricModel.predict_outcome",
                  "ocgp.models.MultiObjectModel.observe_step"],
       "planning": ["ocgp.planning.SafePlanner", "ocgp.planning.SafePlannerConfig"],
       "sim": ["ocgp.sim.TabletopPushEnv", "ocgp.sim.ObjectSpec"],
       "sklearn": ["ocgp.sklearn.OnlineGPRegressor"],
       "robotlog": ["ocgp.robotlog.read_log", "ocgp.robotlog.fit_model", "ocgp.robotlog.RobotLog"]}

pytestmark = pytest.mark.slow


def _build(project: Path, site: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg", "NO_MKDOCS_2_WARNING": "1",
           "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.run([*MKDOCS, "-d", str(site)], cwd=project, env=env, text=True,
                          capture_output=True, timeout=900)


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("docs") / "site"
    done = _build(ROOT, out)
    assert done.returncode == 0, done.stderr[-4000:]
    return out


def test_every_page_of_docs_is_in_the_site(site: Path) -> None:
    pages = sorted(p.relative_to(ROOT / "docs") for p in (ROOT / "docs").rglob("*.md")
                   if "_ext" not in p.parts)
    assert len(pages) >= 11 + 6 + 11
    for page in pages:  # page.html, not page/index.html: the folder opens without a server
        assert (site / page.with_suffix(".html")).is_file(), page


@pytest.mark.parametrize("name", TUTORIALS)
def test_every_tutorial_ran_and_shows_its_figures(site: Path, name: str) -> None:
    html = (site / "tutorials" / f"{name}.html").read_text(encoding="utf-8")
    assert html.count('src="data:image/png;base64,') >= 1
    assert "Traceback" not in html  # what markdown-exec would show of a block that raised


@pytest.mark.parametrize("page", sorted(API))
def test_the_api_reference_documents_the_exports(site: Path, page: str) -> None:
    html = (site / "api" / f"{page}.html").read_text(encoding="utf-8")
    for identifier in API[page]:
        assert f'id="{identifier}"' in html, identifier
    # the docstrings' Sphinx roles became links or code, not literal ":class:`...`"
    assert not re.search(r":(class|func|meth|mod|attr|data):`", html)


def test_every_key_of_a_planning_episode_is_listed(site: Path) -> None:
    from ocgp.experiments.plan.config import PlanConfig
    from ocgp.io.config_help import config_help

    html = (site / "api" / "experiments.html").read_text(encoding="utf-8")
    keys = [key for key, *_ in config_help(PlanConfig)]
    assert {"scene_file", "perception.pose_noise_m", "gp.input_noise", "safe.beta"} <= set(keys)
    for key in keys:
        assert f"<code>{key}</code>" in html, key


def test_a_summary_paragraph_becomes_one_line_and_anything_else_stays() -> None:
    """The summary tables show a docstring's first line: the extension makes its first
    paragraph one line, where that paragraph is prose (docs/_ext/sphinx_roles.py)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("sphinx_roles",
                                                  ROOT / "docs" / "_ext" / "sphinx_roles.py")
    assert spec is not None and spec.loader is not None
    roles = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(roles)
    join = roles._join_first_paragraph
    assert join("Matern 3/2. Once-\ndifferentiable\npaths.\n\nArgs:\n    x: the input") == \
        "Matern 3/2. Once-differentiable paths.\n\nArgs:\n    x: the input"
    for kept in ("One line.\n\nMore.", "Kinds:\n* a\n* b", "Summary\nArgs:\n    x: y",
                 "Example::\n\n    code", "Rows\n| a | b |"):
        assert join(kept) == kept


def test_a_failing_tutorial_or_a_broken_link_fails_the_build(tmp_path: Path) -> None:
    project = tmp_path / "project"
    (project / "docs").mkdir(parents=True)
    (project / "mkdocs.yml").write_text(textwrap.dedent("""\
        site_name: t
        use_directory_urls: false
        plugins: [markdown-exec]
        markdown_extensions: [pymdownx.superfences]
        nav: [index.md]
        """))
    page = project / "docs" / "index.md"
    page.write_text('# t\n\n```python exec="on"\nprint(1 + 1)\n```\n')
    assert _build(project, tmp_path / "ok").returncode == 0
    page.write_text('# t\n\n```python exec="on"\nraise RuntimeError("tutorial broke")\n```\n')
    failed = _build(project, tmp_path / "raise")
    assert failed.returncode != 0 and "tutorial broke" in failed.stderr
    page.write_text("# t\n\nsee [a page](missing.md)\n")
    failed = _build(project, tmp_path / "link")
    assert failed.returncode != 0 and "missing.md" in failed.stderr
