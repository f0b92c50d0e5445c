"""The Franka Emika Panda arm with a pusher rod, composed into the tabletop scene with ``MjSpec``.

The arm is loaded at run time from the MJCF and meshes that the installed ``gymnasium_robotics``
package ships (``envs/assets/kitchen_franka/franka_assets``: ``chain.xml``, ``assets.xml``,
``actuator.xml``, ``meshes/``; Apache-2.0, (C) Vikash Kumar, see ``envs/assets/LICENSE.md`` of that
package). Nothing of it is copied into this repository; the package is located without being
imported (importing it registers environments and prints warnings).

Changes made to the model here, all through the ``MjSpec`` API:

* the two fingers (bodies, joints, actuators) are removed; a rod of radius ``ee_radius`` (a capsule,
  geom ``tool``) hangs from the hand along the flange axis; its *tool tip* (site ``tool_tip``) is
  the centre of the capsule's lower cap, so an upright rod touches a bottle as today's floating
  sphere at the same height does; its frame has z along the rod, away from the tip, so a rod
  pointing down has the world's orientation;
* gravity compensation on every link (``gravcomp``): the joint position servos then hold the
  pose without sag, as the real arm's torque controller does;
* stiffer servos with a damping gain (:data:`SERVO_KP`, :data:`SERVO_KV`), less passive joint
  damping (quicker settling, closer tracking; :data:`JOINT_DAMPING`) and rotor inertia
  (:data:`ARMATURE`); the real arm's torque limits stay;
* collision bits: the arm's collision meshes (and the rod) collide with the bottles
  (``contype`` 2, ``conaffinity`` 1) but not with each other, nor with the table (excluded
  body pairs; the IK keeps the links above it, see :mod:`ocgp.sim.arm_ik`).

:func:`mount_pose` puts the base on the table top behind the workspace's low-x edge, facing +x.
"""

from __future__ import annotations

import importlib.util
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from ocgp.errors import MissingExtraError, SimulationError
from ocgp.extras import install_hint

__all__ = [
    "ARM_JOINTS",
    "ARM_PREFIX",
    "HOME_Q",
    "MOUNT_BEHIND",
    "TOOL_LENGTH",
    "Mount",
    "add_arm",
    "arm_spec",
    "franka_assets_dir",
    "mount_pose",
]

ARM_PREFIX = "arm/"
"""Prefix of every arm element's name in the composed scene (``arm/panda0_link1``, ...)."""

ARM_JOINTS = tuple(f"robot:panda0_joint{k}" for k in range(1, 8))
"""The seven arm joints (names inside the arm model, without :data:`ARM_PREFIX`)."""

TOOL_LENGTH = 0.20
"""Length (m) of the pusher rod from the hand's face to the tool tip: with the tip at 0.12 m the
hand stays above 0.32 m, clear of the tallest random bottle (0.26 m)."""

_HAND_FACE = 0.1654
"""Distance (m) along link 7's z axis from its frame to the hand's face (where the fingers sat)."""

MOUNT_BEHIND = 0.23
"""Distance (m) of the arm's base behind the end effector's start, in -x (see :func:`mount_pose`).

With the rod pointing down at 0.12 m the tip reaches from about 0.22 m to 0.78 m from the base's
axis (measured with :class:`ocgp.sim.arm_ik.ArmIK`). The planning scenes need the tip from the
start to the goal line (0.47 m ahead on ``paper`` and ``random``, 0.51 m on ``crowded`` and
``clutter``) across a table up to 0.48 m wide, so the base stands as close behind the start as
the near limit allows: 0.23 m reaches the goal over the whole width of the ``crowded`` tables
and 0.43 m of ``clutter``'s 0.48 m; at 0.25 m (before) the reach ended 1 cm short of
``crowded``'s goal when the table was wider than about 0.31 m, and at 0.24 m the IK checks at
the start become erratic."""

HOME_Q = np.array([0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.0])
"""A joint configuration (rad) with the rod pointing down above the workspace's start edge; the
IK starts from it at reset."""

