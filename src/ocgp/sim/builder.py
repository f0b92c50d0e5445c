"""The MuJoCo model of a :class:`SceneConfig`: the packaged table asset, bottles and end effector.

``assets/table.xml`` holds what does not depend on the bottles: options, lights, cameras, floor
and table. :func:`build_spec` loads it as a :class:`mujoco.MjSpec`, sizes the table, the workspace
strips, the key light and the cameras from the scene's workspace, and adds with the ``MjSpec`` API:

* one body ``obj{i}`` per bottle, with a free joint ``obj{i}_free``, its frame at the centre of the
  base, a cylinder geom ``obj{i}_geom`` and an explicit inertial (mass, centre-of-mass height and
  the inertia of a uniform cylinder; the geometry does not set them), plus a visual cap; an
  object with a ``shape`` (a box, a compound) instead gets the shape's geoms
  (:func:`ocgp.sim.shape_geoms.add_shape_geoms`: ``obj{i}_geom``, or ``obj{i}_geom_part{k}``
  for a compound's parts) and an explicit inertial of its
  :attr:`~ocgp.sim.objects.ObjectSpec.mass_properties` (:func:`~ocgp.sim.shape_geoms.set_inertial`),
  no cap;
* with ``robot="floating"`` (the default), the end effector ``ee``: a sphere at ``ee_height`` on
  two slide joints ``ee_x``/``ee_y`` whose
  ranges are the workspace (hard limits), driven by the position actuators ``act_x``/``act_y``
  with stiffness ``ee_kp``, critical damping and a force limit;
* with ``robot="panda"``, the Franka arm with its pusher rod (:func:`ocgp.sim.panda.add_arm`).

Contact parameters: MuJoCo combines two geoms' frictions by taking the maximum unless one geom has
a higher ``priority``. The table has friction 0, so a bottle-table contact uses exactly the bottle's
``friction``; the end effector has priority 1, so its contacts use ``ee_friction``.

Every number computed here is rounded to 9 significant digits (:func:`_g`), as the MJCF text the
scene was first written as had them: the compiled model is then bit-identical to that one, and so
is every recorded run.
"""

from __future__ import annotations

import math
from importlib import resources

import mujoco
import numpy as np
from numpy.typing import NDArray

from ocgp.errors import SimulationError
from ocgp.sim.objects import ObjectSpec
from ocgp.sim.scene import SceneConfig
from ocgp.sim.shape_geoms import add_shape_geoms, set_inertial

__all__ = ["build_mjcf", "build_model", "build_spec", "object_colour"]

_PALETTE = (
    (0.85, 0.25, 0.20),
    (0.20, 0.45, 0.85),
    (0.20, 0.70, 0.35),
    (0.90, 0.65, 0.15),
    (0.55, 0.30, 0.75),
    (0.15, 0.70, 0.75),
    (0.85, 0.40, 0.60),
    (0.50, 0.50, 0.50),
)

_LEG_HEIGHT = 0.7
"""Table legs (m): the floor in ``table.xml`` lies this far below the table top."""

_STRIP = 0.002
"""Half-width (m) of the strips drawn along the workspace bounds."""

_NO_CONTACT = {"contype": 0, "conaffinity": 0}


def object_colour(i: int) -> tuple[float, float, float]:
    """RGB colour of object ``i`` in renders and plots (a fixed cycle)."""
    return _PALETTE[i % len(_PALETTE)]


def _g(*values: float) -> list[float]:
    """``values`` rounded to 9 significant digits (see the module docstring)."""
    return [float(f"{v:.9g}") for v in values]


def _look_at(position: NDArray[np.float64], target: NDArray[np.float64]) -> list[float]:
    """Camera ``xyaxes`` at ``position`` looking at ``target`` with world z up."""
    forward = target - position
    forward = forward / np.linalg.norm(forward)
    x_axis = np.cross(forward, np.array([0.0, 0.0, 1.0]))
    x_axis = x_axis / np.linalg.norm(x_axis)
    y_axis = np.cross(x_axis, forward)
    return _g(*x_axis, *y_axis)


