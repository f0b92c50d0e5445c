<!--
  The tabletop scene without bottles or end effector: physics options, lights, cameras, the floor
  and the table. ocgp.sim.builder loads this file with mujoco.MjSpec, sizes the table, its legs,
  the workspace strips, the key light and the cameras from the SceneConfig (the numbers below are
  those of the default 0.70 m x 0.50 m workspace with a 0.10 m margin), and adds the bottles
  (obj0, obj1, ...) and the end effector (ee) to the worldbody.

  The table is the plane z = 0, so a cylinder base gets MuJoCo's multi-point plane-cylinder
  contact. Its friction is 0 so that a bottle-table contact uses the bottle's friction (MuJoCo
  takes the larger of two geoms' values). Everything else here is visual only (contype 0).
-->
<mujoco model="ocgp_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <!-- Elliptic cones with impratio 10: pyramidal cones let a pushed high-friction bottle creep
       instead of tipping. The timestep is set from SceneConfig.timestep. -->
  <option timestep="0.005" integrator="implicitfast" gravity="0 0 -9.81" cone="elliptic"
          impratio="10"/>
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
    <light name="key" pos="-0.3 -0.6 2" dir="0.15 0.3 -1" directional="true"
           diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1" castshadow="true"/>
    <!-- The floor is 0.7 m below the table top: the legs' length. -->
    <geom name="floor" type="plane" pos="0 0 -0.7" size="3 3 0.1" material="floor"
          contype="0" conaffinity="0"/>
    <geom name="table" type="plane" pos="0 0 0" size="0.45 0.35 0.05" friction="0 0 0"
          material="tabletop"/>
    <geom name="table_slab" type="box" pos="0 0 -0.02" size="0.45 0.35 0.0199"
          contype="0" conaffinity="0" material="wood"/>
    <geom name="table_leg0" type="box" pos="-0.41 -0.31 -0.35" size="0.025 0.025 0.33"
          contype="0" conaffinity="0" material="wood"/>
    <geom name="table_leg1" type="box" pos="-0.41 0.31 -0.35" size="0.025 0.025 0.33"
          contype="0" conaffinity="0" material="wood"/>
    <geom name="table_leg2" type="box" pos="0.41 -0.31 -0.35" size="0.025 0.025 0.33"
          contype="0" conaffinity="0" material="wood"/>
    <geom name="table_leg3" type="box" pos="0.41 0.31 -0.35" size="0.025 0.025 0.33"
          contype="0" conaffinity="0" material="wood"/>
    <!-- Thin dark strips along the workspace bounds (y_min, y_max, x_min, x_max). -->
    <geom name="ws_bound0" type="box" pos="0 -0.25 0.0005" size="0.352 0.002 0.0005"
          contype="0" conaffinity="0" rgba="0.1 0.1 0.1 0.6"/>
    <geom name="ws_bound1" type="box" pos="0 0.25 0.0005" size="0.352 0.002 0.0005"
          contype="0" conaffinity="0" rgba="0.1 0.1 0.1 0.6"/>
    <geom name="ws_bound2" type="box" pos="-0.35 0 0.0005" size="0.002 0.252 0.0005"
          contype="0" conaffinity="0" rgba="0.1 0.1 0.1 0.6"/>
    <geom name="ws_bound3" type="box" pos="0.35 0 0.0005" size="0.002 0.252 0.0005"
          contype="0" conaffinity="0" rgba="0.1 0.1 0.1 0.6"/>
    <!-- top: straight down over the workspace centre; oblique: from the low-y side; behind:
         from behind the start (low x), a little to the side, so that a row of bottles across
         the workspace stays readable. Positions and aims are set from the workspace. -->
    <camera name="top" pos="0 0 1.2" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <camera name="oblique" pos="-0.135 -0.855 0.655" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <camera name="behind" pos="-0.855 -0.315 0.655" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <camera name="side" pos="-0.4 -1.5 0.9" xyaxes="1 0 0 0 1 0" fovy="45"/>
  </worldbody>
</mujoco>