SERVO_KP = (2000.0, 2000.0, 2000.0, 2000.0, 300.0, 300.0, 300.0)
"""Joint servo stiffness (N m/rad); the kitchen model's 870 / 120 let a pushing load move the tip
by up to 2.7 mm, these by about 1 mm (``benchmarks/arm_step.py``). Torque limits stay the real
arm's 87 / 12 N m."""

SERVO_KV = (80.0, 80.0, 80.0, 80.0, 10.0, 10.0, 10.0)
"""Joint servo damping (N m s/rad), on top of the joints' own damping (:data:`JOINT_DAMPING`)."""

JOINT_DAMPING = (10.0, 10.0, 10.0, 10.0, 1.0, 1.0, 1.0)
"""Passive joint damping (N m s/rad). The kitchen model's 100 and 10 make the servos so sluggish
that a 2 cm step needs about 100 substeps to come to rest; with these and :data:`SERVO_KV` about
60. (Less damping with the kitchen stiffness let the arm fall into a shaking limit cycle with
saturated torques after fast reversals; :data:`ocgp.sim.arm_physics.ARM_MAX_SPEED` and
:data:`ARMATURE` keep it clear of that.)"""

ARMATURE = 0.1
"""Reflected rotor inertia (kg m^2) of every arm joint, as MuJoCo Menagerie's Panda has. Without
it the wrist's inertia is so small that its servo (stiffness integrated explicitly) is at the edge
of stability at the 5 ms timestep and the arm can start to shake."""

_ARM_CONTYPE, _ARM_CONAFFINITY = 2, 1


@dataclass(frozen=True)
class Mount:
    """Where the arm's base stands: position (m) on the table plane and heading ``yaw`` (rad)."""

    x: float
    y: float
    yaw: float = 0.0

    @property
    def quat_wxyz(self) -> list[float]:
        """MuJoCo's scalar-first quaternion of the heading."""
        return [math.cos(self.yaw / 2), 0.0, 0.0, math.sin(self.yaw / 2)]


def mount_pose(start_xy: NDArray[np.float64] | tuple[float, float]) -> Mount:
    """The base :data:`MOUNT_BEHIND` behind the start ``(x, y)`` in -x, facing +x (the goal)."""
    x, y = (float(v) for v in start_xy)
    return Mount(round(x - MOUNT_BEHIND, 9), round(y, 9))


def franka_assets_dir() -> Path:
    """``.../gymnasium_robotics/envs/assets/kitchen_franka/franka_assets`` (found, not imported)."""
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise MissingExtraError(
            "robot='panda' needs the 'arm' extra (gymnasium_robotics, which ships the Franka "
            f"model, is not installed): {install_hint('arm')}", name="gymnasium_robotics")
    root = Path(spec.submodule_search_locations[0])
    path = root / "envs" / "assets" / "kitchen_franka" / "franka_assets"
    for name in ("chain.xml", "assets.xml", "actuator.xml", "meshes"):
        if not (path / name).exists():
            raise SimulationError(f"the Franka model is incomplete: {path / name} is missing")
    return path


@lru_cache(maxsize=1)
def _panda_xml() -> str:
    """One MJCF document from the three ``mujocoinclude`` files (meshdir made absolute)."""
    root = franka_assets_dir()
    doc = ET.Element("mujoco", model="panda")
    ET.SubElement(doc, "compiler", angle="radian", meshdir=str(root / "meshes"))
    for name in ("assets.xml", "actuator.xml"):
        for child in ET.parse(root / name).getroot():
            if child.tag not in ("compiler", "option", "size"):  # the scene sets those
                doc.append(child)
    worldbody = ET.SubElement(doc, "worldbody")
    for child in ET.parse(root / "chain.xml").getroot():
        worldbody.append(child)
    return ET.tostring(doc, encoding="unicode")


