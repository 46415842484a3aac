<mujoco model="terrain_lumber">
  <!--
  Lumber: a beam along x, 1 m long, 2 cm wide (y), top at z = 0.10 m, standing on the floor plane.
  A stance sole resting across it touches it in a strip of the beam's width: a line contact along x.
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
    <geom name="beam" type="box" size="0.5 0.01 0.05" pos="0 0 0.05" rgba="0.62 0.45 0.25 1" contype="1"
          conaffinity="2" condim="3" margin="0" friction="1 0.005 0.0001" solref="0.01 1"/>
  </worldbody>
</mujoco>
