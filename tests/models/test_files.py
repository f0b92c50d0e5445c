"""Model files: every kind saves and loads to identical predictions, files from before format
versions still load, and a damaged or altered file is refused in one line naming it and the
key. Damage to the archive itself is tested with the reader, in tests/io/test_npz.py."""

from __future__ import annotations

import numpy as np
import pytest

from file_damage import assert_refused, edited, nan_at, set_array
from ocgp.errors import InvalidInputError
from ocgp.geometry import pose_from_xy_yaw
from ocgp.models import (
    DEFAULT_GP,
    FORMAT_VERSION,
    FullStateModel,
    MultiObjectModel,
    ObjectCentricModel,
    load_model,
    model_from_arrays,
)

EE_Z = 0.12


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A saved one-object model: 39 observed points and 63 boundary samples (102 in its GP),
    and the object's pose."""
    path = tmp_path_factory.mktemp("good") / "model.npz"
    rng = np.random.default_rng(1)
    obj = pose_from_xy_yaw(0.0, 0.0)
    model = MultiObjectModel.build(1, 0.04, DEFAULT_GP, interaction_radius=0.10)
    model.initialise_boundary(EE_Z, 0.01)
    for x in np.linspace(-0.1, 0.02, 40)[1:]:
        model.observe(pose_from_xy_yaw(x, 0.0, EE_Z), obj[None], [abs(rng.normal(0, 0.1))])
    assert model.models[0].gp.n == 102
    model.save(path)
    return path


P = "obj0/gp/"
MODEL_CASES = {
    # The GP's own checks (tests/gp/test_saved.py), named with the object's key prefix.
    "missing_key": (lambda a: a.pop(P + "packed"), f"missing array(s) '{P}packed'"),
    "wrong_shape": (set_array(P + "X", lambda a: np.zeros((a.shape[0], 3))),
                    f"array '{P}X' has shape (102, 3); expected (n, 2)"),
    "nan": (nan_at(P + "X", (3, 1)), f"array '{P}X' holds nan at [3, 1]; expected finite"),
    "altered_factor": (set_array(P + "packed", lambda a: a * np.linspace(1.0, 1.001, a.size)),
                       f"array '{P}packed' does not match the kernel"),
    "altered_hyperparameter": (set_array(P + "kernel_lengthscale", lambda a: 1.5 * a),
                               f"array '{P}packed' is not the Cholesky factor"),
    "altered_z": (set_array(P + "z", lambda a: a + 0.01), f"array '{P}z' does not solve L z"),
    # The model's own.
    "wrong_version": (set_array("format_version", np.array(3)),
                      "'format_version' is 3, newer than this ocgp reads (up to 2)"),
    "nan_setting": (set_array("beta", np.array(np.nan)), "array 'beta' is nan"),
    "missing_object": (set_array("n_objects", np.array(2)),
                       "'n_objects' is 2 but there are no arrays 'obj1/...' for object 1"),
    "wrong_kind": (set_array("obj0/kind", np.array("full_state")),
                   "array 'obj0/kind' is 'full_state'; expected one of 'object_centric'"),
    "bad_frame": (set_array("obj0/frame", np.array("tilted")), "array 'obj0/frame' is 'tilted'"),
    "bad_radius": (set_array("obj0/object_radius", np.array(-1.0)),
                   "array 'obj0/object_radius' is -1.0; expected a number > 0"),
}


@pytest.mark.parametrize("case", list(MODEL_CASES))
def test_load_model_refuses_a_damaged_file(good, tmp_path, case):
    edit, fragment = MODEL_CASES[case]
    path = edited(good, tmp_path / "model.npz", edit)
    assert_refused(lambda: load_model(path), path, fragment)


def test_load_model_refuses_a_gp_file_a_single_npy_and_a_truncated_file(good, tmp_path):
    gp = DEFAULT_GP.make_gp(2)
    gp.save(tmp_path / "gp.npz")
    assert_refused(lambda: load_model(tmp_path / "gp.npz"), tmp_path / "gp.npz",
                   "no array 'kind'; not an ocgp model file")
    np.save(tmp_path / "one.npy", np.zeros(3))
    (tmp_path / "one.npz").write_bytes((tmp_path / "one.npy").read_bytes())
    assert_refused(lambda: load_model(tmp_path / "one.npz"), tmp_path / "one.npz",
                   "is a single .npy array, not an ocgp model file")
    raw = good.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(InvalidInputError) as info:
        load_model(tmp_path / "cut.npz")
    assert str(info.value).endswith("; re-create it with ocgp fit")


