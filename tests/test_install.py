"""What a new user installs: the wheel and sdist carry the package data, the wheel installed
from the lock runs the demo, the light core runs the README's GP and model quickstarts with no
MuJoCo, matplotlib or mink, and the README's install section installs what it says.

Each venv is made by uv (``requirements/dev.txt`` installs it with ``make install``) with the
lock as constraints, so every package has the locked version; the wheels come from uv's cache,
which ``make install`` filled, but uv may ask the index whether its pages are current, and the
README's ``pip install .`` builds in an isolated environment: the package index must be reachable.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "dev.txt"
README = ROOT / "README.md"
QUICKSTART = ROOT / "docs" / "quickstart.md"  # the README's Python API section, moved
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "src")
PACKAGE_DATA = ("ocgp/py.typed", "ocgp/sim/assets/table.xml")
NOT_IN_THE_CORE = ("mujoco", "matplotlib", "mink", "gymnasium", "sklearn")

pytestmark = pytest.mark.slow


def _uv() -> str:
    """The uv the lock installed beside this interpreter (``make install`` puts it there)."""
    found = Path(sys.executable).with_name("uv")
    assert found.exists(), f"uv is not installed beside {sys.executable}; run make install"
    return str(found)


def _run(*argv: str | Path, cwd: Path | None = None, timeout: float = 600,
         check: bool = True) -> subprocess.CompletedProcess[str]:
    done = subprocess.run([str(a) for a in argv], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, check=False)
    if check:
        assert done.returncode == 0, f"{argv}: {done.stdout[-2000:]}\n{done.stderr[-2000:]}"
    return done


def _venv(path: Path, *requirements: str | Path) -> Path:
    """A fresh venv at ``path`` with ``requirements`` installed under the lock's versions; its
    ``bin`` folder."""
    _run(_uv(), "venv", "--quiet", "--python", sys.executable, path)
    python = path / "bin" / "python"
    _run(_uv(), "pip", "install", "--quiet", "--python", python, "-c", LOCK, *requirements)
    return path / "bin"


@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of what a clone holds for building (so that builds leave the checkout alone)."""
    copy = tmp_path_factory.mktemp("tree")
    for name in SOURCES:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, copy / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy2(source, copy / name)
    return copy


