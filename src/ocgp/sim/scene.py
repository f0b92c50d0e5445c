"""The MJCF tabletop scene, built as a string from :class:`ObjectSpec` s and a :class:`SceneConfig`.

The scene holds:

* a table whose top is the plane ``z = 0`` (a plane so that a cylinder base gets MuJoCo's
  multi-point plane-cylinder contact; the table's finite extent is :attr:`SceneConfig.table`, and a
  bottle whose centre of mass leaves it counts as fallen);
* one body ``obj{i}`` per bottle, with a free joint, its frame at the centre of the base, one
  cylinder geom, and an ``<inertial>`` element carrying the mass, the centre-of-mass height and the
  inertia (the geometry does not set them);
* the end effector ``ee``: a sphere at the fixed height ``ee_height`` on two slide joints
  ``ee_x``/``ee_y`` whose ranges are the workspace (hard limits: the end effector cannot leave it),
  driven by two position actuators with stiffness ``ee_kp``, critical damping and a force limit;
* thin visual-only strips that show the workspace bounds, lights, and the cameras ``top``,
  ``oblique`` and ``behind`` used by :mod:`ocgp.sim.render`.

Contact parameters: MuJoCo combines two geoms' frictions by taking the maximum unless one geom has
a higher ``priority``. The table has friction 0, so a bottle-table contact uses exactly the bottle's
``friction``; the end effector has priority 1, so its contacts use ``ee_friction``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from ocgp.errors import InvalidInputError, SimulationError, describe
from ocgp.sim.objects import ObjectSpec

__all__ = ["SceneConfig", "Workspace", "build_mjcf", "build_model", "object_colour"]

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


def object_colour(i: int) -> tuple[float, float, float]:
    """RGB colour of object ``i`` in renders and plots (a fixed cycle)."""
    return _PALETTE[i % len(_PALETTE)]


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned bounds ``[x_min, x_max] x [y_min, y_max]`` (m) of the end effector's centre."""

    x_min: float = -0.35
    x_max: float = 0.35
    y_min: float = -0.25
    y_max: float = 0.25

    def __post_init__(self) -> None:
        for name in ("x_min", "x_max", "y_min", "y_max"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise InvalidInputError(f"Workspace.{name} must be a number; got {describe(value)}")
            if not math.isfinite(float(value)):
                raise InvalidInputError(f"Workspace.{name} must be finite; got {value!r}")
            object.__setattr__(self, name, float(value))
        if not self.x_min < self.x_max:
            raise InvalidInputError(
                f"Workspace needs x_min < x_max; got x_min={self.x_min!r}, x_max={self.x_max!r}"
            )
        if not self.y_min < self.y_max:
            raise InvalidInputError(
                f"Workspace needs y_min < y_max; got y_min={self.y_min!r}, y_max={self.y_max!r}"
            )

    @classmethod
    def coerce(cls, value: object, name: str = "workspace") -> Workspace:
        """A Workspace from itself or a 4-sequence ``(x_min, x_max, y_min, y_max)``."""
        if isinstance(value, Workspace):
            return value
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"{name} must be a Workspace or (x_min, x_max, y_min, y_max); got {describe(value)}"
            ) from exc
        if arr.shape != (4,):
            raise InvalidInputError(
                f"{name} must be a Workspace or (x_min, x_max, y_min, y_max); got shape {arr.shape}"
            )
        return cls(*(float(v) for v in arr))

    @property
    def low(self) -> np.ndarray:
        """``(2,)`` lower corner."""
        return np.array([self.x_min, self.y_min])

    @property
    def high(self) -> np.ndarray:
        """``(2,)`` upper corner."""
        return np.array([self.x_max, self.y_max])

    @property
    def centre(self) -> np.ndarray:
        """``(2,)`` centre."""
        return 0.5 * (self.low + self.high)

    def clip(self, xy: np.ndarray) -> np.ndarray:
        """Clip ``(..., 2)`` points into the bounds."""
        return np.clip(xy, self.low, self.high)

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """``(...)`` bool: whether each ``(..., 2)`` point lies inside (bounds included)."""
        xy = np.asarray(xy, dtype=np.float64)
        return np.all((xy >= self.low) & (xy <= self.high), axis=-1)

    def expanded(self, margin: float) -> Workspace:
        """The bounds grown by ``margin`` on every side."""
        return Workspace(
            self.x_min - margin, self.x_max + margin, self.y_min - margin, self.y_max + margin
        )

    def as_tuple(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)``."""
        return (self.x_min, self.x_max, self.y_min, self.y_max)


@dataclass(frozen=True)
class SceneConfig:
    """Everything about the scene that is not a bottle.

    Attributes:
        ee_height: fixed height (m) of the end effector's centre above the table.
        ee_radius: radius (m) of the end-effector sphere.
        ee_mass: mass (kg) of the end-effector body moved by the actuators.
        ee_kp: stiffness (N/m) of the x/y position actuators (critically damped).
        ee_force_limit: force limit (N) of each actuator.
        ee_friction: friction coefficient of end-effector contacts.
        workspace: bounds of the end effector's centre (joint ranges: hard limits).
        table_margin: the table extends this far (m) beyond the workspace on each side.
        timestep: physics timestep (s).
    """

    ee_height: float = 0.12
    ee_radius: float = 0.012
    ee_mass: float = 1.0
    ee_kp: float = 3000.0
    ee_force_limit: float = 20.0
    ee_friction: float = 0.1
    workspace: Workspace = field(default_factory=Workspace)
    table_margin: float = 0.10
    timestep: float = 0.005

    def __post_init__(self) -> None:
        object.__setattr__(self, "workspace", Workspace.coerce(self.workspace))
        positive = ("ee_height", "ee_radius", "ee_mass", "ee_kp", "ee_force_limit", "timestep")
        for name in (*positive, "ee_friction", "table_margin"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise InvalidInputError(f"{name} must be a number; got {describe(value)}")
            value = float(value)
            if not math.isfinite(value):
                raise InvalidInputError(f"{name} must be finite; got {value!r}")
            if name in positive and value <= 0.0:
                raise InvalidInputError(f"{name} must be > 0; got {value!r}")
            if name not in positive and value < 0.0:
                raise InvalidInputError(f"{name} must be >= 0; got {value!r}")
            object.__setattr__(self, name, value)
        if self.ee_height <= self.ee_radius:
            raise InvalidInputError(
                f"ee_height must exceed ee_radius={self.ee_radius!r} so the end effector clears "
                f"the table; got {self.ee_height!r}"
            )

    @property
    def table(self) -> Workspace:
        """The table top's extent (the workspace grown by ``table_margin``)."""
        return self.workspace.expanded(self.table_margin)

    @property
    def ee_kv(self) -> float:
        """Actuator damping (N s/m) for critical damping of the end-effector mass."""
        return 2.0 * math.sqrt(self.ee_kp * self.ee_mass)


