<mujoco model="terrain_rock">
  <!--
  Rock: a sphere of radius 2 cm whose apex is at z = 0.10 m, on a thin post standing on the floor plane.
  A stance sole resting on it touches it at a single point (where the sphere meets the sole plane, which
  moves as the foot rolls). condim 6 (torsional and rolling friction) keeps the foot from spinning on it.
  contype 1 / conaffinity 2 as in floor.xml.
  -->
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.58 0.62" rgb2="0.45 0.48 0.52" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 -1 4" dir="0 0.25 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" size="6 6 0.1" material="grid" contype="1" conaffinity="2" condim="3"
          margin="0" friction="1 0.005 0.0001" solref="0.01 1"/>
    <geom name="rock" type="sphere" size="0.02" pos="0 0 0.08" rgba="0.45 0.42 0.4 1" contype="1"
          conaffinity="2" condim="6" margin="0" friction="1 0.005 0.0001" solref="0.01 1"/>
    <geom name="rock_post" type="cylinder" size="0.012 0.04" pos="0 0 0.04" rgba="0.4 0.38 0.36 1"
          contype="1" conaffinity="2" condim="3" margin="0" friction="1 0.005 0.0001" solref="0.01 1"/>
  </worldbody>
</mujoco>
