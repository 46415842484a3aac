<mujoco model="surena3">
  <!--
  SURENA III-like humanoid for push-recovery research (written for surena-sim; not the real robot's CAD).
  Targets: total mass 98 kg; CoM 0.75 m above the soles in keyframe "stand" (knees bent 0.8 rad, soles flat
  on z = 0 at y = +-0.09); standing height ~1.9 m; box soles 0.25 m (x) by 0.15 m (y).
  Upper-body ("flywheel") inertia, measured about the whole-body CoM in "stand", world x / y axes
  (surena_sim.robot.upper_body_inertia): trunk (waist links + torso + head) ~8.1 / 8.0 kg m^2,
  arms ~3.0 / 2.6 kg m^2 (Table I: 8 and 3).
  Masses (kg): pelvis 10; per leg 25.5 (hip yaw link 1.5, hip roll link 2, thigh 9, shank 10 with the ankle
  drives, ankle link 1.5, foot 3.5 with its F/T sensor); trunk 23 (waist links 1.5 + 1.5, torso with head 20);
  per arm 5. Heavy legs and a light trunk are what puts a 1.9 m robot's CoM at 0.75 m with Table I's inertia.
  Structure: <freejoint> root at the pelvis; every hinge in its own body (Pinocchio merges joints that share
  a body); an explicit <inertial> on every body (compiler inertiafromgeom="false" enforces it); torque motors
  only, ctrlrange = the joint's torque limit; no <include>, <frame> or equality constraints.
  Contact: every robot geom has contype 2 / conaffinity 1 and every terrain geom contype 1 / conaffinity 2,
  so robot-robot pairs never collide while any robot geom that reaches the terrain does (a fall is physical;
  the verdict flags non-sole contacts). margin 0, elliptic cones, impratio 10, solref 0.01 (>= 2 timesteps; stiffer than 0.02, which let a single stance foot creep 2 cm on the rock).
  Sensors: 6-axis force/torque at each ankle (site <side>_ankle_ft in the foot body, 6 cm above the sole),
  pelvis IMU (orientation, gyro, accelerometer).
  -->
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <size memory="8M"/>
  <default>
    <geom contype="2" conaffinity="1" condim="3" margin="0" friction="1 0.005 0.0001" solref="0.01 1" rgba="0.7 0.72 0.75 1"/>
    <joint limited="true"/>
    <motor ctrllimited="true"/>
    <site group="3"/>
    <default class="hip_yaw">
      <joint range="-0.8 0.8" armature="0.1" damping="0.5"/>
    </default>
    <default class="hip_roll">
      <joint range="-0.8 0.8" armature="0.1" damping="0.5"/>
    </default>
    <default class="hip_pitch">
      <joint range="-1.6 1.6" armature="0.15" damping="0.5"/>
    </default>
    <default class="knee">
      <joint range="-0.05 2.4" armature="0.15" damping="0.5"/>
    </default>
    <default class="ankle_pitch">
      <joint range="-0.9 0.9" armature="0.1" damping="0.5"/>
    </default>
    <default class="ankle_roll">
      <joint range="-0.5 0.5" armature="0.1" damping="0.5"/>
    </default>
    <default class="waist_yaw">
      <joint range="-1 1" armature="0.1" damping="0.5"/>
    </default>
    <default class="waist">
      <joint range="-0.8 0.8" armature="0.1" damping="0.5"/>
    </default>
    <default class="shoulder">
      <joint range="-2 2" armature="0.05" damping="0.2"/>
    </default>
    <default class="shoulder_yaw">
      <joint range="-1.5 1.5" armature="0.05" damping="0.2"/>
    </default>
    <default class="elbow">
      <joint range="-2.2 0.05" armature="0.05" damping="0.2"/>
    </default>
    <default class="sole">
      <geom rgba="0.25 0.25 0.3 1"/>
    </default>
  </default>
  <worldbody>
    <body name="pelvis" pos="0 0 0.871896">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="10" diaginertia="0.0913333 0.0496667 0.108333"/>
      <geom name="pelvis_geom" type="box" size="0.1 0.15 0.07"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <camera name="track" mode="trackcom" pos="0.6 -3.2 0.35" xyaxes="0.98 0.18 0 -0.03 0.16 0.99" fovy="45"/>
      <body name="left_hip_yaw_link" pos="0 0.09 -0.05">
        <joint name="left_hip_yaw" class="hip_yaw" axis="0 0 1"/>
        <inertial pos="0 0 -0.03" mass="1.5" diaginertia="0.0017375 0.0017375 0.001875"/>
        <geom name="left_hip_yaw_geom" contype="6" conaffinity="9" type="cylinder" size="0.05 0.03" pos="0 0 -0.03"/>
        <body name="left_hip_roll_link" pos="0 0 -0.07">
          <joint name="left_hip_roll" class="hip_roll" axis="1 0 0"/>
          <inertial pos="0 0 0" mass="2" diaginertia="0.00333333 0.00406667 0.00406667"/>
          <geom name="left_hip_roll_geom" contype="6" conaffinity="9" type="box" size="0.06 0.05 0.05"/>
          <body name="left_thigh" pos="0 0 0">
            <joint name="left_hip_pitch" class="hip_pitch" axis="0 1 0"/>
            <inertial pos="0 0 -0.14" mass="9" diaginertia="0.108225 0.108225 0.02205"/>
            <geom name="left_thigh_geom" contype="6" conaffinity="9" type="capsule" size="0.06" fromto="0 0 -0.06 0 0 -0.3"/>
            <body name="left_shank" pos="0 0 -0.36">
              <joint name="left_knee" class="knee" axis="0 1 0"/>
              <inertial pos="0 0 -0.13" mass="10" diaginertia="0.117 0.117 0.018"/>
              <geom name="left_shank_geom" contype="6" conaffinity="9" type="capsule" size="0.05" fromto="0 0 -0.05 0 0 -0.29"/>
              <body name="left_ankle_link" pos="0 0 -0.36">
                <joint name="left_ankle_pitch" class="ankle_pitch" axis="0 1 0"/>
                <inertial pos="0 0 0" mass="1.5" diaginertia="0.00125 0.00125 0.0016"/>
                <geom name="left_ankle_geom" contype="6" conaffinity="9" type="cylinder" size="0.035 0.04" zaxis="0 1 0"/>
                <body name="left_foot" pos="0 0 0">
                  <joint name="left_ankle_roll" class="ankle_roll" axis="1 0 0"/>
                  <inertial pos="0 0 -0.065" mass="3.5" diaginertia="0.00729167 0.0189583 0.0247917"/>
                  <geom name="left_sole_geom" contype="6" conaffinity="9" class="sole" type="box" size="0.125 0.075 0.02" pos="0 0 -0.07"/>
                  <site name="left_ankle_ft" pos="0 0 -0.03" size="0.01"/>
                  <site name="left_sole" pos="0 0 -0.09" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_yaw_link" pos="0 -0.09 -0.05">
        <joint name="right_hip_yaw" class="hip_yaw" axis="0 0 1"/>
        <inertial pos="0 0 -0.03" mass="1.5" diaginertia="0.0017375 0.0017375 0.001875"/>
        <geom name="right_hip_yaw_geom" contype="10" conaffinity="5" type="cylinder" size="0.05 0.03" pos="0 0 -0.03"/>
        <body name="right_hip_roll_link" pos="0 0 -0.07">
          <joint name="right_hip_roll" class="hip_roll" axis="1 0 0"/>
          <inertial pos="0 0 0" mass="2" diaginertia="0.00333333 0.00406667 0.00406667"/>
          <geom name="right_hip_roll_geom" contype="10" conaffinity="5" type="box" size="0.06 0.05 0.05"/>
          <body name="right_thigh" pos="0 0 0">
            <joint name="right_hip_pitch" class="hip_pitch" axis="0 1 0"/>
            <inertial pos="0 0 -0.14" mass="9" diaginertia="0.108225 0.108225 0.02205"/>
            <geom name="right_thigh_geom" contype="10" conaffinity="5" type="capsule" size="0.06" fromto="0 0 -0.06 0 0 -0.3"/>
            <body name="right_shank" pos="0 0 -0.36">
              <joint name="right_knee" class="knee" axis="0 1 0"/>
              <inertial pos="0 0 -0.13" mass="10" diaginertia="0.117 0.117 0.018"/>
              <geom name="right_shank_geom" contype="10" conaffinity="5" type="capsule" size="0.05" fromto="0 0 -0.05 0 0 -0.29"/>
              <body name="right_ankle_link" pos="0 0 -0.36">
                <joint name="right_ankle_pitch" class="ankle_pitch" axis="0 1 0"/>
                <inertial pos="0 0 0" mass="1.5" diaginertia="0.00125 0.00125 0.0016"/>
                <geom name="right_ankle_geom" contype="10" conaffinity="5" type="cylinder" size="0.035 0.04" zaxis="0 1 0"/>
                <body name="right_foot" pos="0 0 0">
                  <joint name="right_ankle_roll" class="ankle_roll" axis="1 0 0"/>
                  <inertial pos="0 0 -0.065" mass="3.5" diaginertia="0.00729167 0.0189583 0.0247917"/>
                  <geom name="right_sole_geom" contype="10" conaffinity="5" class="sole" type="box" size="0.125 0.075 0.02" pos="0 0 -0.07"/>
                  <site name="right_ankle_ft" pos="0 0 -0.03" size="0.01"/>
                  <site name="right_sole" pos="0 0 -0.09" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="waist_yaw_link" pos="0 0 0.08">
        <joint name="waist_yaw" class="waist_yaw" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="1.5" diaginertia="0.0016625 0.0016625 0.0027"/>
        <body name="waist_pitch_link" pos="0 0 0">
          <joint name="waist_pitch" class="waist" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="1.5" diaginertia="0.0016625 0.0016625 0.0027"/>
          <geom name="waist_geom" type="cylinder" size="0.06 0.05" zaxis="0 1 0"/>
          <body name="torso" pos="0 0 0">
            <joint name="waist_roll" class="waist" axis="1 0 0"/>
            <inertial pos="0 0 0.38" mass="20" diaginertia="1.3 1.1 0.55"/>
            <geom name="torso_geom" type="box" size="0.13 0.17 0.25" pos="0 0 0.32"/>
            <geom name="neck_geom" type="capsule" size="0.04" fromto="0 0 0.57 0 0 0.68"/>
            <geom name="head_geom" type="sphere" size="0.11" pos="0 0 0.83"/>
            <site name="torso_imu" pos="0 0 0.3" size="0.01"/>
            <body name="left_shoulder_pitch_link" pos="0 0.22 0.48">
              <joint name="left_shoulder_pitch" class="shoulder" axis="0 1 0"/>
              <inertial pos="0 0 0" mass="0.5" diaginertia="0.000533333 0.000533333 0.000533333"/>
              <geom name="left_shoulder_geom" type="sphere" size="0.05"/>
              <body name="left_shoulder_roll_link" pos="0 0 0">
                <joint name="left_shoulder_roll" class="shoulder" axis="1 0 0"/>
                <inertial pos="0 0 -0.03" mass="0.5" diaginertia="0.0003 0.0003 0.0003"/>
                <body name="left_upper_arm" pos="0 0 0">
                  <joint name="left_shoulder_yaw" class="shoulder_yaw" axis="0 0 1"/>
                  <inertial pos="0 0 -0.13" mass="2.2" diaginertia="0.0154871 0.0154871 0.0022275"/>
                  <geom name="left_upper_arm_geom" type="capsule" size="0.04" fromto="0 0 -0.05 0 0 -0.25"/>
                  <body name="left_forearm" pos="0 0 -0.28">
                    <joint name="left_elbow" class="elbow" axis="0 1 0"/>
                    <inertial pos="0 0 -0.13" mass="1.8" diaginertia="0.01422 0.01422 0.00144"/>
                    <geom name="left_forearm_geom" type="capsule" size="0.035" fromto="0 0 -0.03 0 0 -0.24"/>
                    <geom name="left_hand_geom" type="sphere" size="0.045" pos="0 0 -0.29"/>
                  </body>
                </body>
              </body>
            </body>
            <body name="right_shoulder_pitch_link" pos="0 -0.22 0.48">
              <joint name="right_shoulder_pitch" class="shoulder" axis="0 1 0"/>
              <inertial pos="0 0 0" mass="0.5" diaginertia="0.000533333 0.000533333 0.000533333"/>
              <geom name="right_shoulder_geom" type="sphere" size="0.05"/>
              <body name="right_shoulder_roll_link" pos="0 0 0">
                <joint name="right_shoulder_roll" class="shoulder" axis="1 0 0"/>
                <inertial pos="0 0 -0.03" mass="0.5" diaginertia="0.0003 0.0003 0.0003"/>
                <body name="right_upper_arm" pos="0 0 0">
                  <joint name="right_shoulder_yaw" class="shoulder_yaw" axis="0 0 1"/>
                  <inertial pos="0 0 -0.13" mass="2.2" diaginertia="0.0154871 0.0154871 0.0022275"/>
                  <geom name="right_upper_arm_geom" type="capsule" size="0.04" fromto="0 0 -0.05 0 0 -0.25"/>
                  <body name="right_forearm" pos="0 0 -0.28">
                    <joint name="right_elbow" class="elbow" axis="0 1 0"/>
                    <inertial pos="0 0 -0.13" mass="1.8" diaginertia="0.01422 0.01422 0.00144"/>
                    <geom name="right_forearm_geom" type="capsule" size="0.035" fromto="0 0 -0.03 0 0 -0.24"/>
                    <geom name="right_hand_geom" type="sphere" size="0.045" pos="0 0 -0.29"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="left_hip_yaw" joint="left_hip_yaw" gear="1" ctrlrange="-150 150"/>
    <motor name="left_hip_roll" joint="left_hip_roll" gear="1" ctrlrange="-250 250"/>
    <motor name="left_hip_pitch" joint="left_hip_pitch" gear="1" ctrlrange="-300 300"/>
    <motor name="left_knee" joint="left_knee" gear="1" ctrlrange="-300 300"/>
    <motor name="left_ankle_pitch" joint="left_ankle_pitch" gear="1" ctrlrange="-200 200"/>
    <motor name="left_ankle_roll" joint="left_ankle_roll" gear="1" ctrlrange="-150 150"/>
    <motor name="right_hip_yaw" joint="right_hip_yaw" gear="1" ctrlrange="-150 150"/>
    <motor name="right_hip_roll" joint="right_hip_roll" gear="1" ctrlrange="-250 250"/>
    <motor name="right_hip_pitch" joint="right_hip_pitch" gear="1" ctrlrange="-300 300"/>
    <motor name="right_knee" joint="right_knee" gear="1" ctrlrange="-300 300"/>
    <motor name="right_ankle_pitch" joint="right_ankle_pitch" gear="1" ctrlrange="-200 200"/>
    <motor name="right_ankle_roll" joint="right_ankle_roll" gear="1" ctrlrange="-150 150"/>
    <motor name="waist_yaw" joint="waist_yaw" gear="1" ctrlrange="-150 150"/>
    <motor name="waist_pitch" joint="waist_pitch" gear="1" ctrlrange="-250 250"/>
    <motor name="waist_roll" joint="waist_roll" gear="1" ctrlrange="-200 200"/>
    <motor name="left_shoulder_pitch" joint="left_shoulder_pitch" gear="1" ctrlrange="-100 100"/>
    <motor name="left_shoulder_roll" joint="left_shoulder_roll" gear="1" ctrlrange="-100 100"/>
    <motor name="left_shoulder_yaw" joint="left_shoulder_yaw" gear="1" ctrlrange="-80 80"/>
    <motor name="left_elbow" joint="left_elbow" gear="1" ctrlrange="-50 50"/>
    <motor name="right_shoulder_pitch" joint="right_shoulder_pitch" gear="1" ctrlrange="-100 100"/>
    <motor name="right_shoulder_roll" joint="right_shoulder_roll" gear="1" ctrlrange="-100 100"/>
    <motor name="right_shoulder_yaw" joint="right_shoulder_yaw" gear="1" ctrlrange="-80 80"/>
    <motor name="right_elbow" joint="right_elbow" gear="1" ctrlrange="-50 50"/>
  </actuator>
  <sensor>
    <force name="left_ankle_force" site="left_ankle_ft"/>
    <torque name="left_ankle_torque" site="left_ankle_ft"/>
    <force name="right_ankle_force" site="right_ankle_ft"/>
    <torque name="right_ankle_torque" site="right_ankle_ft"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
  </sensor>
  <keyframe>
    <key name="stand" qpos="-0.04098894633 0 0.8718959777 1 0 0 0 0 0 -0.461847589 0.8 -0.338152411 0 0 0 -0.461847589 0.8 -0.338152411 0 0 0 0 0 0 0 -0.3 0 0 0 -0.3"/>
  </keyframe>
</mujoco>