def test_crc_failure_is_named_with_the_entry(good, tmp_path):
    """The data intact but its recorded CRC-32 changed (in the central directory, which
    zipfile checks against): the entry is named."""
    raw = bytearray(good.read_bytes())
    name = b"obj0/gp/packed.npy"
    entry = raw.find(name, raw.find(b"PK\x01\x02")) - 46  # its central directory record
    assert raw[entry:entry + 4] == b"PK\x01\x02"
    raw[entry + 16] ^= 0x01  # the CRC-32 field
    (tmp_path / "crc.npz").write_bytes(bytes(raw))
    assert_refused(lambda: load_model(tmp_path / "crc.npz"), tmp_path / "crc.npz",
                   "is truncated or corrupt (CRC check failed in 'obj0/gp/packed.npy'); "
                   "re-create it with ocgp fit")


def test_full_state_model_with_a_mismatched_gp_is_refused(tmp_path):
    model = FullStateModel(n_objects=2)
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.3, 0.0)])
    model.observe(pose_from_xy_yaw(0.1, 0.0, EE_Z), objs, [0.1, 0.0])
    arrays = model.to_arrays()
    arrays["n_objects"] = np.array(3)
    np.savez_compressed(tmp_path / "fs.npz", **arrays)
    assert_refused(lambda: load_model(tmp_path / "fs.npz"), tmp_path / "fs.npz",
                   "gp has input_dim=6; expected 8")


def test_files_from_before_format_versions_still_load(good, tmp_path):
    """Model files written before ``format_version`` existed (no such arrays)."""
    with np.load(good) as npz:
        old = {k: npz[k] for k in npz.files if not k.endswith("format_version")}
    assert "format_version" not in old and "obj0/format_version" not in old
    np.savez_compressed(tmp_path / "old.npz", **old)
    robots = pose_from_xy_yaw(np.linspace(-0.1, 0.1, 9), 0.0, EE_Z)
    obj = pose_from_xy_yaw(0.0, 0.0)[None]
    for a, b in zip(load_model(tmp_path / "old.npz").predict(robots, obj),
                    load_model(good).predict(robots, obj), strict=True):
        np.testing.assert_array_equal(a, b)


def test_every_kind_carries_its_kind_and_format_version():
    for model in (MultiObjectModel.build(1), FullStateModel(1), ObjectCentricModel()):
        arrays = model.to_arrays()
        assert int(arrays["format_version"]) == FORMAT_VERSION
        assert type(model_from_arrays(arrays)) is type(model)


def test_save_and_load_every_model_kind(tmp_path, rng):
    objs = np.stack([pose_from_xy_yaw(0.0, 0.0), pose_from_xy_yaw(0.3, 0.0)])
    multi = MultiObjectModel.build(2, beta=1.5, update_radius=0.2, interaction_radius=0.12)
    fs = FullStateModel(n_objects=2)
    for _ in range(20):
        robot = pose_from_xy_yaw(*rng.uniform(-0.1, 0.4, 2), EE_Z)
        angles = rng.uniform(0, 0.2, 2)
        multi.observe(robot, objs, angles)
        fs.observe(robot, objs, angles)
    queries = pose_from_xy_yaw(rng.uniform(-0.1, 0.4, 30), rng.uniform(-0.1, 0.1, 30), EE_Z)
    for model in (multi, fs, multi.models[0]):
        path = tmp_path / f"{type(model).__name__}.npz"
        model.save(path)
        loaded = load_model(path)
        assert type(loaded) is type(model)
        args = (queries, objs[0]) if isinstance(model, ObjectCentricModel) else (queries, objs)
        for a, b in zip(model.predict(*args), loaded.predict(*args), strict=True):
            np.testing.assert_array_equal(a, b)
    with pytest.raises(InvalidInputError, match="does not exist"):
        load_model(tmp_path / "missing.npz")
