"""The paper's open-loop experiments (Figs. 2 and 3), and the measured form of their claim.

A run has three phases:

1. **Probe**: the robot follows a documented open-loop path that contacts the object(s). Both
   models, the object-centric composite and the full-state GP, predict every observation
   before they learn it (the *prequential* scores).
2. **Relocation**: the objects end up in new poses, moved by the probe's pushes and, with
   ``relocate = true``, by a random rigid motion on the table, as a person tidying up would.
3. **Re-probe**: for each object, the part of the probe path that came within ``near_radius``
   of it is replayed in the object's *new* frame, step by step (each target is the recorded
   object-frame position mapped through the object's current frame). Both models again predict
   each observation before learning it: the object-centric model should carry its probe data
   over, the full-state one cannot.

The same :class:`OpenLoopRunner` drives the single- and multi-object experiments; they differ
in scene, path and relocation only (:mod:`ocgp.experiments.open_loop.single`,
:mod:`ocgp.experiments.open_loop.multi`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from ocgp.errors import RenderUnavailableError, SimulationError
from ocgp.experiments.calibration import CALIBRATION_RADIUS, calibration_summary
from ocgp.experiments.metrics import predictive_scores
from ocgp.experiments.open_loop.config import OpenLoopConfig
from ocgp.experiments.open_loop.figures import write_open_loop_figures
from ocgp.experiments.open_loop.outcomes import outcome_records, per_output_metrics
from ocgp.experiments.runfiles import figures_done, figures_pending, write_config
from ocgp.extras import require_extras
from ocgp.geometry import Workspace, from_object_frame, pose_from_xy_yaw, rest_pose, to_object_frame
from ocgp.geometry.outcomes import get_outcome
from ocgp.io.rundir import RunDir
from ocgp.models import initial_robot_poses
from ocgp.models.actions import commanded_moves, towards_nearest
from ocgp.world.base import Observation, Truth

__all__ = [
    "OpenLoopResult",
    "OpenLoopRunner",
    "Scene",
]



@dataclass
class Scene:
    """What an open-loop experiment runs on: bottles, their probe, and how they are moved.

    ``probe`` is the ``(k, 2)`` world x-y path of the end effector; ``relocate(rng, poses,
    workspace)`` returns one new ``(x, y, yaw)`` per object for the tidy-up between probe and
    re-probe, from the objects' true poses ``(N, 7)`` (a person tidying up sees them).
    """

    name: str
    specs: list[Any]
    probe: np.ndarray
    workspace: tuple[float, float, float, float]
    relocate: Callable[[np.random.Generator, np.ndarray, Workspace],
                       list[tuple[float, float, float]]]
    description: str = ""


@dataclass
class OpenLoopResult:
    """What :meth:`OpenLoopRunner.run` returns: the metrics and where the run was written."""

    metrics: dict[str, Any]
    run_dir: Path


class _Recorder:
    """Per-step records of one run, saved as ``data.npz`` at the end and, with a step log,
    appended to ``steps.jsonl`` as they come (a killed run keeps them)."""

    def __init__(self) -> None:
        self.rows: dict[str, list[Any]] = {}
        self.log: Any = None

    def add(self, **values: Any) -> None:
        for key, value in values.items():
            self.rows.setdefault(key, []).append(np.asarray(value))
        if self.log is not None:
            self.log.append(**values)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.stack(v) for k, v in self.rows.items()}

    def __len__(self) -> int:
        return len(next(iter(self.rows.values()), []))


PHASES = {"probe": 0, "reprobe": 1}
LOCAL_MAP_EXTENT = 0.14
"""Half size (m) of the object-frame slide maps' grid (:meth:`OpenLoopRunner._capture_local`)."""


