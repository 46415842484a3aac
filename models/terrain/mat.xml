<mujoco model="terrain_mat">
  <!--
  Soft mat: a 1 m x 1 m foam mat, 4 cm thick (top at z = 0.04 m), on the floor plane. Its contact is soft
  and damped (solref 0.05 s, damping ratio 1; the floor and the soles use 0.01 s): a sole sinks a few mm.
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
    <geom name="mat" type="box" size="0.5 0.5 0.02" pos="0 0 0.02" rgba="0.25 0.45 0.6 1" contype="1"
          conaffinity="2" condim="3" margin="0" friction="1 0.005 0.0001" solref="0.05 1" priority="1"/>
  </worldbody>
</mujoco>
