"""The camera estimator: object poses fitted to rendered depth and segmentation.

:func:`fit_cylinder` fits the pose of a cylinder of known radius and height (a bottle,
:class:`ocgp.sim.ObjectSpec`) to points of its visible surface: robust least squares (a soft
L1 loss, 2 mm scale) of the points' distances to the cylinder's surface (its exact signed
distance, side and caps), over the base centre ``(x, y, z)`` and the two tilt components
``(rx, ry)`` of a world-frame rotation of the axis. A view from one side is enough: the known
radius and the curvature of the visible arc fix the axis behind it, and the top cap (seen from
the raised scene cameras) fixes the height and the tilt.

The yaw of an axisymmetric object is unobservable: its surface looks the same at every yaw.
The fitted orientation keeps the yaw of the ``reference`` orientation (the previous estimate,
or 0) and reports the yaw variance ``pi^2 / 3`` rad^2 (:data:`YAW_VAR`, a yaw uniform on a
full turn), so that no consumer mistakes it for a measurement.

The covariance of the position and tilt is the fit's (``s^2 (J^T J)^-1`` at the solution,
``s`` the residuals' RMS), floored at :data:`POSITION_FLOOR_M` and :data:`TILT_FLOOR_DEG`: with
thousands of pixels the formal covariance is far below the errors of the pixel grid and of
MuJoCo's faceted cylinders, which the floors (twice the errors measured on the tabletop,
``benchmarks/camera_fit.py``, docs/perception.md) stand for.

:class:`CameraEstimator` renders a scene camera (:class:`ocgp.sim.depth.DepthCamera`), fits
every object and reports an object unseen when fewer than ``min_points`` of its pixels are
drawn or the fit leaves an RMS residual above ``max_rms`` (a partly hidden or merged view).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from ocgp.errors import InvalidInputError
from ocgp.geometry import check_pose
from ocgp.geometry.quaternions import quat_from_axis_angle, quat_multiply, z_axis
from ocgp.sim.depth import DepthCamera
from ocgp.sim.visibility import camera_id

__all__ = [
    "POSITION_FLOOR_M",
    "TILT_FLOOR_DEG",
    "YAW_VAR",
    "CameraEstimator",
    "CameraMeasurement",
    "CylinderFit",
    "fit_cylinder",
]

Float = NDArray[np.float64]

YAW_VAR = math.pi**2 / 3.0
"""Yaw variance (rad^2) reported for an axisymmetric object: that of a yaw uniform on a turn."""

POSITION_FLOOR_M = 0.0005
"""Smallest position standard deviation (m) reported by a fit: twice the p95 error measured on
the rendered tabletop (0.25 mm, ``benchmarks/camera_fit.py``), most of it a bias from MuJoCo
drawing a cylinder as a 28-sided prism (its faces lie up to 0.6 % inside the radius), which
the fit's formal covariance leaves out."""

TILT_FLOOR_DEG = 0.2
"""Smallest tilt standard deviation (deg) reported by a fit: over twice the largest tip error
measured there (0.08 deg)."""

_MAX_FIT_POINTS = 600
"""Points a fit uses at most (an even subsample): the errors measured with 600 and with 1500
are the same to 0.01 mm (``benchmarks/camera_fit.py``), and the fit costs less."""


@dataclass(frozen=True)
class CylinderFit:
    """A fitted cylinder pose: ``pose (7,)`` of its base centre (world, the body frame of a
    bottle), ``cov (6, 6)`` of the pose error ``[dx, dy, dz, rx, ry, rz]`` (m^2, rad^2, world
    frame; ``rz`` the unobservable yaw), ``rms`` residual (m) and ``n_points`` used."""

    pose: Float
    cov: Float
    rms: float
    n_points: int


def _rotvec_quat(rx: float, ry: float) -> Float:
    angle = math.hypot(rx, ry)
    if angle == 0.0:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return quat_from_axis_angle(np.array([rx / angle, ry / angle, 0.0]), np.array(angle))


