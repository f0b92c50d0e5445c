"""Robot logs and the commands that read files refuse a bad one with one line naming it and
what is wrong (issue 9): robot logs (``read_log`` CSV and NPZ, ``ocgp fit``), model files with
a log's metadata (``load_model_file``, ``ocgp predict``, ``ocgp report``); options out of
range; logs too large for the GP, refused before anything is allocated.

The loaders' own checks are tested where they live: the archive reader in
tests/io/test_npz.py, saved GPs in tests/gp/test_saved.py, model files in
tests/models/test_files.py."""

from __future__ import annotations

import math
import re
import time
from pathlib import Path

import numpy as np
import pytest

from cli_runner import run
from file_damage import (
    BYTE_DAMAGE,
    assert_refused,
    drop_array,
    edited,
    nan_at,
    set_array,
)
from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.gp import fit as gp_fit
from ocgp.gp import online as gp_online
from ocgp.models import MultiObjectModel, load_model
from ocgp.robotlog import (
    RobotLog,
    check_fit_size,
    fit_model,
    load_model_file,
    peek_rows,
    read_log,
    save_model,
    write_log,
)

EE_Z = 0.12


def bottle_log(T: int = 40) -> RobotLog:
    """The EE moves along x past a bottle at the origin; tip angles are small noise."""
    rng = np.random.default_rng(1)
    ee = pose_from_xy_yaw(np.linspace(-0.1, 0.02, T), 0.0, EE_Z)
    objects = np.repeat(pose_from_xy_yaw(np.array([0.0]), np.array([0.0]))[None], T, axis=0)
    values = np.abs(rng.normal(0.0, 0.1, (T, 1)))
    return RobotLog(np.arange(T) * 0.1, ee, objects, values, ["bottle1"])



def assert_one_line_error(code, stdout, stderr, path):
    assert code == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("ocgp: error:"), stderr
    assert str(path) in lines[0]
    assert stdout == ""