def _f(*values: float) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def _look_at(position: np.ndarray, target: np.ndarray) -> str:
    """MJCF ``xyaxes`` of a camera at ``position`` looking at ``target`` with world z up."""
    forward = target - position
    forward = forward / np.linalg.norm(forward)
    x_axis = np.cross(forward, np.array([0.0, 0.0, 1.0]))
    x_axis = x_axis / np.linalg.norm(x_axis)
    y_axis = np.cross(x_axis, forward)
    return _f(*x_axis, *y_axis)


def _check_objects(objects: object) -> list[ObjectSpec]:
    if isinstance(objects, ObjectSpec):
        objects = [objects]
    try:
        specs = list(objects)  # type: ignore[call-overload]
    except TypeError as exc:
        raise InvalidInputError(
            f"objects must be a sequence of ObjectSpec; got {describe(objects)}"
        ) from exc
    for i, spec in enumerate(specs):
        if not isinstance(spec, ObjectSpec):
            raise InvalidInputError(f"objects[{i}] must be an ObjectSpec; got {describe(spec)}")
    return specs


def build_mjcf(objects: object, config: SceneConfig | None = None) -> str:
    """The MJCF XML of the scene with ``objects`` (a sequence of :class:`ObjectSpec`)."""
    specs = _check_objects(objects)
    cfg = SceneConfig() if config is None else config
    ws, table = cfg.workspace, cfg.table
    centre = table.centre
    half = 0.5 * (table.high - table.low)
    leg_height = 0.7

    bodies: list[str] = []
    for i, spec in enumerate(specs):
        r, g, b = object_colour(i)
        half_yaw = 0.5 * spec.yaw
        quat = _f(math.cos(half_yaw), 0.0, 0.0, math.sin(half_yaw))
        # Sliding friction from the spec; torsional friction (a length) mu * r / 3, which stops a
        # bottle tilted onto its rim from spinning about the contact point without end.
        friction = _f(spec.friction, spec.friction * spec.radius / 3.0, 1e-4)
        bodies.append(
            f'    <body name="obj{i}" pos="{_f(spec.x, spec.y, 0.0)}" quat="{quat}">\n'
            f'      <freejoint name="obj{i}_free"/>\n'
            f'      <inertial pos="{_f(0.0, 0.0, spec.com_height)}" mass="{_f(spec.mass)}" '
            f'diaginertia="{_f(*spec.inertia)}"/>\n'
            f'      <geom name="obj{i}_geom" type="cylinder" '
            f'size="{_f(spec.radius, spec.height / 2)}" pos="{_f(0.0, 0.0, spec.height / 2)}" '
            f'friction="{friction}" condim="4" rgba="{_f(r, g, b, 1.0)}"/>\n'
            f'      <geom name="obj{i}_cap" type="cylinder" '
            f'size="{_f(0.45 * spec.radius, 0.01)}" pos="{_f(0.0, 0.0, spec.height + 0.01)}" '
            f'contype="0" conaffinity="0" mass="0" rgba="0.95 0.95 0.95 1"/>\n'
            "    </body>"
        )

    strip = 0.002
    wz = 0.0005
    walls = [
        (ws.centre[0], ws.y_min, ws.x_max - ws.x_min, strip),
        (ws.centre[0], ws.y_max, ws.x_max - ws.x_min, strip),
        (ws.x_min, ws.centre[1], strip, ws.y_max - ws.y_min),
        (ws.x_max, ws.centre[1], strip, ws.y_max - ws.y_min),
    ]
    wall_xml = "\n".join(
        f'    <geom name="ws_bound{k}" type="box" pos="{_f(x, y, wz)}" '
        f'size="{_f(sx / 2 + strip, sy / 2 + strip, wz)}" contype="0" conaffinity="0" '
        f'rgba="0.1 0.1 0.1 0.6"/>'
        for k, (x, y, sx, sy) in enumerate(walls)
    )
    legs = "\n".join(
        f'    <geom name="table_leg{k}" type="box" '
        f'pos="{_f(centre[0] + sx * (half[0] - 0.04), centre[1] + sy * (half[1] - 0.04))} '
        f'{_f(-leg_height / 2)}" '
        f'size="0.025 0.025 {_f(leg_height / 2 - 0.02)}" contype="0" conaffinity="0" '
        'material="wood"/>'
        for k, (sx, sy) in enumerate(((-1, -1), (-1, 1), (1, -1), (1, 1)))
    )

    span = float(max(half))
    look = np.array([ws.centre[0], ws.centre[1], 0.05])
    oblique_pos = np.array(
        [ws.centre[0] - 0.3 * span, ws.centre[1] - 1.9 * span, 0.9 * span + 0.25]
    )
    # From behind the start (low x), a little to the side: a row of bottles across the
    # workspace, as in the planning scenes, stays readable.
    behind_pos = np.array(
        [ws.centre[0] - 1.9 * span, ws.centre[1] - 0.7 * span, 0.9 * span + 0.25]
    )
    tan_half_fov = math.tan(math.radians(22.5))
    top_height = 1.08 * max(half[1] / tan_half_fov, half[0] / (tan_half_fov * 4.0 / 3.0))
    ee_z = cfg.ee_height

    return f"""<mujoco model="ocgp_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_f(cfg.timestep)}" integrator="implicitfast" gravity="0 0 -9.81"
          cone="elliptic" impratio="10"/>
  <visual>
    <global offwidth="1600" offheight="1200"/>
    <quality shadowsize="4096"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.85 0.9 0.95" rgb2="0.55 0.6 0.7"
             width="256" height="256"/>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.55 0.55 0.58"
             rgb2="0.45 0.45 0.48" width="256" height="256"/>
    <material name="floor" texture="floor_tex" texrepeat="8 8"/>
    <material name="wood" rgba="0.62 0.45 0.30 1"/>
    <material name="tabletop" rgba="0.80 0.70 0.55 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="{_f(ws.centre[0] - 0.3, ws.centre[1] - 0.6, 2.0)}"
           dir="0.15 0.3 -1" directional="true" diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1"
           castshadow="true"/>
    <geom name="floor" type="plane" pos="0 0 {_f(-leg_height)}" size="3 3 0.1" material="floor"
          contype="0" conaffinity="0"/>
    <geom name="table" type="plane" pos="{_f(centre[0], centre[1], 0.0)}"
          size="{_f(half[0], half[1], 0.05)}" friction="0 0 0" material="tabletop"/>
    <geom name="table_slab" type="box" pos="{_f(centre[0], centre[1], -0.02)}"
          size="{_f(half[0], half[1], 0.0199)}" contype="0" conaffinity="0" material="wood"/>
{legs}
{wall_xml}
    <camera name="top" pos="{_f(ws.centre[0], ws.centre[1], top_height)}" xyaxes="1 0 0 0 1 0"
            fovy="45"/>
    <camera name="oblique" pos="{_f(*oblique_pos)}" xyaxes="{_look_at(oblique_pos, look)}"
            fovy="45"/>
    <camera name="behind" pos="{_f(*behind_pos)}" xyaxes="{_look_at(behind_pos, look)}"
            fovy="45"/>
    <body name="ee" pos="0 0 {_f(ee_z)}">
      <joint name="ee_x" type="slide" axis="1 0 0" range="{_f(ws.x_min, ws.x_max)}"
             damping="0"/>
      <joint name="ee_y" type="slide" axis="0 1 0" range="{_f(ws.y_min, ws.y_max)}"
             damping="0"/>
      <inertial pos="0 0 0" mass="{_f(cfg.ee_mass)}" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="ee_geom" type="sphere" size="{_f(cfg.ee_radius)}" priority="1"
            friction="{_f(cfg.ee_friction, 0.005, 0.0001)}" rgba="0.15 0.15 0.15 1"/>
      <geom name="ee_rod" type="cylinder" size="{_f(0.4 * cfg.ee_radius, 0.15)}"
            pos="0 0 {_f(cfg.ee_radius + 0.15)}" contype="0" conaffinity="0" mass="0"
            rgba="0.4 0.4 0.4 1"/>
    </body>
{chr(10).join(bodies)}
  </worldbody>
  <actuator>
    <position name="act_x" joint="ee_x" kp="{_f(cfg.ee_kp)}" kv="{_f(cfg.ee_kv)}"
              forcerange="{_f(-cfg.ee_force_limit, cfg.ee_force_limit)}"
              ctrlrange="{_f(ws.x_min, ws.x_max)}"/>
    <position name="act_y" joint="ee_y" kp="{_f(cfg.ee_kp)}" kv="{_f(cfg.ee_kv)}"
              forcerange="{_f(-cfg.ee_force_limit, cfg.ee_force_limit)}"
              ctrlrange="{_f(ws.y_min, ws.y_max)}"/>
  </actuator>
</mujoco>
"""


def build_model(objects: object, config: SceneConfig | None = None) -> mujoco.MjModel:
    """Compile the scene with ``objects`` to a :class:`mujoco.MjModel`."""
    xml = build_mjcf(objects, config)
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:  # pragma: no cover - the XML is generated, so this is a bug
        raise SimulationError(f"MuJoCo could not compile the generated scene: {exc}") from exc


def scene_summary(objects: object, config: SceneConfig | None = None) -> dict[str, Any]:
    """A plain-dict description of the scene (for run directories and reports)."""
    cfg = SceneConfig() if config is None else config
    return {
        "objects": [vars(spec).copy() for spec in _check_objects(objects)],
        "ee_height": cfg.ee_height,
        "workspace": cfg.workspace.as_tuple(),
        "table": cfg.table.as_tuple(),
        "timestep": cfg.timestep,
    }
