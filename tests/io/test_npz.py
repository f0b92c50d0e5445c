"""The checked ``.npz`` reader: every kind of damaged archive is one error naming the file and
what is wrong, before anything large is allocated; :class:`Record` checks dtypes, shapes and
values by key; and every ocgp loader (saved GPs, model files, robot logs) reads through it."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from file_damage import BYTE_DAMAGE, assert_refused
from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.gp import RBF, OnlineGP
from ocgp.io import npz
from ocgp.io.npz import Record, npz_shapes, read_npz, write_npz
from ocgp.models import MultiObjectModel, load_model
from ocgp.robotlog import RobotLog, read_log, write_log

KIND, REMEDY = "an ocgp test file", "write it again"


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A valid archive of three arrays, the largest compressible (for the damage below)."""
    path = tmp_path_factory.mktemp("good") / "good.npz"
    write_npz(path, {"X": np.arange(600.0).reshape(200, 3), "name": np.array("bottle"),
                     "n": np.array(3)})
    return path


# ---------------------------------------------------------------------------- read_npz
def test_a_good_archive_reads_back_exactly(good):
    data = read_npz(good, KIND, REMEDY)
    assert list(data) == ["X", "name", "n"]
    np.testing.assert_array_equal(data["X"], np.arange(600.0).reshape(200, 3))
    assert str(data["name"]) == "bottle" and int(data["n"]) == 3
    assert npz_shapes(good) == {"X": (200, 3), "name": (), "n": ()}


@pytest.mark.parametrize("case", list(BYTE_DAMAGE))
def test_damaged_bytes_are_one_error_with_the_remedy(good, tmp_path, case):
    damage, fragment = BYTE_DAMAGE[case]
    path = tmp_path / "bad.npz"
    path.write_bytes(damage(good.read_bytes()))
    remedy = f"; {REMEDY}" if case != "not_a_zip" else None
    assert_refused(lambda: read_npz(path, KIND, REMEDY), path, fragment, remedy=remedy)
    assert_refused(lambda: read_npz(path, KIND, REMEDY, error=LogFormatError), path, fragment,
                   error=LogFormatError)


def test_missing_empty_directory_and_single_npy_are_named(tmp_path):
    assert_refused(lambda: read_npz(tmp_path / "none.npz", KIND, REMEDY), tmp_path / "none.npz",
                   "test file")
    (tmp_path / "empty.npz").write_bytes(b"")
    assert_refused(lambda: read_npz(tmp_path / "empty.npz", KIND, REMEDY),
                   tmp_path / "empty.npz", f"is empty; expected {KIND} (.npz); {REMEDY}")
    assert_refused(lambda: read_npz(tmp_path, KIND, REMEDY), tmp_path, "is a directory")
    np.save(tmp_path / "one.npy", np.zeros(3))
    (tmp_path / "one.npz").write_bytes((tmp_path / "one.npy").read_bytes())
    assert_refused(lambda: read_npz(tmp_path / "one.npz", KIND, REMEDY), tmp_path / "one.npz",
                   f"is a single .npy array, not {KIND}")


def test_pickled_arrays_are_never_loaded(tmp_path):
    np.savez_compressed(tmp_path / "p.npz", names=np.array(["a", "b"], dtype=object))
    assert_refused(lambda: read_npz(tmp_path / "p.npz", KIND, REMEDY), tmp_path / "p.npz",
                   "array 'names' holds pickled Python objects")


def test_an_array_too_large_is_refused_before_it_is_read(good, monkeypatch):
    monkeypatch.setattr(npz, "MAX_ARRAY_BYTES", 1000)
    assert_refused(lambda: read_npz(good, KIND, REMEDY), good,
                   "array 'X' of shape (200, 3) would take 4.8 kB; ocgp reads at most 1.0 kB "
                   "per array (the factor of a GP of 20,000 points)")


def test_a_header_that_lies_about_its_size_is_corrupt(tmp_path):
    """A header claiming more data than the entry holds cannot make the reader allocate it."""
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.zeros(4))
    raw = buf.getvalue().replace(b"(4,), }      ", b"(9999999,), }")  # same header length
    with zipfile.ZipFile(tmp_path / "lie.npz", "w") as archive:
        archive.writestr("X.npy", raw)
    assert_refused(lambda: read_npz(tmp_path / "lie.npz", KIND, REMEDY), tmp_path / "lie.npz",
                   "is truncated or corrupt ('X.npy' declares (9999999,) float64 but holds 32 "
                   "bytes of data in 'X.npy')")


