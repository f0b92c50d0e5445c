"""Perception in the loop: what a tracker reports of the objects' poses, not the truth.

:class:`Perception` turns the true object poses of every world step (or a camera estimator's
measurement of them, :mod:`ocgp.world.camera`) into a :class:`PoseEstimate`: the poses the
learner and the planner may see, their covariance, which objects are seen and how long ago
each was, and the tip angles computed from the estimated poses with their variance. It models
four things, each off at its default (:class:`PerceptionConfig`):

* **noise**: fresh Gaussian noise every step on x and y (``pose_noise_m``), on the yaw
  (``yaw_noise_deg``) and on the two tilt components of the orientation (``tilt_noise_deg``);
  the reported covariance is this noise model's, diagonal in ``[dx, dy, dz, rx, ry, rz]``;
* **latency**: the estimate delivered at a step is the one measured ``latency_steps`` steps
  before (at :meth:`Perception.reset` the delay line is filled with the first);
* **occlusion**: an object reported unseen (``seen=False``, e.g. from
  :func:`ocgp.sim.visibility.visible_objects`) keeps its last estimate while its covariance
  grows by ``unseen_growth_m`` and ``unseen_growth_deg`` (standard deviations) per step;
* **the estimator**: ``"truth"`` perturbs the true poses; ``"camera"`` takes the measured
  ``(poses, cov)`` of :class:`ocgp.world.camera.CameraEstimator` in their place.

Frames and units: poses are world-frame ``[x, y, z, qx, qy, qz, qw]`` (m, scalar-last unit
quaternion), as :mod:`ocgp.geometry` has them. A pose error is ``[dx, dy, dz, rx, ry, rz]``: a
world-frame translation (m) and a small world-frame rotation vector (rad), applied as
``q_est = exp([rx, ry, rz]) * q_true``; so ``rz`` is the yaw about world z and ``rx, ry`` tilt
the body's axis. Covariances are of this error, in m^2, rad^2.

The noise comes from the perception's own generator, seeded from ``seed`` through its own
:class:`numpy.random.SeedSequence` key, so that it never draws from, and is not correlated
with, any other stream seeded with the same number (the scene's, the tip sensor's). Every
update draws the noise of every object, seen or not, so that the noise of one object at one
step is the same with occlusion on and off.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError
from ocgp.geometry import check_pose, tip_angle
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply, z_axis
from ocgp.io.config import config_class, setting

__all__ = [
    "PERCEPTION_STREAM",
    "Z_STD",
    "Perception",
    "PerceptionConfig",
    "PoseEstimate",
    "tip_variance",
]

Float = NDArray[np.float64]
Bool = NDArray[np.bool_]

PERCEPTION_STREAM = 0x70657263
"""Spawn key of the perception's noise stream (``"perc"``): ``SeedSequence(seed,
spawn_key=(PERCEPTION_STREAM,))``, apart from every ``default_rng(seed)`` of the same seed."""

Z_STD = 1e-4
"""Standard deviation (m) reported for z: the noise model draws none (a tracker of objects on
a table knows their height), and a 0.1 mm floor keeps the covariance positive definite."""


@config_class
class PerceptionConfig:
    """What the robot's perception of the objects adds to the truth (``perception.*``).

    Every option is off at its default, and then the estimate is the true pose exactly
    (:attr:`active` is False and nothing is drawn). Once any option is set, the tip angles
    come from the estimated poses, whose tilt carries ``tilt_noise_deg`` (0.57 deg, the
    simulated tip sensor's default noise, ``obs_noise_deg``; an experiment's own
    ``obs_noise_deg`` does not reach it). The angle of a noisy tilt is not the sensor's
    angle plus noise: for an upright object it is the length of a 2-D Gaussian vector, always
    positive (mean 0.71 deg, RMS 0.81 deg at 0.57 deg), where ``tip_var`` reports
    ``tilt_noise^2``; a tilted object's is unbiased with that variance.

    The unseen growth defaults are one step of a push, as a random walk: the end effector
    moves at most 2 cm a step (the task's ``max_step``), so an occluded object that is being
    pushed moves at most that far, and a push of 2 cm at the end-effector height of 0.12 m
    tilts a bottle by atan(0.02 / 0.12) = 9.5 deg; a growth of 1 cm and 5 deg per step puts
    those at two standard deviations. An unseen object that nothing touches moves less, so
    these are conservative, as a safe planner needs.
    """

    pose_noise_m: float = setting(default=0.0, ge=0, le=0.1, unit="m",
                                  help="std of the estimated x and y (each)")
    yaw_noise_deg: float = setting(default=0.0, ge=0, lt=90, unit="deg",
                                   help="std of the estimated yaw (about world z)")
    tilt_noise_deg: float = setting(
        default=0.57, ge=0, lt=90, unit="deg",
        help="std of each of the two tilt components of the estimated orientation (used "
             "only when perception is active)")
    latency_steps: int = setting(default=0, ge=0, le=1000,
                                 help="steps between a measurement and its delivery")
    occlusion: bool = setting(
        default=False,
        help="objects hidden from the camera (ray casts) keep their last estimate, with "
             "growing covariance")
    estimator: Literal["truth", "camera"] = setting(
        default="truth",
        help="truth (true poses plus the noise) | camera (poses fitted to rendered depth "
             "and segmentation)")
    camera: str = setting(default="oblique",
                          help="scene camera that looks: top | oblique | behind | side")
    unseen_growth_m: float = setting(
        default=0.01, ge=0, le=0.1, unit="m",
        help="std added to x, y and z per step an object stays unseen (a random walk)")
    unseen_growth_deg: float = setting(
        default=5.0, ge=0, lt=90, unit="deg",
        help="std added to each orientation component per step an object stays unseen")
    tracker: Literal["none", "static"] = setting(
        default="none",
        help="none (each step's estimate as measured) | static (fuse the estimates of "
             "objects nothing touched over time: ocgp.world.tracking)")
    tracker_drift_m: float = setting(
        default=1e-4, ge=0, le=0.1, unit="m",
        help="static tracker: random-walk std per step of a resting object's position")
    tracker_drift_deg: float = setting(
        default=0.1, ge=0, lt=90, unit="deg",
        help="static tracker: random-walk std per step of a resting object's yaw")
    tracker_contact: Literal["fuse", "restart"] = setting(
        default="fuse",
        help="static tracker, an object the end effector may push: fuse (keep fusing, with "
             "tracker_contact_drift_* more drift and a 99 % gate) | restart (take the "
             "measurement)")
    tracker_contact_drift_m: float = setting(
        default=5e-4, ge=0, le=0.1, unit="m",
        help="static tracker, fuse: extra random-walk std per step of a touched object's "
             "position")
    tracker_contact_drift_deg: float = setting(
        default=0.5, ge=0, lt=90, unit="deg",
        help="static tracker, fuse: the same for its yaw")
    tracker_contact_geometry: bool = setting(
        default=False,
        help="static tracker: the end effector's own position (the robot knows it) keeps "
             "every estimate out of the pusher's disc, the solid it cannot overlap "
             "(estimate projection; docs/perception.md)")
    tracker_confirm_steps: int = setting(
        default=1, ge=1, le=100,
        help="static tracker: measurements in a row outside the gate before an object starts "
             "over (1: the first; 2: a single outlier is set aside)")
    tracker_contact_slack_m: float = setting(
        default=1e-3, ge=0, le=0.05, unit="m",
        help="static tracker, contact geometry: overlap with the pusher allowed before an "
             "estimate is moved (the contacts' softness and the tilt's noise)")

    @property
    def active(self) -> bool:
        """Whether perception changes anything: False only when every sensing option is its
        default. The tracker's settings do not count: a tracker of exact poses has nothing
        to fuse, and it must not switch the noisy tilt and the estimated tips on."""
        sensing = {k: v for k, v in vars(self).items() if not k.startswith("tracker")}
        default = {k: v for k, v in vars(PerceptionConfig()).items()
                   if not k.startswith("tracker")}
        return sensing != default

    def noise_std(self) -> Float:
        """``(6,)`` standard deviations of ``[dx, dy, dz, rx, ry, rz]`` (m, rad) of one
        measurement by the ``"truth"`` estimator (zeros when perception is not active)."""
        if not self.active:
            return np.zeros(6)
        tilt = math.radians(self.tilt_noise_deg)
        return np.array([self.pose_noise_m, self.pose_noise_m, Z_STD, tilt, tilt,
                         math.radians(self.yaw_noise_deg)])

    def growth_var(self) -> Float:
        """``(6,)`` variance added to the covariance's diagonal per step an object stays
        unseen (m^2, rad^2)."""
        g = math.radians(self.unseen_growth_deg)
        return np.array([self.unseen_growth_m] * 3 + [g] * 3) ** 2


@dataclass(frozen=True)
class PoseEstimate:
    """What perception reports of ``N`` objects at one step (arrays are read-only).

    Attributes:
        poses: ``(N, 7)`` estimated world poses ``[x, y, z, qx, qy, qz, qw]``.
        cov: ``(N, 6, 6)`` covariance of the world-frame pose error ``[dx, dy, dz, rx, ry,
            rz]`` (m^2, rad^2; see the module docstring).
        seen: ``(N,)`` bool, the object was seen in the measurement delivered now.
        age_steps: ``(N,)`` int, steps since the object was last seen, in the delivered
            stream (0 when seen; the measurement itself is ``latency_steps`` older still).
        tip_angles: ``(N,)`` tip angles (rad) of the estimated poses (the angle between the
            body's z axis and world z, :func:`ocgp.geometry.tip_angle`).
        tip_var: ``(N,)`` variance (rad^2) of those tip angles from the tilt covariance
            (:func:`tip_variance`).
    """

    poses: Float
    cov: Float
    seen: Bool
    age_steps: NDArray[np.int64]
    tip_angles: Float
    tip_var: Float

    def __post_init__(self) -> None:
        for name in ("poses", "cov", "seen", "age_steps", "tip_angles", "tip_var"):
            value = np.array(getattr(self, name))
            value.setflags(write=False)
            object.__setattr__(self, name, value)


def tip_variance(poses: Float, cov: Float) -> Float:
    """``(N,)`` first-order variance (rad^2) of the tip angles of ``poses (N, 7)`` under the
    world-frame rotation covariance ``cov[:, 3:5, 3:5]`` of ``cov (N, 6, 6)``.

    A world rotation ``[rx, ry, rz]`` moves the body axis ``a`` by ``r x a``; the tip angle
    ``acos(a_z)`` changes by ``g . [rx, ry]`` with ``g = [-a_y, a_x] / sin(tip)``, a unit
    vector (``rz``, the yaw, leaves it alone). Upright, where ``g`` is undefined, it is the
    mean of the tilt block's two variances (the exact value for an isotropic tilt).
    """
    axis = z_axis(poses[:, 3:7])
    horizontal = np.hypot(axis[:, 0], axis[:, 1])
    tilt = cov[:, 3:5, 3:5]
    upright = horizontal < 1e-9
    safe = np.where(upright, 1.0, horizontal)
    g = np.stack([-axis[:, 1], axis[:, 0]], axis=1) / safe[:, None]
    out: Float = np.where(upright, 0.5 * np.trace(tilt, axis1=1, axis2=2),
                          np.einsum("ni,nij,nj->n", g, tilt, g))
    return out


def _perturb(poses: Float, error: Float) -> Float:
    """``poses (N, 7)`` moved by world-frame errors ``error (N, 6)`` (module docstring)."""
    out = poses.copy()
    out[:, :3] += error[:, :3]
    angle = np.linalg.norm(error[:, 3:], axis=1)
    axis = error[:, 3:] / np.where(angle > 0, angle, 1.0)[:, None]
    rot = quat_from_axis_angle(axis, angle)
    q = quat_multiply(rot, poses[:, 3:])
    out[:, 3:] = q / np.linalg.norm(q, axis=1, keepdims=True)
    return out


@dataclass(frozen=True)
class _Measured:
    """One step's measurement after occlusion handling, before the delay line."""

    poses: Float
    cov: Float
    seen: Bool
    age: NDArray[np.int64]


class Perception:
    """Pose estimates of ``n_objects`` objects, one :meth:`update` per world step.

    Args:
        config: the options (:class:`PerceptionConfig`).
        n_objects: how many objects every call reports.
        seed: seed of the noise (its own stream, see the module docstring).

    Same ``config``, ``seed`` and inputs give identical estimates; with ``config.active``
    False every estimate is the input truth, bit for bit, with zero covariance.
    """

    def __init__(self, config: PerceptionConfig, n_objects: int, seed: int) -> None:
        if not isinstance(config, PerceptionConfig):
            raise InvalidInputError(
                f"config must be a PerceptionConfig; got {type(config).__name__}")
        if isinstance(n_objects, bool) or not isinstance(n_objects, int | np.integer) \
                or n_objects < 0:
            raise InvalidInputError(f"n_objects must be an int >= 0; got {n_objects!r}")
        self.config = config
        self.n_objects = int(n_objects)
        self._std = config.noise_std()
        self._draw_std = self._std * [1, 1, 0, 1, 1, 1]  # z: reported (Z_STD), never drawn
        self._growth = config.growth_var()
        self._seed(seed)
        self._line: deque[_Measured] = deque(maxlen=config.latency_steps + 1)
        self._last: _Measured | None = None

    def _seed(self, seed: int) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise InvalidInputError(f"seed must be an int >= 0; got {seed!r}")
        self._rng = np.random.default_rng(
            np.random.SeedSequence(int(seed), spawn_key=(PERCEPTION_STREAM,)))

    # ------------------------------------------------------------------ the per-step API
    def reset(self, true_poses: ArrayLike, seen: ArrayLike | None = None,
              measured: tuple[ArrayLike, ArrayLike] | None = None, *,
              seed: int | None = None) -> PoseEstimate:
        """Start an episode: the first measurement fills the delay line; returns it.

        An object unseen at reset has no earlier estimate: it gets the truth plus the noise
        (the scene is known at the start, as the experiments' initial models take it), with
        ``seen`` False. ``seed`` restarts the noise stream (otherwise it runs on)."""
        if seed is not None:
            self._seed(seed)
        self._last = None
        self._line.clear()
        first = self._measure(true_poses, seen, measured)
        for _ in range(self._line.maxlen or 1):
            self._line.append(first)
        return self._deliver()

    def update(self, true_poses: ArrayLike, seen: ArrayLike | None = None,
               measured: tuple[ArrayLike, ArrayLike] | None = None) -> PoseEstimate:
        """One world step: measure, push into the delay line, deliver the oldest.

        Args:
            true_poses: ``(N, 7)`` the objects' true world poses now.
            seen: ``(N,)`` bool, which objects the sensor sees now (None: all; only used
                with ``config.occlusion`` or a camera measurement).
            measured: the camera estimator's ``(poses (N, 7), cov (N, 6, 6))`` in place of
                truth plus noise (rows of unseen objects are not read).
        """
        if self._last is None:
            raise InvalidInputError("Perception.update called before reset")
        self._line.append(self._measure(true_poses, seen, measured))
        return self._deliver()

    # ------------------------------------------------------------------ internals
    def _check(self, true_poses: ArrayLike, seen: ArrayLike | None,
               measured: tuple[ArrayLike, ArrayLike] | None,
               ) -> tuple[Float, Bool, tuple[Float, Float] | None]:
        n = self.n_objects
        truth = np.array(true_poses, dtype=np.float64)  # a copy: the caller may reuse it
        if truth.shape != (n, 7):
            raise InvalidInputError(
                f"true_poses has shape {truth.shape}; expected ({n}, 7) [x y z qx qy qz qw]")
        if n:
            check_pose(truth, "true_poses")  # one line for a bad pose; the input stays as is
        if seen is None:
            flags = np.ones(n, dtype=bool)
        else:
            flags = np.asarray(seen)
            if flags.shape != (n,) or flags.dtype != np.bool_:
                raise InvalidInputError(
                    f"seen must be a ({n},) bool array; got {flags.dtype} {flags.shape}")
        meas = None
        if measured is not None:
            poses, cov = (np.asarray(a, dtype=np.float64) for a in measured)
            if poses.shape != (n, 7) or cov.shape != (n, 6, 6):
                raise InvalidInputError(
                    f"measured must be (poses ({n}, 7), cov ({n}, 6, 6)); got "
                    f"{poses.shape} and {cov.shape}")
            if not np.all(np.isfinite(poses[flags])) or not np.all(np.isfinite(cov[flags])):
                raise InvalidInputError("measured poses and cov of seen objects must be finite")
            meas = (poses, cov)
        return truth, flags, meas

    def _measure(self, true_poses: ArrayLike, seen: ArrayLike | None,
                 measured: tuple[ArrayLike, ArrayLike] | None) -> _Measured:
        truth, flags, meas = self._check(true_poses, seen, measured)
        n = self.n_objects
        if not self.config.active:
            zero = np.zeros((n, 6, 6))
            m = _Measured(truth, zero, np.ones(n, dtype=bool), np.zeros(n, dtype=np.int64))
            self._last = m
            return m
        noise = self._rng.standard_normal((n, 6)) * self._draw_std  # every object, every step
        if not self.config.occlusion and meas is None:
            flags = np.ones(n, dtype=bool)
        cov_noise = np.zeros((n, 6, 6))
        cov_noise[:, range(6), range(6)] = self._std**2
        fresh_poses = _perturb(check_pose(truth, "true_poses"), noise)
        fresh_cov = cov_noise
        if meas is not None:
            fresh_poses = np.where(flags[:, None], meas[0], fresh_poses)
            fresh_cov = np.where(flags[:, None, None], meas[1], cov_noise)
            if n:
                fresh_poses[flags] = check_pose(fresh_poses[flags], "measured poses")
        last = self._last
        if last is None:  # reset: the unseen start from the truth plus the noise
            m = _Measured(fresh_poses, fresh_cov, flags, np.zeros(n, dtype=np.int64))
        else:
            grown = last.cov.copy()
            grown[:, range(6), range(6)] += self._growth
            m = _Measured(np.where(flags[:, None], fresh_poses, last.poses),
                          np.where(flags[:, None, None], fresh_cov, grown),
                          flags, np.where(flags, 0, last.age + 1))
        self._last = m
        return m

    def _deliver(self) -> PoseEstimate:
        m = self._line[0]
        angles = tip_angle(m.poses) if self.n_objects else np.zeros(0)
        return PoseEstimate(poses=m.poses, cov=m.cov, seen=m.seen, age_steps=m.age,
                            tip_angles=angles, tip_var=tip_variance(m.poses, m.cov))
