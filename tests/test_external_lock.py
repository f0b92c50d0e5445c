"""requirements/external.txt, the lock of .venv-external (``make external``), still holds
what it must: every core dependency of pyproject.toml at a version the range allows, and the
pins of requirements/external.in. A core dependency added without ``make lock-external``
fails here, not in the external venv."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "external.txt"
INPUT = ROOT / "requirements" / "external.in"


def _pins() -> dict[str, list[str]]:
    """Package -> the versions the universal lock pins (one per marker branch)."""
    pins: dict[str, list[str]] = {}
    for line in LOCK.read_text().splitlines():
        match = re.match(r"^([A-Za-z0-9_.\-]+)==([^\s;\\]+)", line)
        if match:
            pins.setdefault(canonicalize_name(match.group(1)), []).append(match.group(2))
    return pins


def _requirements(lines: list[str]) -> list[Requirement]:
    return [Requirement(line) for line in lines if line.strip() and not line.startswith("#")]


def test_every_core_dependency_is_locked_within_its_range() -> None:
    core = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    pins = _pins()
    for req in _requirements(core):
        versions = pins.get(canonicalize_name(req.name))
        assert versions, f"{req.name} is missing from {LOCK.name}: run make lock-external"
        for version in versions:
            assert req.specifier.contains(version, prereleases=True), (
                f"{req.name}=={version} in {LOCK.name} is outside {req}: make lock-external")


def test_the_external_pins_are_locked() -> None:
    pins = _pins()
    for req in _requirements(INPUT.read_text().splitlines()):
        versions = pins.get(canonicalize_name(req.name))
        assert versions and all(req.specifier.contains(v) for v in versions), req
    assert pins["mujoco"] == ["3.3.0"] and pins["metaworld"] == ["3.1.1"]
    assert pins["gymnasium-robotics"] == ["1.4.2"]
    assert "--hash=sha256:" in LOCK.read_text()
