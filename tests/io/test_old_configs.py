"""Runs written before the declarative config engine still load and reproduce.

``data/old_configs/*.toml`` are the ``config.toml`` files that ``ocgp experiment plan | single |
multi | plan-sweep`` wrote with the engine the declarative one replaced (the hand-written
``ocgp.experiments.config``), defaults and non-default values (``none``, lists, sections)
alike. ``expected.json`` holds what that engine read from each (``dataclasses.asdict``) and,
for one quick run, its metrics; ``keys.json`` every key its ``--help`` listed per config class.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest

from ocgp.cli import main
from ocgp.experiments.open_loop.multi import MultiObjectConfig
from ocgp.experiments.open_loop.single import SingleObjectConfig
from ocgp.experiments.plan.episode import PlanConfig
from ocgp.experiments.sweep.run import SweepConfig
from ocgp.io.config import config_help, config_to_dict, config_to_toml, load_config

DATA = Path(__file__).parent / "data" / "old_configs"
EXPECTED: dict[str, dict[str, Any]] = json.loads((DATA / "expected.json").read_text())
OLD_KEYS: dict[str, list[str]] = json.loads((DATA / "keys.json").read_text())
CLASSES = {cls.__name__: cls for cls in (PlanConfig, SweepConfig, SingleObjectConfig,
                                          MultiObjectConfig)}


def _plain(value: Any) -> Any:
    """JSON's view of a value (tuples become lists), as ``expected.json`` stores it."""
    return json.loads(json.dumps(value))


def _old_part(new: Any, old: Any) -> Any:
    """``new`` restricted to the keys ``old`` has (keys added since have their defaults, which
    the other tests pin), recursively through sections."""
    if isinstance(new, dict) and isinstance(old, dict):
        return {k: _old_part(new[k], old[k]) if k in new else "<missing>" for k in old}
    return new


def test_the_files_are_there() -> None:
    names = sorted(p.name for p in DATA.glob("*.toml"))
    assert names == sorted(EXPECTED) and len(names) >= 8
    assert {EXPECTED[n]["class"] for n in names} == set(CLASSES)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_an_old_config_loads_to_the_values_the_old_engine_read(name: str) -> None:
    cls = CLASSES[EXPECTED[name]["class"]]
    cfg = load_config(cls, DATA / name)
    old = EXPECTED[name]["values"]
    assert _old_part(_plain(dataclasses.asdict(cfg)), old) == old


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_an_old_config_is_written_back_as_the_same_text(name: str) -> None:
    text = (DATA / name).read_text()
    header, body = text.split("\n\n", 1)
    assert header.startswith(f"# resolved config of {EXPECTED[name]['class']}, written ")
    cls = CLASSES[EXPECTED[name]["class"]]
    cfg = load_config(cls, DATA / name)
    written = config_to_toml(cfg)
    # every old line is still written (keys added since come in between)
    assert {line for line in body.splitlines() if line} <= set(written.splitlines())
    assert config_to_toml(load_config(cls, _written(written, header))) == written


def _written(text: str, header: str, _dir: list[Path] = []) -> Path:  # noqa: B006
    """``header`` and ``text`` as a config file in a temporary directory."""
    import tempfile

    if not _dir:
        _dir.append(Path(tempfile.mkdtemp(prefix="old-configs-")))
    path = _dir[0] / "written.toml"
    path.write_text(f"{header}\n\n{text}")
    return path


@pytest.mark.parametrize("cls_name", sorted(OLD_KEYS))
def test_every_old_key_is_still_a_key(cls_name: str) -> None:
    """Every key the old ``--help`` listed is listed now (keys added since may come in between)
    and taken by ``--set`` (here set to its default value, which must give the defaults
    back)."""
    cls = CLASSES[cls_name]
    keys = [row[0] for row in config_help(cls)]
    positions = [keys.index(key) for key in OLD_KEYS[cls_name]]
    assert positions == sorted(positions)
    defaults = config_to_dict(cls())
    for key in OLD_KEYS[cls_name]:
        value: Any = defaults
        for part in key.split("."):
            value = value.get(part, "none") if isinstance(value, dict) else value
        assert load_config(cls, None, [f"{key}={json.dumps(value)}"]) == cls(), key


def test_an_old_config_reproduces_its_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                          ) -> None:
    """``--config`` of an old file runs the same episode (the straight-line planner: no GP,
    so quick; the counts, not the angles of fallen bottles, which are chaotic)."""
    name = "plan-straight.toml"
    assert main(["experiment", "plan", "--config", str(DATA / name), "--quiet", "--out",
                 str(tmp_path / "run")]) == 0
    capsys.readouterr()
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    expected = EXPECTED[name]["metrics"]
    assert {k: metrics[k] for k in expected} == expected