# ---------------------------------------------------------------------------- Record
def test_record_checks_dtype_shape_values_and_binds_size_names():
    rec = Record({"X": np.zeros((4, 2)), "y": np.zeros(3), "s": np.array("a"),
                  "k": np.array(2.5), "v": np.array(3)}, "src", prefix="gp/")
    assert rec.array("X", ("n", 2)).shape == (4, 2)
    with pytest.raises(InvalidInputError, match=r"src: array 'gp/y' has shape \(3,\); expected "
                                                r"\(n,\) with n = 4 like 'gp/X'"):
        rec.array("y", ("n",))
    assert rec.text("s", ("a", "b")) == "a"
    with pytest.raises(InvalidInputError, match="is 'a'; expected one of 'b'"):
        rec.text("s", ("b",))
    assert rec.number("k", low=1.0) == 2.5
    with pytest.raises(InvalidInputError, match="expected a number >= 3"):
        rec.number("k", low=3.0)
    with pytest.raises(InvalidInputError, match="expected one integer"):
        rec.number("k", integer=True)
    assert rec.version(3, key="v") == 3
    with pytest.raises(InvalidInputError, match="'gp/v' is 3, newer than this ocgp reads"):
        rec.version(2, key="v")
    with pytest.raises(InvalidInputError, match=r"missing array\(s\) 'gp/z', 'gp/w' of a test"):
        rec.require(["X", "z", "w"], "a test")


def test_record_names_non_finite_values_and_renames_constructor_errors():
    rec = Record({"a": np.array([1.0, np.inf]), "b": np.array([1.0, -2.0])}, "f.npz",
                 error=LogFormatError)
    with pytest.raises(LogFormatError, match=r"f.npz: array 'a' holds inf at \[1\]"):
        rec.array("a", (2,))
    with pytest.raises(LogFormatError, match=r"holds -2.0 at \[1\]; expected values >= 0"):
        rec.array("b", (2,), low=0.0)
    with pytest.raises(LogFormatError, match="f.npz: radius must be positive"), rec.checking():
        raise InvalidInputError("radius must be positive")


# ---------------------------------------------------------------------------- every loader
def _gp_file(path):
    gp = OnlineGP(RBF(), noise_variance=1e-2)
    gp.add(np.random.default_rng(0).uniform(-1, 1, (30, 2)), np.zeros(30))
    gp.save(path)
    return path


def _model_file(path):
    model = MultiObjectModel.build(1, interaction_radius=0.1)
    model.initialise_boundary(0.12)
    model.save(path)
    return path


def _log_file(path):
    T = 20
    ee = pose_from_xy_yaw(np.linspace(-0.1, 0.02, T), 0.0, 0.12)
    objects = np.repeat(pose_from_xy_yaw(np.array([0.0]), np.array([0.0]))[None], T, axis=0)
    log = RobotLog(np.arange(T) * 0.1, ee, objects, np.zeros((T, 1)), ["bottle1"])
    return write_log(log, path)


LOADERS = {
    "OnlineGP.load": (_gp_file, OnlineGP.load, InvalidInputError,
                      "re-create it with OnlineGP.save"),
    "load_model": (_model_file, load_model, InvalidInputError, "re-create it with ocgp fit"),
    "read_log": (_log_file, read_log, LogFormatError, "re-export the log"),
}


@pytest.mark.parametrize("case", list(BYTE_DAMAGE))
@pytest.mark.parametrize("loader", list(LOADERS))
def test_every_loader_reads_through_the_checked_reader(tmp_path, loader, case):
    make, load, error, remedy = LOADERS[loader]
    good = make(tmp_path / "good.npz")
    damage, fragment = BYTE_DAMAGE[case]
    path = tmp_path / "bad.npz"
    path.write_bytes(damage(good.read_bytes()))
    assert_refused(lambda: load(path), path, fragment, error,
                   remedy=f"; {remedy}" if case != "not_a_zip" else None)