# ---------------------------------------------------------------------------- good files
@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A model file written by save_model (with metadata), and a log as CSV and NPZ, all
    valid."""
    root = tmp_path_factory.mktemp("good")
    log = bottle_log()
    model = fit_model(log)
    save_model(model, root / "model.npz", log)
    return {"model": root / "model.npz",
            "csv": write_log(log, root / "log.csv"), "npz": write_log(log, root / "log.npz")}


# ---------------------------------------------------------------------------- damage
def gp_cases(p: str, n: int) -> dict:
    """Damage to the arrays of a saved GP of ``n`` points stored under key prefix ``p``: edit
    and the message fragment it must give."""
    def inf_packed(arrays):
        arrays[p + "packed"] = arrays[p + "packed"].copy()
        arrays[p + "packed"][7] = np.inf
    return {
        "missing_key": (drop_array(p + "packed"), f"missing array(s) '{p}packed'"),
        "wrong_shape": (set_array(p + "X", lambda a: np.zeros((a.shape[0], 3))),
                        f"array '{p}X' has shape ({n}, 3); expected (n, 2)"),
        "nan": (nan_at(p + "X", (3, 1)), f"array '{p}X' holds nan at [3, 1]; expected finite"),
        "inf": (inf_packed, f"array '{p}packed' holds inf at [7]; expected finite"),
        "object_array": (set_array(p + "y", lambda a: a.astype(object)),
                         f"array '{p}y' holds pickled Python objects"),
        "wrong_dtype": (set_array(p + "y", lambda a: a.astype(str)),
                        f"array '{p}y' has dtype <U32; expected numbers"),
        "nan_hyperparameter": (set_array(p + "noise_variance", np.array(np.nan)),
                               f"array '{p}noise_variance' is nan; expected a finite number"),
        "altered_factor": (set_array(p + "packed", lambda a: a * np.linspace(1.0, 1.001, a.size)),
                           f"array '{p}packed' does not match the kernel"),
        "altered_hyperparameter": (set_array(p + "kernel_lengthscale", lambda a: 1.5 * a),
                                   f"array '{p}packed' is not the Cholesky factor"),
        "altered_z": (set_array(p + "z", lambda a: a + 0.01), f"array '{p}z' does not solve L z"),
    }


MODEL_CASES = {
    **gp_cases("obj0/gp/", 102),  # 39 logged pairs + 63 boundary samples
    "wrong_version": (set_array("format_version", np.array(3)),
                      "'format_version' is 3, newer than this ocgp reads (up to 2)"),
    "nan_setting": (set_array("beta", np.array(np.nan)), "array 'beta' is nan"),
    "bad_metadata": (nan_at("meta/object_poses", (0, 0)),
                     "array 'meta/object_poses' holds nan at [0, 0]"),
    "missing_object": (set_array("n_objects", np.array(2)),
                       "'n_objects' is 2 but there are no arrays 'obj1/...' for object 1"),
}
LOG_CASES = {
    "missing_key": (drop_array("values"), "missing array(s) values"),
    "wrong_shape": (set_array("ee_poses", lambda a: a[:, :6]),
                    "ee_poses has shape (40, 6); expected (40, 7)"),
    "nan": (nan_at("values", (4, 0)), "row 5, column bottle1_tip_angle is nan; expected a "
                                       "finite number"),
    "inf": (set_array("t", lambda a: np.where(np.arange(a.size) == 2, np.inf, a)),
            "row 3, column t is inf"),
    "wrong_version": (set_array("format_version", np.array(2)),
                      "'format_version' is 2, newer than this ocgp reads (up to 1)"),
    "object_array": (set_array("object_names", lambda a: a.astype(object)),
                     "array 'object_names' holds pickled Python objects"),
    "wrong_dtype": (set_array("t", lambda a: a.astype(str)), "array 't' has dtype <U32; expected "
                                                        "numbers"),
}


def damaged(good_path: Path, out: Path, case: str, cases: dict) -> tuple[Path, str]:
    """A copy of ``good_path`` at ``out`` with ``case`` done to it, and the fragment its
    error must contain."""
    if case in BYTE_DAMAGE:
        damage, fragment = BYTE_DAMAGE[case]
        out.write_bytes(damage(good_path.read_bytes()))
        return out, fragment
    edit, fragment = cases[case]
    return edited(good_path, out, edit), fragment


# ---------------------------------------------------------------------------- OnlineGP.load


# ---------------------------------------------------------------------------- load_model
def test_load_model_file_refuses_bad_metadata(good, tmp_path):
    path, fragment = damaged(good["model"], tmp_path / "model.npz", "bad_metadata", MODEL_CASES)
    assert_refused(lambda: load_model_file(path), path, fragment)


# ---------------------------------------------------------------------------- read_log NPZ
@pytest.mark.parametrize("case", [*BYTE_DAMAGE, *LOG_CASES])
def test_read_log_npz_refuses_a_bad_file(good, tmp_path, case):
    path, fragment = damaged(good["npz"], tmp_path / "log.npz", case, LOG_CASES)
    if case == "not_a_zip":
        fragment = "is not a robot log " + fragment
    remedy = "; re-export the log" if case in ("truncated", "bit_flipped") else None
    assert_refused(lambda: read_log(path), path, fragment, LogFormatError, remedy)


# ---------------------------------------------------------------------------- read_log CSV
def _csv_lines(good):
    return good["csv"].read_text().splitlines()


def _cell(lines, row, column, value):
    header = lines[0].split(",")
    cells = lines[row].split(",")
    cells[header.index(column)] = value
    lines[row] = ",".join(cells)
    return lines


CSV_CASES = {
    "truncated": (lambda good: cut_in_half(good["csv"].read_text()),
                  "row 20 (line 21) has 5 cells; the header has 16 columns (the file ends "
                  "there: was it cut short?)"),
    "bit_flipped": (lambda good: bit_flipped_text(good["csv"].read_bytes()),
                    "not a readable CSV text file"),
    "not_text": (lambda good: good["npz"].read_bytes(), "not a readable CSV text file"),
    "missing_column": (lambda good: "\n".join(
        ",".join(c for i, c in enumerate(line.split(",")) if i != 12) for line in
        _csv_lines(good)), "missing column(s) bottle1_qy (object group 'bottle1')"),
    "wrong_shape": (lambda good: "\n".join(_csv_lines(good)[:5] + [_csv_lines(good)[5] + ",1"]
                                           + _csv_lines(good)[6:]),
                    "row 5 (line 6) has 17 cells; the header has 16 columns"),
    "nan": (lambda good: "\n".join(_cell(_csv_lines(good), 4, "bottle1_x", "nan")),
            "row 4 (line 5), column bottle1_x is nan; expected a finite number"),
    "inf": (lambda good: "\n".join(_cell(_csv_lines(good), 3, "ee_y", "-inf")),
            "row 3 (line 4), column ee_y is -inf; expected a finite number"),
    "not_a_number": (lambda good: "\n".join(_cell(_csv_lines(good), 3, "ee_y", "0x1")),
                     "row 3 (line 4), column ee_y is '0x1', not a number"),
    "wrong_version": (lambda good: "# format_version: 2\n" + good["csv"].read_text(),
                      "line 1 gives format_version '2'; newer than this ocgp reads (up to 1)"),
}


def cut_in_half(text: str) -> str:
    """The first half of the lines and five cells of the next, with no line end."""
    lines = text.splitlines()
    half = len(lines) // 2
    return "\n".join(lines[:half] + [",".join(lines[half].split(",")[:5])])


def bit_flipped_text(raw: bytes) -> bytes:
    out = bytearray(raw)
    mid = len(out) // 2
    out[mid:mid + 8] = bytes(b ^ 0xFF for b in out[mid:mid + 8])
    return bytes(out)


def damaged_csv(good, out: Path, case: str) -> tuple[Path, str]:
    make, fragment = CSV_CASES[case]
    content = make(good)
    if isinstance(content, bytes):
        out.write_bytes(content)
    else:
        out.write_text(content + ("" if case == "truncated" else "\n"))
    return out, fragment


@pytest.mark.parametrize("case", list(CSV_CASES))
def test_read_log_csv_refuses_a_bad_file(good, tmp_path, case):
    path, fragment = damaged_csv(good, tmp_path / "log.csv", case)
    assert_refused(lambda: read_log(path), path, fragment, LogFormatError)


def test_csv_with_the_current_format_version_reads(good, tmp_path):
    path = tmp_path / "v1.csv"
    path.write_text("# format_version: 1\n" + good["csv"].read_text())
    np.testing.assert_array_equal(read_log(path).values, read_log(good["csv"]).values)


# ---------------------------------------------------------------------------- the CLI
@pytest.mark.parametrize("case", [*BYTE_DAMAGE, *MODEL_CASES])
def test_predict_on_a_bad_model_is_one_line_and_exit_2(good, tmp_path, capsys, case):
    path, fragment = damaged(good["model"], tmp_path / "model.npz", case, MODEL_CASES)
    code, stdout, stderr = run(["predict", path, "--robot", "0,0,0.12"], capsys)
    assert_one_line_error(code, stdout, stderr, path)
    assert fragment in stderr


@pytest.mark.parametrize("case", [*BYTE_DAMAGE, *LOG_CASES])
def test_fit_on_a_bad_npz_log_is_one_line_and_exit_2(good, tmp_path, capsys, case):
    path, fragment = damaged(good["npz"], tmp_path / "log.npz", case, LOG_CASES)
    code, stdout, stderr = run(["fit", path, "--out", tmp_path / "m.npz"], capsys)
    assert_one_line_error(code, stdout, stderr, path)
    assert fragment in stderr
    assert not (tmp_path / "m.npz").exists()


@pytest.mark.parametrize("case", list(CSV_CASES))
def test_fit_on_a_bad_csv_log_is_one_line_and_exit_2(good, tmp_path, capsys, case):
    path, fragment = damaged_csv(good, tmp_path / "log.csv", case)
    code, stdout, stderr = run(["fit", path, "--out", tmp_path / "m.npz"], capsys)
    assert_one_line_error(code, stdout, stderr, path)
    assert fragment in stderr
    assert not (tmp_path / "m.npz").exists()


def test_report_on_a_truncated_model_is_one_line(good, tmp_path, capsys):
    path, _ = damaged(good["model"], tmp_path / "model.npz", "truncated", MODEL_CASES)
    code, stdout, stderr = run(["report", path, "--out", tmp_path / "r"], capsys)
    assert_one_line_error(code, stdout, stderr, path)
    assert not (tmp_path / "r").exists()


# ---------------------------------------------------------------------------- numbers in range
@pytest.mark.parametrize("option", ["--signal-std-deg", "--noise-std-deg", "--lengthscale",
                                    "--signal-std", "--noise-std", "--beta",
                                    "--interaction-radius", "--boundary-spacing",
                                    "--object-radius"])
@pytest.mark.parametrize("value", ["1e300", "1e-300"])
def test_fit_options_out_of_range_are_one_line_naming_the_option(good, tmp_path, capsys,
                                                                 option, value):
    if option == "--beta" and value == "1e-300":
        value = "-1e300"
    code, stdout, stderr = run(["fit", good["csv"], "--out", tmp_path / "m.npz",
                                f"{option}={value}"], capsys)
    assert code == 2 and stdout == ""
    assert len(stderr.strip().splitlines()) == 1, stderr
    assert f"argument {option}: {value} is out of range; expected " in stderr
    assert "Traceback" not in stderr and not (tmp_path / "m.npz").exists()


def test_fit_options_at_the_edges_of_their_ranges_fit(good, tmp_path, capsys):
    code, _, stderr = run(["fit", good["csv"], "--out", tmp_path / "m.npz", "--signal-std-deg",
                           "180", "--noise-std-deg", "20", "--lengthscale", "2",
                           "--beta", "10"], capsys)
    assert code == 0, stderr
    gp = load_model(tmp_path / "m.npz").models[0].gp
    assert math.sqrt(gp.kernel.variance) == pytest.approx(math.pi)
    assert np.all(np.isfinite(gp.predict(np.zeros((3, 2)))[1]))


# ---------------------------------------------------------------------------- size limits
def test_a_huge_log_fails_in_well_under_a_second_with_the_stride_to_use(good, tmp_path,
                                                                      capsys):
    path = tmp_path / "huge.csv"
    path.write_bytes(good["csv"].read_bytes())
    with open(path, "r+b") as fh:
        fh.truncate(300 * 2**20)  # sparse: 300 MiB on paper, nothing on disk
    run(["fit", tmp_path / "missing.csv", "--out", tmp_path / "m.npz"], capsys)  # warm up
    start = time.perf_counter()
    code, stdout, stderr = run(["fit", path, "--out", tmp_path / "m.npz"], capsys)
    elapsed = time.perf_counter() - start
    assert_one_line_error(code, stdout, stderr, path)
    assert elapsed < 0.5, elapsed
    assert re.search(r"has about [\d,]+ rows: each object's GP would get up to [\d,]+ points "
                     r"\([\d,]+ training pairs \+ 63 boundary samples\), over the limit of "
                     r"20,000 points per GP; use --stride \d+$", stderr.strip()), stderr


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_the_stride_suggested_fits(tmp_path, capsys, monkeypatch, suffix):
    monkeypatch.setattr(gp_online, "MAX_POINTS", 100)
    path = write_log(bottle_log(300), tmp_path / f"long{suffix}")
    assert peek_rows(path) == (300, True)
    code, stdout, stderr = run(["fit", path, "--out", tmp_path / "m.npz"], capsys)
    assert_one_line_error(code, stdout, stderr, path)
    assert ("has 300 rows: each object's GP would get up to 362 points (299 training pairs + "
            "63 boundary samples), over the limit of 100 points per GP; use --stride 9") in stderr
    code, _, stderr = run(["fit", path, "--out", tmp_path / "m.npz", "--stride", "9"], capsys)
    assert code == 0, stderr
    assert load_model(tmp_path / "m.npz").models[0].gp.n <= 100


def test_fitting_hyperparameters_has_its_own_limit(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(gp_fit, "MAX_FIT_POINTS", 80)
    path = write_log(bottle_log(100), tmp_path / "log.csv")
    code, stdout, stderr = run(["fit", path, "--out", tmp_path / "m.npz",
                                "--fit-hyperparameters", "--boundary-spacing", "none"], capsys)
    assert_one_line_error(code, stdout, stderr, path)
    assert ("up to 99 points (99 training pairs), over the limit of 80 points per GP for "
            "--fit-hyperparameters; use --stride 2 or leave out --fit-hyperparameters") in stderr


def test_boundary_samples_alone_over_the_limit_name_the_spacing(good, tmp_path, capsys):
    code, stdout, stderr = run(["fit", good["csv"], "--out", tmp_path / "m.npz",
                                "--interaction-radius", "10", "--boundary-spacing", "0.0001"],
                               capsys)
    assert code == 2 and stdout == "" and len(stderr.strip().splitlines()) == 1
    assert ("628,319 boundary samples on each interaction circle alone are over the limit of "
            "20,000 points per GP; use --boundary-spacing 0.0063 or more") in stderr


def test_library_limits_apply_before_allocating(monkeypatch):
    monkeypatch.setattr(gp_online, "MAX_POINTS", 50)
    with pytest.raises(InvalidInputError, match=r"use stride=2$"):
        fit_model(bottle_log(60), boundary_spacing=None)
    with pytest.raises(InvalidInputError, match="stride must be an integer >= 1"):
        check_fit_size("log", 10, stride=0)


# ---------------------------------------------------------------------------- round trips
def test_valid_files_still_load_and_predict_identically(good):
    rng = np.random.default_rng(3)
    log = read_log(good["csv"])
    model, meta = load_model_file(good["model"])
    assert isinstance(model, MultiObjectModel) and meta["object_names"] == ["bottle1"]
    robots = pose_from_xy_yaw(rng.uniform(-0.1, 0.1, 25), rng.uniform(-0.1, 0.1, 25), EE_Z)
    want = fit_model(log).predict(robots, log.object_poses[-1])
    got = load_model(good["model"]).predict(robots, log.object_poses[-1])
    for a, b in zip(want, got, strict=True):
        np.testing.assert_array_equal(a, b)
    for suffix in ("csv", "npz"):
        back = read_log(good[suffix])
        np.testing.assert_array_equal(back.table(), log.table())


def test_log_files_from_before_format_versions_still_load(good, tmp_path):
    """Log files written before ``format_version`` existed (no such array)."""
    log = read_log(good["csv"])
    with np.load(good["npz"]) as npz:
        old = {k: npz[k] for k in npz.files if k != "format_version"}
    np.savez_compressed(tmp_path / "old_log.npz", **old)
    np.testing.assert_array_equal(read_log(tmp_path / "old_log.npz").table(), log.table())


