"""ocgp.robotlog.export: simulated run directories as robot logs, pair for pair what the
run's model learnt."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ocgp.errors import InvalidInputError, LogFormatError
from ocgp.io.npz import write_npz
from ocgp.robotlog import read_log, write_log
from ocgp.robotlog.export import SIM_EE_HEIGHT, is_run_data, log_from_run


def _plan_run(root, T=6, n=2, seed=0):
    """A run directory laid out as ``ocgp experiment plan`` writes it (random numbers)."""
    rng = np.random.default_rng(seed)
    run = root / "plan"
    run.mkdir()
    poses = np.zeros((T, n, 7))
    poses[..., :2] = rng.normal(0, 0.1, (T, n, 2))
    poses[..., 6] = 1.0
    data = dict(ee=rng.normal(0, 0.1, (T, 2)), poses=poses,
                tips_true=np.abs(rng.normal(0, 0.05, (T, n))),
                tips_obs=rng.normal(0, 0.05, (T, n)), mode=np.array(["start"] + ["explore"] *
                                                                   (T - 1)),
                radii=np.array([0.04, 0.05][:n]))
    write_npz(run / "data.npz", data)
    (run / "status.json").write_text('{"state": "complete"}')
    (run / "metrics.json").write_text(json.dumps({"kinds": ["tipping", "pushing"][:n]}))
    return run, data


def _open_loop_run(root, T=5, seed=1):
    rng = np.random.default_rng(seed)
    run = root / "single"
    run.mkdir()
    pre = np.zeros((T, 1, 7))
    pre[..., :3] = rng.normal(0, 0.01, (T, 1, 3))
    pre[..., 6] = 1.0
    ee = np.zeros((T, 7))
    ee[:, :2], ee[:, 2], ee[:, 6] = rng.normal(0, 0.05, (T, 2)), 0.12, 1.0
    data = dict(phase=np.zeros(T, dtype=np.int64), ee=ee, pre_poses=pre, post_poses=pre + 0.001,
                y_obs=rng.normal(0, 0.05, (T, 1)), y_true=np.abs(rng.normal(0, 0.05, (T, 1))),
                radii=np.array([0.04]))
    write_npz(run / "data.npz", data)
    (run / "status.json").write_text('{"state": "complete"}')
    return run, data


def test_sim_ee_height_is_the_simulators():
    from ocgp.sim import SceneConfig

    assert SceneConfig().ee_height == SIM_EE_HEIGHT


def test_a_planning_run_gives_the_pairs_its_model_learnt(tmp_path):
    run, data = _plan_run(tmp_path)
    log = log_from_run(run)
    assert log.object_names == ("tipping1", "pushing2") and log.pairing == "previous-row"
    robot, objects, values = log.pairs()
    # The episode observed (ee after step k, poses before it = snapshot k-1, tips_obs[k]).
    np.testing.assert_array_equal(robot[:, :2], data["ee"][1:])
    np.testing.assert_array_equal(robot[:, 2], SIM_EE_HEIGHT)
    np.testing.assert_array_equal(robot[:, 3:], [[0, 0, 0, 1]] * 5)
    np.testing.assert_array_equal(objects, data["poses"][:-1])
    np.testing.assert_array_equal(values, data["tips_obs"][1:])
    np.testing.assert_array_equal(log.object_radii, data["radii"])
    np.testing.assert_array_equal(log_from_run(run, values="true").values, data["tips_true"])
    # The run's data.npz itself gives the same log.
    again = log_from_run(run / "data.npz")
    np.testing.assert_array_equal(again.table(), log.table())
    assert is_run_data(run) and is_run_data(run / "data.npz")
    # A run's data.npz copied anywhere is still recognised by its arrays; a log is not.
    copy = tmp_path / "copied.npz"
    copy.write_bytes((run / "data.npz").read_bytes())
    assert is_run_data(copy) and not is_run_data(write_log(log, tmp_path / "log.npz"))
    (tmp_path / "damaged.npz").write_bytes(b"PK\x03\x04 not really")
    assert not is_run_data(tmp_path / "damaged.npz")


def test_an_open_loop_run_pairs_rows_with_their_own_poses(tmp_path):
    run, data = _open_loop_run(tmp_path)
    log = log_from_run(run, ee_height=0.5)  # the height applies to planning runs only
    assert log.pairing == "same-row" and log.object_names == ("bottle1",)
    robot, objects, values = log.pairs()
    np.testing.assert_array_equal(robot, data["ee"])
    np.testing.assert_array_equal(objects, data["pre_poses"])
    np.testing.assert_array_equal(values, data["y_obs"])


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_the_pairing_survives_a_file(tmp_path, suffix):
    run, _ = _open_loop_run(tmp_path)
    log = log_from_run(run)
    back = read_log(write_log(log, tmp_path / f"log{suffix}"))
    assert back.pairing == "same-row"
    for a, b in zip(back.pairs(), log.pairs(), strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_bad_pairing_line_is_named(tmp_path):
    path = tmp_path / "log.csv"
    run, _ = _open_loop_run(tmp_path)
    write_log(log_from_run(run), path)
    path.write_text(path.read_text().replace("same-row", "sideways"))
    with pytest.raises(LogFormatError, match="line 1 gives pairing 'sideways'"):
        read_log(path)


def test_a_cut_short_run_exports_its_step_log(tmp_path):
    from ocgp.io.steplog import StepLog

    run = tmp_path / "cut"
    run.mkdir()
    (run / "status.json").write_text('{"state": "interrupted"}')
    with StepLog(run / "steps.jsonl") as steps:
        for k in range(3):
            steps.append(ee=[0.01 * k, 0.0], poses=[[0.1, 0.0, 0.0, 0, 0, 0, 1]],
                         tips_true=[0.0], tips_obs=[0.001 * k], mode="explore")
    log = log_from_run(run)
    assert log.n_rows == 3 and log.object_radii is None
    np.testing.assert_allclose(log.values[:, 0], [0.0, 0.001, 0.002])


def test_run_data_in_place_of_a_log_gets_the_export_command(tmp_path):
    run, _ = _plan_run(tmp_path)
    with pytest.raises(LogFormatError,
                       match="is a run's data, not a robot log; convert it with: ocgp export-log"):
        read_log(run / "data.npz")


def test_what_is_not_a_run_is_refused_by_name(tmp_path):
    with pytest.raises(InvalidInputError, match="does not exist"):
        log_from_run(tmp_path / "nothing")
    (tmp_path / "sweep" / "episodes" / "paper-s0").mkdir(parents=True)
    with pytest.raises(InvalidInputError, match="it is a sweep: export one episode"):
        log_from_run(tmp_path / "sweep")
    other = tmp_path / "other"
    other.mkdir()
    write_npz(other / "data.npz", {"x": np.zeros(3)})
    with pytest.raises(LogFormatError, match="not the data of a planning or open-loop run"):
        log_from_run(other)
    run, _ = _plan_run(tmp_path)
    with pytest.raises(InvalidInputError, match="ee_height must be"):
        log_from_run(run, ee_height=-1.0)
