"""Which objects a scene camera sees: MuJoCo ray casts from the camera to points of each object.

An object is *seen* when at least ``min_fraction`` of the rays from the camera's position to
its sample points hit that object first (any geom of its body: the bottle's cylinder or its
cap), rather than the arm, the pusher, the table or another object. The sample points lie
inside the object's geom, on a 3 x 3 grid across the view: three heights along its axis (0 and
+-``spread`` of its half-height) by three offsets across the line of sight (0 and
+-``spread`` of its radius), so a ray that reaches the object unblocked first meets the
object's own near surface. Casts need no OpenGL (``mujoco.mj_multiRay``), and read the camera
and geom frames as ``data`` has them (call after ``mj_forward`` or a physics step).

Geom types: cylinders, capsules, spheres, ellipsoids and boxes (the tabletop's bottles are
cylinders, :class:`ocgp.sim.ObjectSpec`).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ocgp.errors import InvalidInputError

__all__ = ["camera_id", "object_sample_points", "ray_hits", "visible_objects"]

Float = NDArray[np.float64]

_T = mujoco.mjtGeom
_SUPPORTED = {int(_T.mjGEOM_CYLINDER), int(_T.mjGEOM_CAPSULE), int(_T.mjGEOM_SPHERE),
              int(_T.mjGEOM_ELLIPSOID), int(_T.mjGEOM_BOX)}


def camera_id(model: mujoco.MjModel, camera: str) -> int:
    """The id of the camera named ``camera`` (one line naming the model's cameras if none)."""
    cam = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera))
    if cam < 0:
        names = [model.camera(i).name for i in range(model.ncam)]
        raise InvalidInputError(f"camera={camera!r} is not a camera of the model; it has {names}")
    return cam


def _geom_ids(model: mujoco.MjModel, object_geoms: ArrayLike) -> NDArray[np.intp]:
    geoms = np.asarray(object_geoms)
    if geoms.ndim != 1 or not np.issubdtype(geoms.dtype, np.integer) or (
            len(geoms) and (geoms.min() < 0 or geoms.max() >= model.ngeom)):
        raise InvalidInputError(
            f"object_geoms must be a 1-D array of geom ids in [0, {model.ngeom}); got {geoms!r}")
    for g in geoms:
        if int(model.geom_type[g]) not in _SUPPORTED:
            raise InvalidInputError(
                f"object geom {int(g)} ({model.geom(int(g)).name!r}) has type "
                f"{_T(model.geom_type[g]).name}; expected a cylinder, capsule, sphere, "
                "ellipsoid or box")
    return geoms.astype(np.intp)


def object_sample_points(model: mujoco.MjModel, data: mujoco.MjData, origin: Float,
                         geom: int, spread: float = 0.7) -> Float:
    """``(9, 3)`` world points inside ``geom``: 3 heights along its z axis by 3 offsets
    across the line of sight from ``origin (3,)`` (module docstring)."""
    size = model.geom_size[geom]
    kind = int(model.geom_type[geom])
    if kind in (int(_T.mjGEOM_CYLINDER), int(_T.mjGEOM_CAPSULE)):
        across, along = size[0], size[1]
    elif kind == int(_T.mjGEOM_SPHERE):
        across = along = size[0]
    else:  # box, ellipsoid: half-extents
        across, along = min(size[0], size[1]), size[2]
    centre = data.geom_xpos[geom]
    rot = data.geom_xmat[geom].reshape(3, 3)
    axis = rot[:, 2]
    sight = centre - origin
    side = np.cross(sight, axis)
    norm = np.linalg.norm(side)
    side = rot[:, 0] if norm < 1e-9 else side / norm  # looking down the axis: any side
    side = across * side  # inside: across is the smallest half-extent across the axis
    heights = spread * along * np.array([-1.0, 0.0, 1.0])
    offsets = spread * np.array([-1.0, 0.0, 1.0])
    out: Float = (centre + heights[:, None, None] * axis
                  + offsets[None, :, None] * side).reshape(9, 3)
    return out


def ray_hits(model: mujoco.MjModel, data: mujoco.MjData, origin: Float,
             points: Float) -> tuple[NDArray[np.intp], Float]:
    """Geom ids first hit by rays from ``origin (3,)`` towards ``points (K, 3)`` (-1: none)
    and their distances (m), every geom group counted, the static ones included."""
    vec = np.asarray(points, dtype=np.float64) - origin
    length = np.linalg.norm(vec, axis=1)
    unit = vec / np.where(length > 0, length, 1.0)[:, None]
    k = len(unit)
    geomid = np.full(k, -1, dtype=np.int32)
    dist = np.full(k, -1.0)
    if k:
        mujoco.mj_multiRay(model, data, np.asarray(origin, dtype=np.float64),
                           unit.reshape(-1), None, 1, -1, geomid, dist, None, k, mujoco.mjMAXVAL)
    return geomid.astype(np.intp), dist


def visible_objects(model: mujoco.MjModel, data: mujoco.MjData, camera: str,
                    object_geoms: ArrayLike, *, min_fraction: float = 0.5,
                    spread: float = 0.7) -> NDArray[np.bool_]:
    """``(N,)`` bool: which of the objects (given by their geom ids ``object_geoms (N,)``)
    ``camera`` sees.

    Args:
        model, data: the MuJoCo model and its current state (frames computed).
        camera: a camera name of the model (the tabletop's: top, oblique, behind, side).
        object_geoms: each object's main geom id (``TabletopPhysics.object_geoms``); a ray
            counts for the object when it first hits any geom of that geom's body.
        min_fraction: share of the object's 9 rays that must reach it, in (0, 1].
        spread: where the sample points lie, as a fraction of the radius and half-height.
    """
    if not 0.0 < min_fraction <= 1.0:
        raise InvalidInputError(f"min_fraction must lie in (0, 1]; got {min_fraction!r}")
    if not 0.0 <= spread < 1.0:
        raise InvalidInputError(f"spread must lie in [0, 1); got {spread!r}")
    cam = camera_id(model, camera)
    geoms = _geom_ids(model, object_geoms)
    origin = data.cam_xpos[cam].copy()
    if not len(geoms):
        return np.zeros(0, dtype=bool)
    points = np.concatenate([object_sample_points(model, data, origin, int(g), spread)
                             for g in geoms])
    hit, _ = ray_hits(model, data, origin, points)
    hit_body = np.where(hit >= 0, model.geom_bodyid[np.maximum(hit, 0)], -1).reshape(len(geoms), 9)
    own = model.geom_bodyid[geoms][:, None]
    out: NDArray[np.bool_] = np.mean(hit_body == own, axis=1) >= min_fraction - 1e-12
    return out
