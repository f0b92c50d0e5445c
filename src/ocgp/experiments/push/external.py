"""The push task in another package's environment (``ocgp experiment push --world
metaworld-push|fetch-push|fetch-tallbox``, docs/external.md).

The same loop as on ocgp's own table (:class:`~ocgp.experiments.push.episode.PushEpisode`:
the planner picks a push in the object's frame from the observed pose, the end effector goes
round the object, strokes, retracts, the model learns the observed displacement), through an
:class:`~ocgp.world.external.world.ExternalWorld` (:func:`~ocgp.world.external.make_world`)
and nothing else of the package. What changes:

* **the scene is the environment's**: its object (the shape its backend names), its start
  (after the world's reset) and its goal position (``world.task.goal``); the goal's yaw is
  free, as neither environment judges it (``push.goal_tol_deg = 180`` and the planner's goal
  yaw follows the object's own at each decision, :class:`YawFree`);
* **the judge is the environment's**: ``success`` is its own success signal within its own
  step limit (on the tall box, :data:`TIPPABLE`, also with no tip violation and nothing
  fallen); the episode stops at the first
  environment step where the signal is set (Meta-World's evaluation stops there too), when
  the step limit is reached, or when the push budget is used up (``env_success``,
  ``env_steps`` in ``metrics.json``);
* **the scripted policy is the package's reference**: Meta-World's own expert
  (``SawyerPushV3Policy``, raw observation and actions) for ``metaworld-push``, ocgp's
  scripted pusher (:class:`~ocgp.world.external.baselines.ScriptedPusher`, targets only) for
  the Fetch worlds; neither makes discrete pushes (``pushes`` is null).
* **the tall box** (``fetch-tallbox``) is tippable: its tip angle is measured from its
  observed pose and the stroke stops when it passes ``threshold - retreat_margin``, as on
  ocgp's table, or would pass it at the next step at the rate it rose in the last
  (:meth:`ExternalPushEpisode.tilt_alarm`), and its strokes go at half the step; a tip
  violation (the true peak above ``push.threshold_deg``) or a fall fails the episode.

The world defaults (:data:`WORLD_DEFAULTS`) are the settings a world's run starts from
before ``--set`` (chosen on seeds 100-119, docs/external.md): the goal's tolerance for the
planner (the environment's radius is 5 cm; the planner aims at 3 cm) and the free yaw; for
Meta-World at most 4 environment steps per world step (the hand need not settle at every
2 cm waypoint); for FetchPush, whose 50-step limit leaves room for few pushes, 3 cm world
steps, the controller's gain 1.6 and strokes up to 10 cm; for the tall box, 1 cm world steps
and strokes up to 3 cm, and the stroke stopped at 5 deg of observed tilt, so that the guard
sees the tilt grow (about 4 deg per centimetre pushed) before it passes the 10 deg
threshold. On Meta-World and FetchPush the push GP's prior mean is a push that moves the
object along its own line by part of its depth (``push.mean_gain`` 0.5 and 0.8, chosen on
seeds 100-149): both step limits leave room for few pushes, and a GP of zero mean spends
its first ones learning which way a push moves the object at all; the GP still learns
from the episode's own pushes alone (docs/external.md).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ocgp.experiments.push.config import PushConfig
from ocgp.experiments.push.episode import PushEpisode, make_push_model, planar, run_push
from ocgp.experiments.push.scene import PushScene
from ocgp.geometry.pushes import PushGeometry
from ocgp.planning.push_mpc import PushDecision, PushMPC
from ocgp.planning.push_scripted import ScriptedPusher

__all__ = ["WORLD_DEFAULTS", "ExternalPushEpisode", "YawFree", "resample", "run_world_push",
           "world_overrides"]

OBJECT_NAMES = {"metaworld-push": "puck", "fetch-push": "block", "fetch-tallbox": "tallbox"}
"""The object each world brings (``metrics.json``: ``object``)."""

TIPPABLE = ("fetch-tallbox",)
"""The worlds whose object may tip: there a tip violation or a fall fails the episode, as on
ocgp's table; elsewhere (a 4 cm puck, a 5 cm cube) the tilt is recorded, not judged."""