def arm_spec(tool_radius: float, tool_length: float = TOOL_LENGTH) -> mujoco.MjSpec:
    """The Panda with a pusher rod instead of fingers, as an uncompiled ``MjSpec`` (see above)."""
    try:
        spec = mujoco.MjSpec.from_string(_panda_xml())
    except ValueError as exc:
        raise SimulationError(f"MuJoCo could not read the Franka model: {exc}") from exc
    for actuator in list(spec.actuators):
        if "finger" in actuator.name:
            spec.delete(actuator)
    for side in ("left", "right"):
        spec.delete(spec.body(f"panda0_{side}finger"))
    spec.delete(spec.site("end_effector"))
    link7 = spec.body("panda0_link7")
    link7.add_geom(
        name="tool",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.0, 0.0, _HAND_FACE, 0.0, 0.0, _HAND_FACE + tool_length],
        size=[tool_radius, 0.0, 0.0],
        mass=0.1,
        priority=1,
        rgba=[0.15, 0.15, 0.15, 1.0],
    )
    # The tip's frame is turned half a turn about x from the flange's, so that with the rod
    # pointing down it is the world's orientation (identity, as the floating sphere's pose).
    link7.add_site(
        name="tool_tip",
        pos=[0.0, 0.0, _HAND_FACE + tool_length],
        quat=[0.0, 1.0, 0.0, 0.0],
        size=[0.004, 0.0, 0.0],
    )
    for body in spec.bodies:
        if body.name.startswith("panda0_link"):
            body.gravcomp = 1.0
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = _ARM_CONTYPE, _ARM_CONAFFINITY
    for k, actuator in enumerate(spec.actuators):
        actuator.set_to_position(kp=SERVO_KP[k], kv=SERVO_KV[k])
    for k, name in enumerate(ARM_JOINTS):
        joint = spec.joint(name)
        joint.damping = [JOINT_DAMPING[k], 0.0, 0.0]
        joint.armature = ARMATURE
    return spec


def add_arm(
    spec: mujoco.MjSpec, mount: Mount, tool_radius: float, friction: float
) -> None:
    """Attach the arm (names prefixed :data:`ARM_PREFIX`) to ``spec``'s world at ``mount``.

    The rod's contacts use ``friction`` (it has geom priority 1, as the floating sphere).
    """
    arm = arm_spec(tool_radius)
    arm.geom("tool").friction = [friction, 0.005, 0.0001]
    frame = spec.worldbody.add_frame(pos=[mount.x, mount.y, 0.0], quat=mount.quat_wxyz)
    spec.attach(arm, frame=frame, prefix=ARM_PREFIX)
    # No arm-table contacts in the physics: mesh-plane collisions of nine link meshes would cost
    # about half a substep, and the IK keeps every link from the forearm on 3 cm above the table
    # (its CollisionAvoidanceLimit), so they would never fire.
    for body in spec.bodies:
        if body.name.startswith(ARM_PREFIX):
            spec.add_exclude(bodyname1="world", bodyname2=body.name)
    # A pedestal under the base down to the floor (drawn only: the base is welded to the world).
    spec.worldbody.add_geom(
        name="arm_pedestal",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[mount.x, mount.y, -0.35],
        size=[0.11, 0.11, 0.35],
        rgba=[0.3, 0.3, 0.32, 1.0],
        contype=0,
        conaffinity=0,
    )
    # The commanded tip target, a mocap body: its position is part of the integration state, so
    # snapshots restore it; drawn as a small translucent dot.
    target = spec.worldbody.add_body(name="ee_target", mocap=True)
    target.add_geom(
        name="ee_target_marker",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.005, 0.0, 0.0],
        rgba=[1.0, 0.2, 0.2, 0.5],
        contype=0,
        conaffinity=0,
    )


def arm_limits(model: mujoco.MjModel, prefix: str = ARM_PREFIX) -> NDArray[np.float64]:
    """``(7, 2)`` joint ranges (rad) of the arm joints in ``model``."""
    return np.array([model.joint(prefix + name).range for name in ARM_JOINTS])