def _size_table(spec: mujoco.MjSpec, scene: SceneConfig) -> None:
    """Fit the table, its legs, the workspace strips, the light and the cameras to the scene."""
    ws, table = scene.workspace, scene.table
    centre = table.centre
    half = 0.5 * (table.high - table.low)
    spec.option.timestep = _g(scene.timestep)[0]
    spec.light("key").pos = _g(ws.centre[0] - 0.3, ws.centre[1] - 0.6, 2.0)
    spec.geom("table").pos = _g(centre[0], centre[1], 0.0)
    spec.geom("table").size = _g(half[0], half[1], 0.05)
    spec.geom("table_slab").pos = _g(centre[0], centre[1], -0.02)
    spec.geom("table_slab").size = _g(half[0], half[1], 0.0199)
    for k, (side_x, side_y) in enumerate(((-1, -1), (-1, 1), (1, -1), (1, 1))):
        leg = spec.geom(f"table_leg{k}")
        leg.pos = _g(
            centre[0] + side_x * (half[0] - 0.04),
            centre[1] + side_y * (half[1] - 0.04),
            -_LEG_HEIGHT / 2,
        )
        leg.size = _g(0.025, 0.025, _LEG_HEIGHT / 2 - 0.02)
    width, depth = ws.size
    lift = 0.0005
    strips = (
        (ws.centre[0], ws.y_min, width, _STRIP),
        (ws.centre[0], ws.y_max, width, _STRIP),
        (ws.x_min, ws.centre[1], _STRIP, depth),
        (ws.x_max, ws.centre[1], _STRIP, depth),
    )
    for k, (x, y, sx, sy) in enumerate(strips):
        strip = spec.geom(f"ws_bound{k}")
        strip.pos = _g(x, y, lift)
        strip.size = _g(sx / 2 + _STRIP, sy / 2 + _STRIP, lift)

    span = float(max(half))
    look = np.array([ws.centre[0], ws.centre[1], 0.05])
    tan_half_fov = math.tan(math.radians(22.5))
    top_height = 1.08 * max(half[1] / tan_half_fov, half[0] / (tan_half_fov * 4.0 / 3.0))
    spec.camera("top").pos = _g(ws.centre[0], ws.centre[1], top_height)
    views = {
        "oblique": (ws.centre[0] - 0.3 * span, ws.centre[1] - 1.9 * span),
        "behind": (ws.centre[0] - 1.9 * span, ws.centre[1] - 0.7 * span),
    }
    placed = {name: (np.array([x, y, 0.9 * span + 0.25]), look) for name, (x, y) in views.items()}
    # "side": far enough back and up that an arm mounted behind the start is in view too
    placed["side"] = (np.array([ws.centre[0] - 2.2 * span, ws.centre[1] - 3.0 * span,
                                1.9 * span + 0.3]),
                      np.array([ws.centre[0] - 0.6 * span, ws.centre[1], 0.2]))
    for name, (position, target) in placed.items():
        camera = spec.camera(name)
        camera.pos = _g(*position)
        camera.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
        camera.alt.xyaxes = _look_at(position, target)


def _add_end_effector(spec: mujoco.MjSpec, scene: SceneConfig) -> None:
    ws, r = scene.workspace, scene.ee_radius
    body = spec.worldbody.add_body(name="ee", pos=_g(0.0, 0.0, scene.ee_height))
    for name, axis, (low, high) in (
        ("ee_x", [1.0, 0.0, 0.0], (ws.x_min, ws.x_max)),
        ("ee_y", [0.0, 1.0, 0.0], (ws.y_min, ws.y_max)),
    ):
        body.add_joint(
            name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, range=_g(low, high), damping=0
        )
    body.explicitinertial = True
    body.mass = _g(scene.ee_mass)[0]
    body.ipos = [0.0, 0.0, 0.0]
    body.inertia = [1e-4, 1e-4, 1e-4]
    body.add_geom(
        name="ee_geom",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[*_g(r), 0.0, 0.0],
        priority=1,
        friction=_g(scene.ee_friction, 0.005, 0.0001),
        rgba=[0.15, 0.15, 0.15, 1.0],
    )
    body.add_geom(
        name="ee_rod",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[*_g(0.4 * r, 0.15), 0.0],
        pos=_g(0.0, 0.0, r + 0.15),
        mass=0.0,
        rgba=[0.4, 0.4, 0.4, 1.0],
        **_NO_CONTACT,
    )
    kp, kv, limit = _g(scene.ee_kp, scene.ee_kv, scene.ee_force_limit)
    for suffix, joint, (low, high) in (
        ("x", "ee_x", (ws.x_min, ws.x_max)),
        ("y", "ee_y", (ws.y_min, ws.y_max)),
    ):
        actuator = spec.add_actuator(
            name=f"act_{suffix}",
            target=joint,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            forcerange=[-limit, limit],
            ctrlrange=_g(low, high),
        )
        actuator.set_to_position(kp=kp, kv=kv)