@pytest.fixture(scope="module")
def dist(tree: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``python -m build`` of the copy: a wheel and an sdist (the wheel built from the sdist,
    as build does), without network (setuptools comes from the lock)."""
    out = tmp_path_factory.mktemp("dist")
    _run(sys.executable, "-m", "build", "--no-isolation", "--outdir", out, tree)
    return out


def _wheel(dist: Path) -> Path:
    (wheel,) = dist.glob("ocgp-*.whl")
    return wheel


def test_the_wheel_and_the_sdist_carry_the_package_data(dist: Path) -> None:
    names = set(zipfile.ZipFile(_wheel(dist)).namelist())
    assert set(PACKAGE_DATA) <= names
    assert "ocgp/cli/app.py" in names and not any(n.startswith("tests/") for n in names)
    (sdist,) = dist.glob("ocgp-*.tar.gz")
    with tarfile.open(sdist) as tar:
        members = {m.name.split("/", 1)[1] for m in tar.getmembers() if "/" in m.name}
    assert {f"src/{name}" for name in PACKAGE_DATA} <= members
    assert {"pyproject.toml", "README.md", "LICENSE"} <= members


def test_the_wheel_installed_from_the_lock_runs_the_demo(dist: Path, tmp_path: Path) -> None:
    bin_dir = _venv(tmp_path / "venv", f"{_wheel(dist)}[sim,arm,viz]")
    done = _run(bin_dir / "ocgp", "demo", "--quiet", "--out", tmp_path / "demo",
                "--set", "figures=false", "--set", "safe.max_steps=25", cwd=tmp_path)
    assert re.search(r"^steps: \d+", done.stdout, re.M), done.stdout
    status = (tmp_path / "demo" / "status.json").read_text()
    assert '"state": "complete"' in status and '"mujoco": ' in status


def _readme_block(heading: str, page: Path = README) -> str:
    """The first ```python block after ``heading`` in the README (or another page)."""
    text = page.read_text(encoding="utf-8")
    after = text[text.index(heading):]
    return re.search(r"```python\n(.*?)```", after, re.S).group(1)  # type: ignore[union-attr]


def test_the_core_alone_runs_the_readme_quickstarts(dist: Path, tmp_path: Path) -> None:
    bin_dir = _venv(tmp_path / "venv", str(_wheel(dist)))
    python = bin_dir / "python"
    for module in NOT_IN_THE_CORE:
        gone = _run(python, "-c", f"import {module}", check=False)
        assert gone.returncode != 0 and "No module named" in gone.stderr, module
    gp_block = _readme_block("## Python API quickstart", QUICKSTART)
    model_block = _readme_block("The object-centric models take poses")
    assert "OnlineGP" in gp_block and "MultiObjectModel" in model_block
    for code in (gp_block, model_block):
        script = tmp_path / "quickstart.py"
        script.write_text(code + "\nimport sys\n"
                          f"assert not set(sys.modules) & set({NOT_IN_THE_CORE!r})\n")
        _run(python, script, cwd=tmp_path)
    # What needs an extra says which, in one line, and writes no run directory.
    demo = _run(bin_dir / "ocgp", "demo", "--out", tmp_path / "demo", cwd=tmp_path,
                check=False)
    assert demo.returncode == 2 and not (tmp_path / "demo").exists()
    assert demo.stderr.strip().splitlines() == [
        "ocgp: error: a planning episode with robot='floating' needs the 'sim' extra "
        "(mujoco is not installed): pip install 'ocgp[sim]'"]
    sk = _run(python, "-c", "import ocgp.sklearn", check=False)
    assert "needs the 'sklearn' extra (scikit-learn is not installed)" in sk.stderr


def _install_commands() -> list[list[str]]:
    """The ``pip install`` lines of the README's Install section."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Install"):]
    section = section[:section.index("\n## ", 1)]
    lines = [line.split("#", 1)[0].strip() for block in
             re.findall(r"```bash\n(.*?)```", section, re.S) for line in block.splitlines()]
    return [line.split()[2:] for line in lines if line.startswith("pip install ")]


def test_the_readme_install_section_installs_what_it_says(tree: Path, tmp_path: Path) -> None:
    """Each ``pip install`` line of the section, run with uv's pip (from a copy of the
    repository's root, as the README says), brings the extras' modules and leaves the
    others out."""
    commands = _install_commands()
    assert len(commands) >= 3, commands
    expect = {"": ("numpy",), "sim": ("mujoco", "gymnasium"), "viz": ("matplotlib",),
              "arm": ("mink", "mujoco"), "sklearn": ("sklearn",),
              "all": ("mujoco", "mink", "matplotlib", "sklearn", "ray", "rerun", "rosbags")}
    for k, args in enumerate(commands):
        (target,) = [a.strip("'\"") for a in args if not a.startswith("-")]
        extras = re.findall(r"\[(.*)\]", target)
        wanted = {m for e in (extras[0].split(",") if extras else [""]) for m in expect[e]}
        venv = tmp_path / f"venv{k}"
        _run(_uv(), "venv", "--quiet", "--python", sys.executable, venv)
        _run(_uv(), "pip", "install", "--quiet", "--python", venv / "bin" / "python", "-c",
             LOCK, *[a.strip("'\"") for a in args], cwd=tree)
        code = f"import ocgp, {', '.join(sorted(wanted))}"
        _run(venv / "bin" / "python", "-c", code, cwd=tmp_path)
        if not extras:
            gone = _run(venv / "bin" / "python", "-c", "import mujoco", cwd=tmp_path,
                        check=False)
            assert gone.returncode != 0