def _signed_distance(points: Float, base: Float, axis: Float, radius: float,
                     height: float) -> Float:
    """``(K,)`` signed distance (m) of ``points`` to the capped cylinder (negative inside)."""
    q = points - base
    t = q @ axis
    radial = np.linalg.norm(q - t[:, None] * axis, axis=1)
    dx = radial - radius
    dz = np.abs(t - 0.5 * height) - 0.5 * height
    out: Float = np.minimum(np.maximum(dx, dz), 0.0) + np.hypot(np.maximum(dx, 0.0),
                                                                 np.maximum(dz, 0.0))
    return out


def fit_cylinder(points: ArrayLike, radius: float, height: float, *,
                 viewpoint: ArrayLike | None = None,
                 reference: ArrayLike | None = None) -> CylinderFit:
    """Fit a cylinder of ``radius`` and ``height`` (m) to its surface ``points (K, 3)``.

    Args:
        points: world points on the visible surface (at least 10).
        radius, height: the cylinder's known size (m).
        viewpoint: ``(3,)`` where the points were seen from (the camera); the start of the
            fit puts the axis behind the points, away from it. None: the points' centroid is
            taken as the axis's.
        reference: ``(7,)`` a pose whose orientation starts the fit and whose yaw the result
            keeps (the previous estimate); None: upright, yaw 0.

    Returns:
        :class:`CylinderFit` (see the module docstring for the covariance).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 10 or not np.all(np.isfinite(pts)):
        raise InvalidInputError(
            f"points must be a finite (K, 3) array with K >= 10; got shape {pts.shape}")
    if not (radius > 0 and height > 0):
        raise InvalidInputError(f"radius and height must be > 0; got {radius!r}, {height!r}")
    if len(pts) > _MAX_FIT_POINTS:
        pts = pts[np.linspace(0, len(pts) - 1, _MAX_FIT_POINTS).astype(np.intp)]
    q_ref = (np.array([0.0, 0.0, 0.0, 1.0]) if reference is None
             else check_pose(reference, "reference")[3:])
    centroid = pts.mean(axis=0)
    start_xy = centroid[:2].copy()
    if viewpoint is not None:
        away = centroid[:2] - np.asarray(viewpoint, dtype=np.float64)[:2]
        norm = float(np.linalg.norm(away))
        if norm > 0:  # the visible half's centroid lies ~2r/pi in front of the axis
            start_xy += (2.0 / math.pi) * radius * away / norm
    # The base: half the height down the reference axis from the middle, and below the
    # highest point (the top rim) by the axis's height and the rim's rise.
    axis0 = z_axis(q_ref)
    start_xy -= 0.5 * height * axis0[:2]
    top = float(pts[:, 2].max())
    start_base = np.array([*start_xy, top - height * axis0[2]
                           - radius * math.hypot(axis0[0], axis0[1])])

    def orientation(rx: float, ry: float) -> Float:
        return quat_multiply(_rotvec_quat(rx, ry), q_ref)

    def residuals(theta: Float) -> Float:
        axis = z_axis(orientation(theta[3], theta[4]))
        return _signed_distance(pts, theta[:3], axis, radius, height)

    x0 = np.concatenate([start_base, [0.0, 0.0]])
    sol = least_squares(residuals, x0, loss="soft_l1", f_scale=0.002, method="trf",
                        x_scale=np.array([0.01, 0.01, 0.01, 0.1, 0.1]))
    theta = sol.x
    res = residuals(theta)
    rms = float(np.sqrt(np.mean(res**2)))
    jac = sol.jac
    dof = max(len(res) - 5, 1)
    s2 = float(np.sum(res**2)) / dof
    try:
        cov5 = s2 * np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        cov5 = np.diag([np.inf] * 5)
    cov = np.zeros((6, 6))
    cov[:5, :5] = cov5
    floors = np.array([POSITION_FLOOR_M] * 3 + [math.radians(TILT_FLOOR_DEG)] * 2) ** 2
    idx = np.arange(5)
    cov[idx, idx] = np.maximum(cov[idx, idx], floors)
    cov[5, 5] = YAW_VAR
    q = orientation(theta[3], theta[4])
    q = q / np.linalg.norm(q)
    return CylinderFit(np.concatenate([theta[:3], q]), cov, rms, len(pts))


@dataclass(frozen=True)
class CameraMeasurement:
    """One view's estimate of ``N`` objects: ``poses (N, 7)`` (NaN where unseen), ``cov (N, 6,
    6)``, ``seen (N,)`` bool, ``n_points (N,)`` pixels drawn, ``rms (N,)`` fit residual (m;
    NaN where not fitted). :attr:`measured` is what :meth:`Perception.update` takes."""

    poses: Float
    cov: Float
    seen: NDArray[np.bool_]
    n_points: NDArray[np.int64]
    rms: Float

    @property
    def measured(self) -> tuple[Float, Float]:
        """``(poses, cov)``, the ``measured`` argument of
        :meth:`ocgp.world.perception.Perception.update`."""
        return self.poses, self.cov


class CameraEstimator:
    """Object poses from one scene camera's depth and segmentation, every step.

    Args:
        model, data: the MuJoCo model and its data (the environment's ``env.model``,
            ``env.data``; read, never changed).
        camera: the scene camera (``"oblique"``, ``"top"``, ...).
        object_geoms: ``(N,)`` the objects' cylinder geom ids (``env.physics.object_geoms``).
        radii, heights: ``(N,)`` their known sizes (m; ``ObjectSpec.radius``, ``.height``).
        height, width: the rendered frame's size (pixels).
        min_points: fewer drawn pixels than this and the object is unseen.
        max_rms: a fit leaving a larger RMS residual (m) is reported unseen.

    Raises:
        RenderUnavailableError: no OpenGL context (one line; the other perception options
            still run without this estimator).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, camera: str,
                 object_geoms: ArrayLike, radii: ArrayLike, heights: ArrayLike, *,
                 height: int = 480, width: int = 640, min_points: int = 50,
                 max_rms: float = 0.003) -> None:
        self.geoms = np.asarray(object_geoms, dtype=np.intp)
        n = len(self.geoms)
        self.radii = np.asarray(radii, dtype=np.float64)
        self.heights = np.asarray(heights, dtype=np.float64)
        if self.radii.shape != (n,) or self.heights.shape != (n,):
            raise InvalidInputError(
                f"radii and heights must have shape ({n},) like object_geoms; got "
                f"{self.radii.shape} and {self.heights.shape}")
        if min_points < 10:
            raise InvalidInputError(f"min_points must be >= 10; got {min_points!r}")
        self._cam_id = camera_id(model, camera)
        self.model, self.data, self.camera = model, data, camera
        self.min_points, self.max_rms = int(min_points), float(max_rms)
        self._camera = DepthCamera(model, height=height, width=width)
        self._last = np.full((n, 7), np.nan)

    def estimate(self, reference: ArrayLike | None = None) -> CameraMeasurement:
        """Render, segment and fit every object now.

        ``reference (N, 7)``: poses whose orientations start the fits and whose yaws the
        results keep (e.g. the scene's known poses at the start). None: each object's last
        fit by this estimator, or upright with yaw 0 before its first."""
        n = len(self.geoms)
        if reference is None:
            ref = self._last
        else:
            ref = np.asarray(reference, dtype=np.float64)
            if ref.shape != (n, 7):
                raise InvalidInputError(f"reference has shape {ref.shape}; expected ({n}, 7)")
            check_pose(ref, "reference")
        clouds = self._camera.object_points(self.data, self.camera, self.geoms)
        viewpoint = self.data.cam_xpos[self._cam_id].copy()
        poses = np.full((n, 7), np.nan)
        cov = np.full((n, 6, 6), np.nan)
        seen = np.zeros(n, dtype=bool)
        rms = np.full(n, np.nan)
        counts = np.array([len(c) for c in clouds], dtype=np.int64)
        for i, cloud in enumerate(clouds):
            if len(cloud) < self.min_points:
                continue
            start = ref[i] if np.all(np.isfinite(ref[i])) else None
            fit = fit_cylinder(cloud, float(self.radii[i]), float(self.heights[i]),
                               viewpoint=viewpoint, reference=start)
            rms[i] = fit.rms
            if fit.rms <= self.max_rms:
                poses[i], cov[i], seen[i] = fit.pose, fit.cov, True
                self._last[i] = fit.pose
        return CameraMeasurement(poses, cov, seen, counts, rms)

    def close(self) -> None:
        """Free the GL context."""
        self._camera.close()
