<mujoco model="terrain_floor">
  <!--
  Flat floor: a plane at z = 0. Terrain geoms have contype 1 / conaffinity 2 (the robot's geoms are
  contype 2 / conaffinity 1), so every robot geom collides with the terrain and terrain geoms never
  collide with each other. surena_sim.scene.build_scene attaches this worldbody to the robot.
  -->
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.58 0.62" rgb2="0.45 0.48 0.52" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 -1 4" dir="0 0.25 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" size="6 6 0.1" material="grid" contype="1" conaffinity="2" condim="3"
          margin="0" friction="1 0.005 0.0001" solref="0.01 1"/>
  </worldbody>
</mujoco>