_COMMON = ("push.goal_tol_m=0.03", "push.goal_tol_deg=180.0")
WORLD_DEFAULTS: dict[str, tuple[str, ...]] = {
    "metaworld-push": _COMMON + ("external.env_steps_per_step=4", "push.mean_gain=0.5"),
    "fetch-push": _COMMON + ("external.max_step_m=0.03", "external.gain=1.6",
                             "mpc.depth_max_m=0.1", "push.mean_gain=0.8"),
    "fetch-tallbox": _COMMON + ("external.max_step_m=0.01", "external.gain=1.6",
                                "mpc.depth_max_m=0.03", "push.retreat_margin_deg=5.0"),
}
"""Per world, the ``--set`` overrides its runs start from (module docstring)."""


def world_overrides(world: str) -> list[str]:
    """The ``--set`` overrides a run on ``world`` starts from (none for the table)."""
    return list(WORLD_DEFAULTS.get(world, ()))


def resample(path: np.ndarray, spacing: float) -> np.ndarray:
    """``path (k, 2)``'s first vertex, then points every ``spacing`` (m) of arc length along
    it, and its last vertex."""
    pts = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    seg = np.hypot(*np.diff(pts, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(cum[-1])
    if total < 1e-9:
        return pts[:1]
    marks = np.arange(spacing, total, spacing)
    marks = marks[marks < total - 0.25 * spacing]  # no sliver of a last move
    at = np.concatenate([[0.0], marks, [total]])
    return np.column_stack([np.interp(at, cum, pts[:, 0]), np.interp(at, cum, pts[:, 1])])


class YawFree:
    """A planner whose goal yaw is the object's own at every decision: the environment
    judges the position only, so no push is spent on turning the object."""

    def __init__(self, planner: PushMPC | ScriptedPusher) -> None:
        self.planner = planner

    def decide(self, ee_xy: np.ndarray, state: np.ndarray) -> PushDecision:
        """The planner's decision with its goal's yaw set to ``state``'s."""
        goal = np.array(self.planner.goal, dtype=np.float64)
        goal[2] = float(state[2])
        self.planner.goal = goal
        return self.planner.decide(ee_xy, state)


class ExternalPushEpisode(PushEpisode):
    """:class:`PushEpisode` through an external world (module docstring)."""

    def __init__(self, cfg: PushConfig) -> None:  # noqa: D107 - the class says it
        from ocgp.world.external import make_world

        self.cfg = cfg
        self._cpu0 = time.process_time()
        self.expert = cfg.model == "scripted" and cfg.world == "metaworld-push"
        # the expert starts where the environment's reset leaves the hand, as in the package
        self.world: Any = make_world(cfg.world, seed=cfg.seed, approach=not self.expert,
                                     **cfg.external.world_options())
        self.obs = self.world.reset(seed=cfg.seed)
        self._env_success = False
        self._stroking = False
        desc = self.world.description
        shape = self.world.backend.object_shape
        start = planar(self.obs.object_poses[0])
        task = self.world.task
        goal = np.array([task.goal[0], task.goal[1], start[2]])
        text = (f"{cfg.world}: the {OBJECT_NAMES[cfg.world]} from ({start[0]:.3f}, "
                f"{start[1]:.3f}) to the environment's goal ({goal[0]:.3f}, {goal[1]:.3f}), "
                f"{float(np.hypot(*(goal[:2] - start[:2]))):.3f} m away; success within "
                f"{task.success_radius:g} m in {task.step_limit} environment steps")
        self.scene = PushScene((), shape, start, goal, np.array(self.obs.ee_xy), text)
        self.threshold = math.radians(cfg.push.threshold_deg)
        self.ee_height, self.max_step = desc.ee_height, desc.max_step
        self.geometry = PushGeometry(shape, desc.ee_radius, standoff=cfg.push.standoff_m)
        self.model: Any = make_push_model(cfg, self.geometry, start)
        self.tips = None
        self.bound = None
        rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 25]))
        if cfg.model == "scripted":
            self.planner: Any = None
        else:
            self.planner = YawFree(PushMPC(self.model, self.geometry, goal, cfg.push.goal_tol_m,
                                           cfg.push.goal_tol_deg, desc.workspace, cfg.mpc,
                                           rng))
        self.steps: dict[str, list[Any]] = {}
        self.pushes: dict[str, list[Any]] = {}
        self.end_reason = ""
        self.push_log: Any = None
        self._record_step(-1)

    def close(self) -> None:
        """Close the environment."""
        self.world.close()

    # ------------------------------------------------------------------ the judge
    def _record_step(self, push_index: int) -> None:
        super()._record_step(push_index)
        extras = self.world.evaluation.truth().extras
        self._env_success = self._env_success or bool(extras["env_success"])
        self.steps.setdefault("env_steps", []).append(np.asarray(extras["env_steps"]))
        self.steps.setdefault("env_success", []).append(np.asarray(bool(extras["env_success"])))

    def halt_reason(self) -> str:
        """The environment's success signal, its step limit, or the cap on world steps."""
        if self._env_success:
            return "the environment's success signal"
        if self.world.truncated:
            return f"the environment's step limit of {self.world.backend.step_limit}"
        return super().halt_reason()

    # ------------------------------------------------------------------ moving
    def waypoints(self, path: np.ndarray) -> np.ndarray:
        """Targets ``max_step`` apart along the polyline (by arc length, its last vertex
        kept): the way round the object is an arc of short chords, and a step per chord
        would spend the environment's step limit on them. A stroke is one straight piece,
        so it stays straight; on a tippable object it goes at half the step
        (:data:`TIPPABLE`), so that the box is met slowly."""
        return resample(path, self.max_step * (0.5 if self._stroking else 1.0))

    def _follow(self, path: np.ndarray, push_index: int, guard: bool = False) -> bool:
        self._stroking = guard and self.cfg.world in TIPPABLE
        try:
            return super()._follow(path, push_index, guard)
        finally:
            self._stroking = False

    def tilt_alarm(self, level: float) -> bool:
        """An observed tip angle above ``level``; on a tippable object (:data:`TIPPABLE`)
        also one that would pass it at the next world step if it grew as much as it did in
        the last (the tall box tips about 4 deg per centimetre pushed, and keeps going a
        little after the push stops)."""
        if self.cfg.world not in TIPPABLE:
            return super().tilt_alarm(level)
        tips = self.steps["tips_obs"]
        now = float(np.max(tips[-1]))
        rise = max(now - float(np.max(tips[-2])), 0.0) if len(tips) > 1 else 0.0
        return now + rise > level

    def retract_point(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """``push.standoff_m`` back along the stroke from where the end effector is: the way
        round to the next stroke starts out from the object anyway."""
        d = end - start
        d = d / max(float(np.hypot(*d)), 1e-12)
        out: np.ndarray = self.obs.ee_xy - self.cfg.push.standoff_m * d
        return out

    # ------------------------------------------------------------------ the loop
    def run(self) -> None:
        """The push loop (``oc``, ``fs``), or the scripted policy (``scripted``)."""
        if self.planner is not None:
            super().run()
            if self.end_reason == "at the goal (observed)" and not self.halt_reason():
                # the planner's tolerance is met, the environment has not judged since (a
                # goal within reach at the reset, before any environment step): hold still
                # one world step, so that it does
                self._step(np.array(self.obs.ee_xy), -1)
            if not self.end_reason.startswith("the environment") and self.halt_reason():
                self.end_reason = self.halt_reason()
            return
        if self.expert:
            from metaworld.policies import SawyerPushV3Policy

            policy = SawyerPushV3Policy()
            while not self.halt_reason():
                action = policy.get_action(self.world.controls.raw_observation())
                self.obs = self.world.controls.raw_step(np.clip(action, -1.0, 1.0))
                self._record_step(-1)
        else:
            from ocgp.world.external.baselines import ScriptedPusher as TargetPusher

            pusher = TargetPusher()
            goal = self.scene.goal[:2]
            while not self.halt_reason():
                target = pusher.target(self.world, self.obs.ee_xy,
                                       self.obs.object_poses[0, :2], goal)
                self._step(target, -1)
        self.end_reason = self.halt_reason()

    def final_frame(self) -> tuple[np.ndarray | None, str]:
        """An RGB frame of the environment now and ``"written"``, or None and why not (no
        OpenGL context: set ``MUJOCO_GL=egl``); never raises."""
        try:
            from ocgp.world.external.render import render_frame

            return render_frame(self.world), "written"
        except Exception as exc:  # noqa: BLE001 - a frame never loses the episode
            return None, f"unavailable: {type(exc).__name__}: {exc}"

    # ------------------------------------------------------------------ results
    def arrays(self) -> dict[str, np.ndarray]:
        out = super().arrays()
        out["env_goal"] = np.array(self.world.task.goal)
        return out

    def metrics(self, wall_s: float) -> dict[str, Any]:
        """The push task's metrics, judged by the environment (module docstring)."""
        out = super().metrics(wall_s)
        truth = self.world.evaluation.truth()
        goal3 = np.array(self.world.task.goal)
        pushes = self.planner is not None
        tip_judged = self.cfg.world in TIPPABLE
        out.update({
            "success": bool(self._env_success and (not tip_judged or (
                out["violations"] == 0 and out["fallen"] == 0))),
            "tip_judged": tip_judged,
            "env_success": bool(self._env_success),
            "env_steps": int(truth.extras["env_steps"]),
            "env_step_limit": int(truth.extras["env_step_limit"]),
            "final_distance_m": round(float(np.linalg.norm(truth.object_poses[0, :3]
                                                           - goal3)), 5),
            "final_yaw_err_deg": None,  # yaw free: the environment does not judge it
            "pushes": out["pushes"] if pushes else None,
            "learning_pushes": out["learning_pushes"] if pushes else None,
            "exploratory_pushes": out["exploratory_pushes"] if pushes else None,
            "cpu_s": round(time.process_time() - self._cpu0, 2),
            "world": self.cfg.world, "object": OBJECT_NAMES[self.cfg.world],
            "policy": ("Meta-World's SawyerPushV3Policy" if self.expert
                       else "ocgp.world.external.baselines.ScriptedPusher"
                       if not pushes else f"PushMPC on {self.cfg.model}"),
        })
        return out


def run_world_push(cfg: PushConfig, out: str | Path | None, overwrite: bool = False,
                   progress: bool = True) -> dict[str, Any]:
    """:func:`~ocgp.experiments.push.episode.run_push` in ``cfg.world``: on ocgp's table as
    there, in an external world through :class:`ExternalPushEpisode` (its package and MuJoCo
    checked first, before the run directory is made)."""
    if cfg.world == "table":
        return run_push(cfg, out, overwrite=overwrite, progress=progress)
    from ocgp.world.external.registry import require_world

    require_world(cfg.world)
    frames: list[tuple[np.ndarray | None, str]] = []

    class _Framed(ExternalPushEpisode):
        def close(self) -> None:
            if cfg.figures and out is not None:
                frames.append(self.final_frame())
            super().close()

    metrics = run_push(cfg, out, overwrite=overwrite, progress=progress, episode_class=_Framed)
    if frames and out is not None:
        _write_frame(Path(out), metrics, *frames[0])
    return metrics


def _write_frame(out: Path, metrics: dict[str, Any], frame: np.ndarray | None,
                 status: str) -> None:
    """``out/frame.png`` (the environment at the episode's end) and its status in
    ``metrics.json`` (``frame``)."""
    import json

    from ocgp.io.atomic import atomic_write_text

    if frame is not None:
        try:
            import imageio.v3 as iio

            iio.imwrite(out / "frame.png", frame)
        except Exception as exc:  # noqa: BLE001
            status = f"unavailable: {type(exc).__name__}: {exc}"
    metrics["frame"] = status
    path = out / "metrics.json"
    data = {**json.loads(path.read_text()), "frame": status}  # as RunDir wrote it, and this
    atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False, ensure_ascii=False)
                      + "\n")
