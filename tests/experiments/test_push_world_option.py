"""The push task's world option without the external packages: the config's checks, the world
defaults, the path's resampling, the yaw-free planner, the CLI's one-line refusals and the
sweep's world table (the episodes themselves run in tests/external, ``make test-external``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cli_runner import run as run_cli
from ocgp.errors import ConfigError, MissingExtraError
from ocgp.experiments.push.config import PUSH_WORLDS, PushConfig
from ocgp.experiments.push.external import (
    WORLD_DEFAULTS,
    ExternalPushEpisode,
    YawFree,
    resample,
    world_overrides,
)
from ocgp.experiments.push.sweep import push_table, summarise
from ocgp.io.config import load_config
from ocgp.planning.push_mpc import PushDecision
from ocgp.world.external.registry import WORLD_NAMES, require_world


def test_every_external_world_is_a_push_world_with_its_defaults() -> None:
    assert set(PUSH_WORLDS) == {"table", *WORLD_NAMES}
    assert world_overrides("table") == []
    for name in WORLD_NAMES:
        cfg = load_config(PushConfig, None, [*world_overrides(name), f"world={name}"])
        assert cfg.push.goal_tol_deg == 180.0  # the yaw is free: no environment judges it
        assert cfg.push.goal_tol_m < 0.05  # inside the environments' 5 cm
    fetch = load_config(PushConfig, None, list(WORLD_DEFAULTS["fetch-push"]))
    assert fetch.external.world_options() == {"max_step": 0.03, "env_steps_per_step": None,
                                              "gain": 1.6}


def test_the_default_world_is_the_table_and_unchanged() -> None:
    cfg = PushConfig()
    assert cfg.world == "table"
    assert cfg.external.world_options() == {"max_step": None, "env_steps_per_step": None,
                                            "gain": 1.0}
    # the options for step-limited worlds are off on the table
    assert cfg.push.mean_gain == 0.0
    assert cfg.mpc.travel_weight == 0.0 and cfg.mpc.follow_m is None


def test_the_step_limited_worlds_start_from_a_prior_mean_along_the_push() -> None:
    gains = {name: load_config(PushConfig, None, [*world_overrides(name), f"world={name}"]
                               ).push.mean_gain for name in WORLD_NAMES}
    assert gains == {"metaworld-push": 0.5, "fetch-push": 0.8, "fetch-tallbox": 0.0}
    cfg = load_config(PushConfig, None, [*world_overrides("fetch-push"), "world=fetch-push",
                                         "push.mean_gain=0", "mpc.follow_m=0.01"])
    assert cfg.push.mean_gain == 0.0 and cfg.mpc.follow_m == pytest.approx(0.01)
    with pytest.raises(ConfigError, match="mean_gain"):
        load_config(PushConfig, None, ["push.mean_gain=3"])


@pytest.mark.parametrize("sets", [["scene=bottles"], ["model=analytic"]])
def test_an_external_world_refuses_a_scene_or_the_analytic_model(sets) -> None:
    with pytest.raises(ConfigError, match="brings its own object and goal"):
        load_config(PushConfig, None, ["world=fetch-push", *sets])


def test_resample_spaces_targets_by_arc_length_and_keeps_the_ends() -> None:
    arc = np.column_stack([np.cos(np.linspace(0, math.pi, 11)),
                           np.sin(np.linspace(0, math.pi, 11))]) * 0.07
    out = resample(arc, 0.03)
    assert np.allclose(out[0], arc[0]) and np.allclose(out[-1], arc[-1])
    steps = np.hypot(*np.diff(out, axis=0).T)
    assert np.all(steps <= 0.03 + 1e-12)
    assert len(out) - 1 < len(arc) - 1  # fewer moves than the arc's chords
    assert len(out) - 1 == math.ceil(0.07 * math.pi * 0.999 / 0.03)  # about pi r / 3 cm
    assert resample(np.zeros((3, 2)), 0.03).shape == (1, 2)  # no length: stay


class _Planner:
    def __init__(self) -> None:
        self.goal = np.array([0.1, 0.2, 0.0])
        self.seen: list[np.ndarray] = []

    def decide(self, ee_xy: np.ndarray, state: np.ndarray) -> PushDecision:
        self.seen.append(np.array(self.goal))
        z = np.zeros(3)
        return PushDecision("push", z, z[None], z, z, False)


def test_yaw_free_aims_at_the_objects_own_yaw_and_keeps_the_position() -> None:
    inner = _Planner()
    planner = YawFree(inner)  # type: ignore[arg-type]
    for yaw in (0.5, -2.0):
        planner.decide(np.zeros(2), np.array([0.0, 0.0, yaw]))
    assert [g[2] for g in inner.seen] == [0.5, -2.0]
    assert all(np.allclose(g[:2], [0.1, 0.2]) for g in inner.seen)


def test_the_cli_refuses_an_object_or_scene_with_a_world_in_one_line(tmp_path, capsys) -> None:
    for flag, value in (("--object", "lshape"), ("--scene", "bottles")):
        code, _, err = run_cli(["experiment", "push", "--world", "fetch-push", flag, value,
                                "--out", tmp_path / "run"], capsys)
        assert code != 0 and len(err.strip().splitlines()) == 1
        assert f"{flag} {value}" in err and "brings its own" in err
    assert not (tmp_path / "run").exists()


def test_a_world_without_its_package_or_mujoco_is_one_line_before_the_run(tmp_path,
                                                                          capsys) -> None:
    try:
        require_world("metaworld-push")
    except MissingExtraError:
        code, _, err = run_cli(["experiment", "push", "--world", "metaworld-push", "--out",
                                tmp_path / "run"], capsys)
        assert code != 0 and "make external" in err and len(err.strip().splitlines()) == 1
        assert not (tmp_path / "run").exists()
    else:
        pytest.skip("the external worlds run here (.venv-external)")


def _row(variant: str, seed: int, success: bool, steps: int, pushes: int | None,
         cpu: float) -> dict[str, object]:
    return {"variant": variant, "seed": seed, "success": success, "env_success": success,
            "env_steps": steps, "final_distance_m": 0.04 if success else 0.2,
            "final_pos_err_m": 0.04, "final_yaw_err_deg": None, "pushes": pushes,
            "learning_pushes": None if pushes is None else 1, "planner_ms_median": None,
            "violations": 0, "fallen": 0, "max_tip_deg": 2.0, "calibration": None,
            "cpu_s": cpu}


def test_the_world_table_counts_env_successes_steps_and_cpu() -> None:
    rows = [_row("oc", 0, True, 30, 5, 6.0), _row("oc", 1, False, 50, 8, 6.0),
            _row("scripted", 0, True, 20, None, 1.5), _row("scripted", 1, True, 24, None, 1.5)]
    variants = summarise(rows, ["oc", "scripted"])
    assert variants["oc"]["env_successes"] == 1 and variants["oc"]["env_steps_median"] == 40
    assert variants["oc"]["env_steps_median_successes"] == 30
    assert variants["oc"]["cpu_s_total"] == 12.0
    assert variants["scripted"]["pushes_median"] is None
    table = push_table({"world": "fetch-push", "variants": variants})
    lines = table.splitlines()
    assert lines[0].startswith("| model | success | Wilson 95 % | env success")
    assert lines[2].startswith("| oc | 1/2 | 0.09-0.91 | 1/2 | 40; 30 | 12.0 | 6.5 |")
    assert lines[2].endswith("| 0 | 0 | 0.20 |")
    assert lines[3].startswith("| scripted | 2/2 | 0.34-1.00 | 2/2 | 22; 22 | 4.0 | - | - |")


def _bare(world: str, tips_deg: list[float]) -> ExternalPushEpisode:
    """An ExternalPushEpisode's loop state without its world: the rules that read only the
    observations recorded so far."""
    episode = object.__new__(ExternalPushEpisode)
    episode.cfg = load_config(PushConfig, None, [*world_overrides(world), f"world={world}"])
    episode.steps = {"tips_obs": [np.radians([t]) for t in tips_deg]}
    latest = episode.steps["tips_obs"][-1] if tips_deg else np.zeros(1)
    episode.obs = type("Obs", (), {"tip_angles": latest, "ee_xy": np.array([0.30, 0.10])})()
    episode.max_step = 0.01
    episode._stroking = False
    return episode


def test_the_tall_boxs_stroke_stops_before_the_tilt_would_pass_the_level() -> None:
    level = math.radians(5.0)
    # 2.4 deg then 4.0: below the level, but at that rate 5.6 at the next step
    assert _bare("fetch-tallbox", [2.4, 4.0]).tilt_alarm(level)
    assert not _bare("fetch-tallbox", [3.5, 4.0]).tilt_alarm(level)  # 4.5 next: goes on
    assert not _bare("fetch-tallbox", [4.9]).tilt_alarm(level)  # no rate yet
    assert _bare("fetch-tallbox", [5.1]).tilt_alarm(level)
    # the cube and the puck keep the table's rule: only the tilt now counts
    assert not _bare("fetch-push", [2.4, 4.0]).tilt_alarm(level)
    assert _bare("metaworld-push", [0.0, 5.1]).tilt_alarm(level)


def test_the_tall_boxs_strokes_go_at_half_the_step() -> None:
    episode = _bare("fetch-tallbox", [])
    line = np.array([[0.0, 0.0], [0.04, 0.0]])
    assert len(episode.waypoints(line)) - 1 == 4  # 1 cm moves round the object
    episode._stroking = True
    assert len(episode.waypoints(line)) - 1 == 8  # 0.5 cm along a stroke


def test_the_retract_is_the_standoff_back_along_the_stroke() -> None:
    episode = _bare("fetch-push", [])
    back = episode.retract_point(np.array([0.0, 0.1]), np.array([0.2, 0.1]))
    assert np.allclose(back, [0.30 - episode.cfg.push.standoff_m, 0.10])


def test_the_backend_options_go_to_their_worlds_only() -> None:
    cfg = load_config(PushConfig, None, ["world=fetch-tallbox", "external.box_friction=0.1",
                                         "external.push_height_m=0.05"])
    options = cfg.external.world_options()
    assert options["friction"] == pytest.approx(0.1)
    assert options["push_height"] == pytest.approx(0.05)
    with pytest.raises(ConfigError, match="external.box_friction is for world 'fetch-tallbox'"):
        load_config(PushConfig, None, ["world=fetch-push", "external.box_friction=0.1"])
    with pytest.raises(ConfigError, match="external.push_height_m is for the Fetch worlds"):
        load_config(PushConfig, None, ["world=metaworld-push", "external.push_height_m=0.05"])