def _calibration(data: dict[str, np.ndarray], y: np.ndarray, fs_noise: np.ndarray,
                 near_radius: float) -> dict[str, Any]:
    """The run's calibration report (:mod:`ocgp.experiments.calibration`): every observation
    of both phases made with the end effector within ``near_radius`` (m) of some object's
    axis (the planning episodes' rule), against the prediction made before it was learnt,
    per model; the contract keys at the top are the object-centric model's."""
    ee, pre = data["ee"], data["pre_poses"]
    near = np.min(np.hypot(pre[:, :, 0] - ee[:, None, 0], pre[:, :, 1] - ee[:, None, 1]),
                  axis=1) <= near_radius
    models = {
        "object_centric": calibration_summary(y[near], data["oc_mean"][near],
                                              (data["oc_var"] + data["oc_noise"])[near]),
        "full_state": calibration_summary(y[near], data["fs_mean"][near],
                                          (data["fs_var"] + fs_noise)[near]),
    }
    primary = models["object_centric"]
    return {**{k: primary[k] for k in ("coverage_1sigma", "coverage_2sigma", "nlpd", "n")},
            "models": models}


class OpenLoopRunner:
    """Runs probe, relocation and re-probe on a :class:`Scene` and writes the run directory."""

    def __init__(self, cfg: OpenLoopConfig, scene: Scene, out: str | Path,
                 title: str, overwrite: bool = False, progress: bool = True) -> None:
        robot_name = str(getattr(cfg, "robot", "floating"))
        require_extras("sim", "viz", *(("arm",) if robot_name == "panda" else ()),
                       what=f"the open-loop experiment with robot={robot_name!r}")
        from ocgp.sim import TabletopPushEnv
        from ocgp.world.sim_world import SimWorld

        self.cfg = cfg
        self.scene = scene
        self.title = title
        self.progress = progress
        self.rundir = RunDir(out, overwrite=overwrite)
        self.rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 7]))
        self.robot = str(getattr(cfg, "robot", "floating"))
        robot: dict[str, Any] = {} if self.robot == "floating" else {"robot": self.robot}
        env = TabletopPushEnv(
            objects=scene.specs, seed=cfg.seed, workspace=scene.workspace,
            obs_noise_std=math.radians(cfg.obs_noise_deg), **robot,
        )
        self.world = SimWorld(env, perception=cfg.perception, seed=cfg.seed)
        if self.world.perception_note:
            import sys

            print(f"ocgp: warning: {self.world.perception_note}", file=sys.stderr)
        described = self.world.description
        self.n = described.n_objects
        self.workspace = described.workspace
        self.ee_height = described.ee_height
        self.fall_angle = env.fall_angle
        self.radii = np.array([s.radius for s in scene.specs])
        self.shapes = [getattr(s, "shape", None) for s in scene.specs]
        self.oc = cfg.model.build_object_centric(self.radii, self.ee_height, self.shapes)
        self.fs = cfg.model.build_full_state(self.n)
        self.outcome = get_outcome(cfg.model.outcome)
        self.has_tip = "tip" in self.outcome.output_names
        self.action_inputs = bool(cfg.model.action_inputs)
        self.record = _Recorder()
        self.moments: list[dict[str, Any]] = []
        self.local_moments: list[dict[str, Any]] = []
        self.map_object = next((i for i, s in enumerate(self.shapes) if s is not None), 0)
        self.frames: list[tuple[str, np.ndarray]] = []
        self.obs: Observation | None = None
        self.truth: Truth | None = None
        self.render_note: str | None = None
        self.skipped_runs = 0

    # ------------------------------------------------------------------ the loop
    def _now(self) -> Observation:
        if self.obs is None:
            raise SimulationError("the open-loop run has no observation yet (reset first)")
        return self.obs

    def _take(self, obs: Observation) -> None:
        self.obs, self.truth = obs, self.world.evaluation.truth()

    def _interact(self, target_xy: np.ndarray, phase: str, target: int = -1) -> None:
        """One world step towards ``target_xy``: predict with both models, then let both
        learn."""
        before = self._now()
        pre, pre_cov = before.object_poses, before.pose_cov
        # With action inputs the models also see the commanded move (target - ee, world m).
        act: dict[str, Any] = ({"actions": commanded_moves(before.ee_xy, target_xy)}
                               if self.action_inputs else {})
        noisy = self.cfg.model.input_noise
        if noisy:  # both models' predictions count the poses' uncertainty (NIGP)
            self.oc.set_pose_covariance(pre_cov)
            self.fs.set_pose_covariance(pre_cov)
        self._take(self.world.step(target_xy))
        obs, truth = self._now(), self.truth
        assert truth is not None
        robot = obs.robot_pose
        y_obs = obs.tip_angles
        self.record.add(
            phase=PHASES[phase], target=target, ee=robot, pre_poses=pre,
            post_poses=obs.object_poses, y_obs=y_obs,
            y_true=truth.tip_angles, contacts=truth.extras["contacts"],
            fallen=truth.fallen,
            **(self._tip_records(robot, pre, act) if self.has_tip else {}),
            **self._robot_records(),
            **({"poses_true": truth.object_poses, "seen": obs.seen}
               if self.world.sensor is not None else {}),
            **(outcome_records(self.oc, self.fs, robot, pre, obs.object_poses, y_obs, **act)
               if self.outcome.name != "tip" else {}),
            **({"action": act["actions"]} if act else {}),
        )
        cov: dict[str, Any] = {"pose_cov": pre_cov} if noisy else {}
        # an unseen object's outcome is no measurement: neither model learns it
        if not obs.seen.all():
            cov["seen"] = obs.seen
        if self.outcome.name != "tip":
            self.oc.observe_step(robot, pre, obs.object_poses, y_obs, **cov, **act)
            self.fs.observe_step(robot, pre, obs.object_poses, y_obs, **cov, **act)
        else:
            self.oc.observe(robot, pre, y_obs, **cov, **act)
            self.fs.observe(robot, pre, y_obs, **cov, **act)

    def _tip_records(self, robot: np.ndarray, pre: np.ndarray,
                     act: dict[str, Any]) -> dict[str, Any]:
        """Both models' tip predictions of the step (before they learn it) and their noise."""
        oc = self.oc.predict(robot[None], pre, **act)
        fs = self.fs.predict(robot[None], pre, **act)
        src = int(oc.source[0])
        oc_noise = float(self.oc.models[src].observation_variance(oc.mean, pre[src])[0])
        fs_noise = float(self.fs.observation_variance(fs[0], pre)[0])
        return {"oc_mean": oc.mean[0], "oc_var": oc.var[0], "oc_source": oc.source[0],
                "oc_noise": oc_noise, "fs_mean": fs[0][0], "fs_var": fs[1][0],
                **({"fs_noise": fs_noise} if self.cfg.model.angle_noise_deg > 0 else {})}

    def _robot_records(self) -> dict[str, Any]:
        """``y_peak (N,)`` (the largest true angle inside the step); for the arm also
        ``ik_error_m`` and ``arm_contacts (N,)``: the world's truth, for the evaluation."""
        truth = self.truth
        assert truth is not None
        out: dict[str, Any] = {"y_peak": truth.tip_peaks}
        if self.robot != "floating":
            out.update({k: truth.extras[k] for k in ("ik_error_m", "arm_contacts")
                        if k in truth.extras})
        return out

    def _follow(self, path: np.ndarray, phase: str, bar: tqdm | None,
                on_step: Callable[[int], None] | None = None) -> None:
        for k, waypoint in enumerate(path[1:]):
            self._interact(waypoint, phase)
            if on_step is not None:
                on_step(k)
            if bar is not None:
                bar.update(1)

    def _initialise(self) -> None:
        mc = self.cfg.model
        start = self.scene.probe[0]
        poses = initial_robot_poses(self.rng, start, mc.init_half_extent, mc.init_samples,
                                    self.ee_height)
        objects = self._now().object_poses
        radii = self.radii[:, None]
        clear = np.all(np.hypot(poses[None, :, 0] - objects[:, None, 0],
                                poses[None, :, 1] - objects[:, None, 1]) > radii + 0.05, axis=0)
        poses = poses[clear]
        self.oc.initialise(poses, objects)
        self.fs.initialise(poses, objects)
        self.n_init = int(poses.shape[0])

    # ------------------------------------------------------------------ figures' data
    def _grid(self) -> tuple[np.ndarray, np.ndarray]:
        ws = self.workspace
        xs = np.arange(ws.x_min, ws.x_max + 1e-9, self.cfg.grid_step)
        ys = np.arange(ws.y_min, ws.y_max + 1e-9, self.cfg.grid_step)
        return np.meshgrid(xs, ys)

    def _capture_local(self, title: str) -> None:
        """Both models' predicted slide of one object (:attr:`map_object`, the first with a
        shape) over end-effector positions in its own frame as it is now: the mean's
        ``|(dx, dy)|`` and ``sqrt(var dx + var dy)`` (m), with the end effector's positions
        so far in the object's frame of each step (the object-centric data)."""
        i = self.map_object
        objects = self._now().object_poses
        frame = self._frames(i, objects[i])
        extent = LOCAL_MAP_EXTENT
        axis = np.arange(-extent, extent + 1e-9, self.cfg.grid_step)
        X, Y = np.meshgrid(axis, axis)
        local = pose_from_xy_yaw(X.ravel(), Y.ravel(), self.ee_height)
        robots = from_object_frame(local, frame)
        act = ({"actions": towards_nearest(robots[:, :2], objects[i:i + 1, :2])}
               if self.action_inputs else {})
        oc_mean, oc_var = self.oc.models[i].predict_outcome(robots, objects[i], **act)
        fs_mean, fs_var = self.fs.predict_outcome(robots, objects, **act)
        names = list(self.outcome.output_names)
        fs_names = list(self.fs.output_names)
        oc_cols = [names.index("dx"), names.index("dy")]
        fs_cols = [fs_names.index(f"dx[{i}]"), fs_names.index(f"dy[{i}]")]

        def slide(mean: np.ndarray, var: np.ndarray,
                  cols: list[int]) -> tuple[np.ndarray, np.ndarray]:
            return (np.hypot(mean[:, cols[0]], mean[:, cols[1]]).reshape(X.shape),
                    np.sqrt(var[:, cols[0]] + var[:, cols[1]]).reshape(X.shape))

        rows = self.record.rows
        path = np.zeros((0, 2))
        if rows.get("ee"):
            ee, pre = np.stack(rows["ee"]), np.stack(rows["pre_poses"])[:, i]
            path = to_object_frame(ee, self._frames(i, pre))[:, :2]
        self.local_moments.append({
            "X": X, "Y": Y, "title": title, "path": path, "ee_xy": None,
            "objects": {"xy": np.zeros((1, 2)), "radius": self.radii[i:i + 1],
                        "outlines": [self.shapes[i]], "yaw": np.zeros(1)},
            "predictions": {"object-centric": slide(oc_mean, oc_var, oc_cols),
                            "full-state": slide(fs_mean, fs_var, fs_cols)},
        })

    def _capture(self, title: str) -> None:
        """Mean/std maps of both models and a rendered frame, for the objects as they are now
        (the tip angle's: a model without a tip output draws no maps); with a displacement
        outcome also the object-frame slide maps (:meth:`_capture_local`)."""
        if "dx" in self.outcome.output_names:
            self._capture_local(title)
        if not self.has_tip:
            return
        X, Y = self._grid()
        robots = pose_from_xy_yaw(X.ravel(), Y.ravel(), self.ee_height)
        obs = self._now()
        objects = obs.object_poses
        if self.cfg.model.input_noise:  # the maps for the poses as they are seen now
            self.oc.set_pose_covariance(obs.pose_cov)
            self.fs.set_pose_covariance(obs.pose_cov)
        act = ({"actions": towards_nearest(robots[:, :2], objects[:, :2])}
               if self.action_inputs else {})
        oc = self.oc.predict(robots, objects, **act)
        fs_mean, fs_var = self.fs.predict(robots, objects, **act)
        shape = X.shape
        ee_rows = self.record.rows.get("ee", [])
        path = np.array([e[:2] for e in ee_rows]) if ee_rows else np.zeros((0, 2))
        self.moments.append({
            "X": X, "Y": Y, "title": title, "path": path,
            "ee_xy": obs.ee_xy,
            "objects": {"xy": objects[:, :2].copy(), "radius": self.radii,
                        "tip": np.array(obs.tip_angles)},
            "predictions": {
                "object-centric": (oc.mean.reshape(shape), np.sqrt(oc.var).reshape(shape)),
                "full-state": (fs_mean.reshape(shape), np.sqrt(fs_var).reshape(shape)),
            },
        })
        if self.cfg.render and self.render_note is None:
            try:
                self.frames.append((title, self.world.controls.render_camera("oblique")))
            except RenderUnavailableError as exc:
                self.render_note = f"rendered frames skipped: {exc}"

    # ------------------------------------------------------------------ phases
    def _probe(self) -> None:
        path = self.scene.probe
        k_total = len(path) - 1
        marks = {int(round(k_total * (j + 1) / self.cfg.moments)) - 1: j
                 for j in range(self.cfg.moments)}

        def on_step(k: int) -> None:
            if k in marks:
                self._capture(f"probe, step {k + 1}")

        with tqdm(total=k_total, desc=f"{self.scene.name}: probe", disable=not self.progress,
                  unit="step", leave=False) as bar:
            self._follow(path, "probe", bar, on_step)

    def _relocate(self) -> None:
        if not self.cfg.relocate:
            return
        # The experimenter tidies up: a person sees where the objects truly are.
        truth = self.truth
        assert truth is not None
        targets = self.scene.relocate(self.rng, truth.object_poses, self.workspace)
        # Park the end effector in a corner, out of the way of the tidy-up.
        ws = self.workspace
        controls = self.world.controls
        self._take(controls.place_ee(ws.x_min + 0.01, ws.y_min + 0.01))
        pending = list(range(self.n))
        for _ in range(self.n):  # a spot may still be taken by an object placed later
            blocked = []
            for i in pending:
                try:
                    self._take(controls.place_object(i, *targets[i]))
                except ValueError:
                    blocked.append(i)
            if not blocked:
                return
            pending = blocked
        raise SimulationError(f"could not relocate objects {pending}: their new spots overlap "
                              "(try another --seed)")

    def _object_runs(self, i: int) -> list[np.ndarray]:
        """Contiguous runs of probe steps near object ``i``, as robot poses in its rest frame."""
        data = self.record.arrays()
        probe = data["phase"] == PHASES["probe"]
        frames = self._frames(i, data["pre_poses"][probe, i])
        local = to_object_frame(data["ee"][probe], frames)
        near = np.hypot(local[:, 0], local[:, 1]) <= self.cfg.near_radius
        runs, start = [], None
        for k, flag in enumerate(np.append(near, False)):
            if flag and start is None:
                start = k
            elif not flag and start is not None:
                if k - start >= 2:
                    runs.append(local[start:k])
                start = None
        return runs

    def _frames(self, i: int, poses: np.ndarray) -> np.ndarray:
        """Object ``i``'s rest frames of its poses ``(..., 7)``: the bottle's about its rim,
        a shape's about its own pivot (its model's frame)."""
        if self.shapes[i] is None:
            return rest_pose(poses, self.radii[i])
        return self.oc.models[i].object_frame(poses)

    def _target_xy(self, i: int, local_pose: np.ndarray) -> np.ndarray:
        frame = self._frames(i, self._now().object_poses[i])
        return from_object_frame(local_pose, frame)[:2]

    def _reprobe(self) -> None:
        runs = {i: self._object_runs(i) for i in range(self.n)}
        total = sum(len(r) for rs in runs.values() for r in rs)
        with tqdm(total=total, desc=f"{self.scene.name}: re-probe", disable=not self.progress,
                  unit="step", leave=False) as bar:
            for i, object_runs in runs.items():
                for run in object_runs:
                    start = self._target_xy(i, run[0])
                    try:
                        self._take(self.world.controls.place_ee(*start))
                    except ValueError:
                        self.skipped_runs += 1  # the start is blocked by another object
                        bar.update(len(run))
                        continue
                    for local_pose in run[1:]:
                        target = self._target_xy(i, local_pose)
                        self._interact(target, "reprobe", i)
                        bar.update(1)
                    bar.update(1)

    # ------------------------------------------------------------------ results
    def _metrics(self) -> dict[str, Any]:
        data = self.record.arrays()
        y = data["y_obs"].max(axis=1)
        contact = data["y_true"].max(axis=1) > math.radians(1.0)
        masks = {
            "reprobe": data["phase"] == PHASES["reprobe"],
            "reprobe_contact": (data["phase"] == PHASES["reprobe"]) & contact,
            "prequential": data["phase"] == PHASES["probe"],
        }
        out: dict[str, Any] = {}
        # Predictive variance of an observation: latent plus the noise of the model that
        # answered (per query, the object the composition chose).
        fs_noise = data.get("fs_noise", np.full(len(y), self.fs.noise_variance))
        if self.has_tip:
            for key, prefix, noise in (("object_centric", "oc", data["oc_noise"]),
                                       ("full_state", "fs", fs_noise)):
                out[key] = {
                    name: predictive_scores(y[m], data[f"{prefix}_mean"][m],
                                            data[f"{prefix}_var"][m], noise[m])
                    for name, m in masks.items()
                }
            radius = self.cfg.model.interaction_radius
            out["calibration"] = _calibration(data, y, np.broadcast_to(fs_noise, y.shape),
                                              CALIBRATION_RADIUS if radius is None else radius)
        out["per_output"] = per_output_metrics(
            data, masks, contact, self.outcome, self.oc.models[0].output_noise_variance,
            self.fs, np.broadcast_to(fs_noise, y.shape))
        probe = data["phase"] == PHASES["probe"]
        start = data["pre_poses"][probe][0]
        end = data["post_poses"][probe][-1]
        out["scene"] = {
            "name": self.scene.name,
            "objects": [s.name for s in self.scene.specs],
            "probe_steps": int(probe.sum()),
            "reprobe_steps": int(masks["reprobe"].sum()),
            "reprobe_runs_skipped": self.skipped_runs,
            "init_samples": self.n_init,
            "probe_displacement_m": np.hypot(*(end[:, :2] - start[:, :2]).T).round(4).tolist(),
            "probe_max_tip_deg": np.rad2deg(data["y_true"][probe].max(axis=0)).round(2).tolist(),
            **({"probe_peak_tip_deg": np.rad2deg(data["y_peak"][probe].max(axis=0))
                .round(2).tolist()} if "y_peak" in data else {}),
            **({"arm_contacts": int(np.sum(np.any(data["arm_contacts"], axis=1)))}
               if "arm_contacts" in data else {}),
            "fallen": data["fallen"][-1].tolist(),
            "relocated": self.cfg.relocate,
            "robot": self.robot,
        }
        return out

    def run(self) -> OpenLoopResult:
        """Probe, relocate, re-probe; write the run directory (``error.txt`` on failure)."""
        with self.rundir:
            return self._run()

    def _run(self) -> OpenLoopResult:
        started = time.perf_counter()
        write_config(self.rundir, self.cfg)
        self._take(self.world.reset(seed=self.cfg.seed, ee_xy=self.scene.probe[0]))
        self.record.log = self.rundir.stream("steps.jsonl")
        self._initialise()
        try:
            self._probe()
            if self.cfg.model.fit_hyperparameters:
                self.oc.fit_hyperparameters(rng=self.cfg.seed)
                self.fs.fit_hyperparameters(rng=self.cfg.seed)
            self._relocate()
            self._capture("after relocation" if self.cfg.relocate else "after probe")
            self._reprobe()
        finally:
            self.record.log.close()
            if len(self.record):
                self.rundir.save_arrays("data.npz", **self.record.arrays(),
                                        radii=self.radii)
        metrics = self._metrics()
        metrics["wall_s"] = round(time.perf_counter() - started, 2)
        figures_pending(metrics, True)  # the open-loop experiments always draw theirs
        self.rundir.write_metrics(metrics)
        errors = write_open_loop_figures(self, metrics, started)
        figures_done(metrics, errors)
        self.rundir.write_metrics(metrics)
        return OpenLoopResult(metrics, self.rundir.path)