def _add_bottle(spec: mujoco.MjSpec, i: int, bottle: ObjectSpec) -> None:
    half_yaw = 0.5 * bottle.yaw
    body = spec.worldbody.add_body(
        name=f"obj{i}",
        pos=_g(bottle.x, bottle.y, 0.0),
        quat=_g(math.cos(half_yaw), 0.0, 0.0, math.sin(half_yaw)),
    )
    body.add_freejoint(name=f"obj{i}_free")
    if bottle.shape is not None:
        add_shape_geoms(body, bottle.shape, name=f"obj{i}_geom", mass=bottle.mass,
                        friction=bottle.friction, rgba=(*object_colour(i), 1.0))
        set_inertial(body, bottle.mass_properties)
        return
    body.explicitinertial = True
    body.mass = _g(bottle.mass)[0]
    body.ipos = _g(0.0, 0.0, bottle.com_height)
    body.inertia = _g(*bottle.inertia)
    # Sliding friction from the spec; torsional friction (a length) mu * r / 3, which stops a
    # bottle tilted onto its rim from spinning about the contact point without end.
    body.add_geom(
        name=f"obj{i}_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[*_g(bottle.radius, bottle.height / 2), 0.0],
        pos=_g(0.0, 0.0, bottle.height / 2),
        friction=_g(bottle.friction, bottle.friction * bottle.radius / 3.0, 1e-4),
        condim=4,
        rgba=[*_g(*object_colour(i)), 1.0],
    )
    body.add_geom(
        name=f"obj{i}_cap",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[*_g(0.45 * bottle.radius, 0.01), 0.0],
        pos=_g(0.0, 0.0, bottle.height + 0.01),
        mass=0.0,
        rgba=[0.95, 0.95, 0.95, 1.0],
        **_NO_CONTACT,
    )


def build_spec(scene: SceneConfig) -> mujoco.MjSpec:
    """The uncompiled scene: ``assets/table.xml`` sized to ``scene``, with its bottles and EE."""
    xml = resources.files("ocgp.sim").joinpath("assets", "table.xml").read_text(encoding="utf-8")
    spec = mujoco.MjSpec.from_string(xml)
    _size_table(spec, scene)
    if scene.robot == "panda":
        from ocgp.sim.panda import add_arm, mount_pose

        add_arm(spec, mount_pose(scene.start_xy), scene.ee_radius, scene.ee_friction)
    else:
        _add_end_effector(spec, scene)
    for i, bottle in enumerate(scene.objects):
        _add_bottle(spec, i, bottle)
    return spec


def build_model(scene: SceneConfig) -> mujoco.MjModel:
    """Compile ``scene`` to a :class:`mujoco.MjModel`."""
    try:
        return build_spec(scene).compile()
    except ValueError as exc:  # pragma: no cover - the spec is generated, so this is a bug
        raise SimulationError(f"MuJoCo could not compile the scene: {exc}") from exc


def build_mjcf(scene: SceneConfig) -> str:
    """The MJCF XML of ``scene`` (for reading, or for MuJoCo's own viewer)."""
    spec = build_spec(scene)
    spec.compile()  # to_xml needs a compiled spec
    return str(spec.to_xml())
