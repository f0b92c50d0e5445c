"""RunDir: refuses to clobber, writes atomically, keeps what was written when a step fails."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from ocgp.errors import InvalidInputError
from ocgp.io.atomic import atomic_open, atomic_write_text, to_jsonable
from ocgp.io.rundir import RunDir


def test_creates_directory_and_refuses_non_empty(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    RunDir(tmp_path / "empty")  # an existing empty directory: fine
    run = RunDir(tmp_path / "a" / "run")
    assert run.path.is_dir() and (run.path / "status.json").is_file()
    run.write_text("x.txt", "x")
    with pytest.raises(InvalidInputError, match="already exists and is not empty") as info:
        RunDir(run.path)
    assert str(run.path) in str(info.value)
    again = RunDir(run.path, overwrite=True)
    assert not (again.path / "x.txt").exists()  # the previous run's file is gone
    (tmp_path / "file").write_text("")
    with pytest.raises(InvalidInputError, match="is a file"):
        RunDir(tmp_path / "file")


def test_metrics_json_nan_to_null_and_merge(tmp_path: Path) -> None:
    run = RunDir(tmp_path / "run")
    run.write_metrics({"rmse": np.float64(0.5), "bad": float("nan"), "n": np.int64(3)})
    run.write_metrics({"nested": {"inf": float("inf"), "arr": np.arange(3)}})
    data = json.loads((run.path / "metrics.json").read_text())
    assert data == {"rmse": 0.5, "bad": None, "n": 3, "nested": {"inf": None, "arr": [0, 1, 2]}}
    assert run.metrics == data
    run.write_metrics({"only": 1}, merge=False)
    assert json.loads((run.path / "metrics.json").read_text()) == {"only": 1}
    with pytest.raises(InvalidInputError, match="cannot be written to JSON"):
        to_jsonable({"x": object()})


def test_save_arrays_npz(tmp_path: Path) -> None:
    run = RunDir(tmp_path / "run")
    path = run.save_arrays(ee_xy=np.zeros((5, 2)), tips=np.arange(5.0))
    assert path.name == "data.npz"
    with np.load(path) as data:
        assert sorted(data.files) == ["ee_xy", "tips"]
        np.testing.assert_array_equal(data["tips"], np.arange(5.0))
    with pytest.raises(InvalidInputError, match="dtype object"):
        run.save_arrays("other.npz", bad=np.array([1, "a", None], dtype=object))
    with pytest.raises(InvalidInputError, match=".npz"):
        run.save_arrays("other.txt", a=np.zeros(2))


def test_save_figure(tmp_path: Path) -> None:
    import matplotlib.pyplot as plt

    run = RunDir(tmp_path / "run")
    fig = Figure()
    fig.subplots().plot([0, 1])
    assert run.save_figure(fig, "figs/line.png").read_bytes()[:4] == b"\x89PNG"
    pyplot_fig = plt.figure()
    run.save_figure(pyplot_fig, "p.png")
    assert pyplot_fig.number not in plt.get_fignums()  # released from pyplot


def test_file_names_stay_inside(tmp_path: Path) -> None:
    run = RunDir(tmp_path / "run")
    for name in ("../escape.txt", "/abs.txt", ""):
        with pytest.raises(InvalidInputError, match="relative path inside"):
            run.write_text(name, "x")


def test_failed_write_keeps_previous_file(tmp_path: Path) -> None:
    target = atomic_write_text(tmp_path / "metrics.json", "old")
    with pytest.raises(RuntimeError), atomic_open(target, "w") as fh:
        fh.write("half")
        raise RuntimeError("crash mid-write")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["metrics.json"]  # no temp file left


def test_failed_figure_keeps_previous_file(tmp_path: Path) -> None:
    run = RunDir(tmp_path / "run")
    run.write_bytes("fig.png", b"old")

    class Broken:
        def savefig(self, *args, **kwargs):
            raise ValueError("cannot draw")

    with pytest.raises(ValueError):
        run.save_figure(Broken(), "fig.png")
    assert (run.path / "fig.png").read_bytes() == b"old"


def test_context_manager_records_error_and_keeps_files(tmp_path: Path) -> None:
    with pytest.raises(ZeroDivisionError), RunDir(tmp_path / "run") as run:
        run.write_metrics({"a": 1})
        run.save_arrays(x=np.zeros(3))
        1 / 0  # noqa: B018
    assert {"metrics.json", "data.npz", "error.txt"} <= set(run.files())
    assert "ZeroDivisionError" in (run.path / "error.txt").read_text()


def test_permissions_follow_umask(tmp_path: Path) -> None:
    path = atomic_write_text(tmp_path / "f.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_npz_bytes_depend_only_on_the_arrays(tmp_path: Path) -> None:
    import time

    arrays = {"ee": np.linspace(0, 1, 12).reshape(6, 2), "mode": np.array(["start", "explore"])}
    first = RunDir(tmp_path / "a").save_arrays(**arrays).read_bytes()
    time.sleep(2.1)  # zip timestamps have a 2 s resolution
    second = RunDir(tmp_path / "b").save_arrays(**arrays).read_bytes()
    assert first == second
    with np.load(tmp_path / "a" / "data.npz") as data:
        np.testing.assert_array_equal(data["ee"], arrays["ee"])
        assert list(data["mode"]) == ["start", "explore"]
