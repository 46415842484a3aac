<mujoco model="terrain_lumber">
  <!--
  Lumber: a beam along x, 1 m long, 2 cm wide (y), top at z = 0.10 m, standing on the floor plane.
  A stance sole resting across it touches it in a strip of the beam's width: a line contact along x.
  contype 1 / conaffinity 2 as in floor.xml.
  The beam collides through "beam_collision", a convex mesh of the same box: MuJoCo's box-box collider
  drops a sole resting across the narrow top from four contact points to one between two steps when the
  sole is tilted by a few milliradians (the load jumping between 60 and 930 N on a 33 kg sole in a bare
  test), while the general convex collider with multi-point contact keeps all four. The box "beam" is the
  terrain's geometry (its size and pose) and what is drawn; it does not collide.
  -->
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.58 0.62" rgb2="0.45 0.48 0.52" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <mesh name="beam_box" vertex="-0.5 -0.01 -0.05  0.5 -0.01 -0.05  0.5 0.01 -0.05  -0.5 0.01 -0.05
                                  -0.5 -0.01  0.05  0.5 -0.01  0.05  0.5 0.01  0.05  -0.5 0.01  0.05"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 -1 4" dir="0 0.25 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" size="6 6 0.1" material="grid" contype="1" conaffinity="2" condim="3"
          margin="0" friction="1 0.005 0.0001" solref="0.01 1"/>
    <geom name="beam" type="box" size="0.5 0.01 0.05" pos="0 0 0.05" rgba="0.62 0.45 0.25 1" contype="0"
          conaffinity="0"/>
    <geom name="beam_collision" type="mesh" mesh="beam_box" pos="0 0 0.05" group="3" rgba="0.62 0.45 0.25 0"
          contype="1" conaffinity="2" condim="3" margin="0" friction="1 0.005 0.0001" solref="0.01 1"/>
  </worldbody>
</mujoco>
