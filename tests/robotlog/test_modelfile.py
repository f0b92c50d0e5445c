"""Model files with the log's metadata: they load as plain models, and the metadata comes back
checked; a model saved without a log has none."""

from __future__ import annotations

import numpy as np
import pytest

from ocgp.geometry import pose_from_xy_yaw
from ocgp.models import MultiObjectModel, load_model
from ocgp.robotlog import fit_model, load_model_file, model_metadata, save_model


def test_saved_model_loads_and_keeps_the_logs_metadata(tmp_path, make_log):
    log = make_log(T=15, radii=[0.04, 0.03])
    model = fit_model(log)
    path = save_model(model, tmp_path / "m.npz", log)
    loaded = load_model(path)
    queries = pose_from_xy_yaw(np.linspace(-0.1, 0.2, 9), 0.01, 0.12)
    np.testing.assert_allclose(loaded.predict(queries, log.object_poses[-1]).mean,
                               model.predict(queries, log.object_poses[-1]).mean, atol=1e-12)
    meta = model_metadata(path)
    assert meta["object_names"] == ["bottle1", "bottle2"] and meta["attribute"] == "tip_angle"
    assert meta["ee_height"] == pytest.approx(0.12)
    np.testing.assert_array_equal(meta["object_poses"], log.object_poses[-1])
    np.testing.assert_array_equal(meta["object_radii"], [0.04, 0.03])
    assert meta["pairing"] == "previous-row"
    again, meta_again = load_model_file(path)
    assert isinstance(again, MultiObjectModel)
    assert meta_again["object_names"] == meta["object_names"]
    model.save(tmp_path / "plain.npz")
    assert model_metadata(tmp_path / "plain.npz") == {}


@pytest.mark.parametrize(("key", "value", "fragment"), [
    ("meta/object_names", np.array(["bottle1", "\x1b[31mred"]), "object name '\\x1b[31mred'"),
    ("meta/object_names", np.array(["a", "a"]), "object name 'a' appears twice"),
    ("meta/object_names", np.array(["t", "b"]), "object name 't' is not allowed"),
    ("meta/attribute", np.array("tip\nangle"), "expected a column suffix"),
])
def test_metadata_names_are_checked_as_a_logs_are(tmp_path, make_log, key, value, fragment):
    from file_damage import assert_refused, edited, set_array

    log = make_log(T=15, radii=[0.04, 0.03])
    path = save_model(fit_model(log), tmp_path / "m.npz", log)
    bad = edited(path, tmp_path / "bad.npz", set_array(key, value))
    assert_refused(lambda: load_model_file(bad), bad, fragment)
    assert_refused(lambda: model_metadata(bad), bad, fragment)
