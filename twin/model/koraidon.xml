<!--
  Koraidon: a rideable two-wheeled robot with quadruped form.

  Modelled after Sumioka et al., "Control Design for a Rideable Animatronic
  Two-Wheeled Robot with Quadruped Form" (Honda R&D). The paper gives no
  dimensions beyond the character's size (2.5 m long) and weight (303 kg); every
  other number here is our choice, tabled with its reason in README.md. Derived
  quantities (m, h, I_x, L, L_f, omega, ...) are computed from the compiled model
  by twin/model/table1.py, never typed twice.

  Frame: x forward, y left, z up. Units: SI, angles in radians.
  Tyres: ellipsoids with semi-axes (R, b, R): the contact stays on the tyre's
  centreline and the section radius at the contact is R_S = b^2 / R.
-->
<mujoco model="koraidon">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="koraidon">
      <joint damping="0.5" armature="0.01"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <!-- Robot collides with the world only (contype 2 / floor conaffinity 2). -->
        <geom contype="2" conaffinity="1" group="3" mass="0" friction="1.0 0.005 0.0001"/>
        <default class="tyre">
          <geom type="ellipsoid" size="0.15 0.03 0.15" condim="3" solref="0.004 1" friction="1.2 0.005 0.0001"/>
        </default>
        <default class="foot">
          <!-- Polyurethane soles: soft, well damped contact. -->
          <geom solref="0.03 1.2" solimp="0.8 0.95 0.01" friction="0.9"/>
        </default>
        <default class="outrigger">
          <geom type="sphere" size="0.04" solref="0.01 1"/>
        </default>
      </default>
      <default class="limb">
        <joint damping="2" armature="0.05"/>
        <position kp="1500" kv="60" forcerange="-300 300"/>
      </default>
      <default class="hindlimb">
        <joint damping="2" armature="0.05"/>
        <position kp="2000" kv="80" forcerange="-350 350"/>
      </default>
      <default class="neck">
        <!-- Stiff: the 20 kg head and neck hang 0.45 m ahead of the pitch axis. -->
        <joint damping="2" armature="0.05"/>
        <position kp="5000" kv="120" forcerange="-200 200"/>
      </default>
      <default class="wheel">
        <joint damping="0.05" armature="0.02"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="scale_red" rgba="0.72 0.12 0.10 1"/>
    <material name="belly_white" rgba="0.92 0.90 0.84 1"/>
    <material name="dark" rgba="0.12 0.12 0.14 1"/>
    <material name="tyre" rgba="0.08 0.08 0.08 1"/>
    <material name="rim" rgba="0.78 0.78 0.80 1"/>
    <material name="accent" rgba="0.95 0.75 0.10 1"/>
    <material name="foot" rgba="0.35 0.30 0.28 1"/>
    <material name="rider" rgba="0.20 0.35 0.70 1"/>
    <material name="skin" rgba="0.90 0.72 0.58 1"/>
    <material name="outrigger" rgba="0.95 0.55 0.10 1"/>
  </asset>

  <worldbody>
    <body name="torso" pos="0 0 0.9" childclass="koraidon">
      <freejoint name="root"/>
      <site name="imu" pos="0 0 0" size="0.02"/>
      <!-- Trunk: 185 kg of frame, batteries and exterior. -->
      <geom name="torso" class="visual" type="box" size="0.75 0.28 0.22" mass="198" material="scale_red"/>
      <geom name="belly" class="visual" type="box" pos="0.05 0 -0.2" size="0.62 0.24 0.05" material="belly_white"/>
      <geom name="chest" class="visual" type="ellipsoid" pos="0.72 0 0.02" size="0.18 0.27 0.22" material="belly_white"/>
      <geom name="tail" class="visual" type="capsule" fromto="-0.72 0 0.08 -1.05 0 0.22" size="0.09" mass="5" material="scale_red"/>
      <geom name="saddle" class="visual" type="box" pos="-0.1 0 0.245" size="0.22 0.2 0.03" material="dark"/>
      <geom name="grip_bar" class="visual" type="capsule" fromto="0.32 -0.24 0.48 0.32 0.24 0.48" size="0.018" material="dark"/>
      <geom name="grip_post" class="visual" type="capsule" fromto="0.38 0 0.22 0.32 0 0.48" size="0.025" material="dark"/>
      <geom name="footpeg_left" class="visual" type="capsule" fromto="-0.02 0.28 -0.12 -0.02 0.38 -0.12" size="0.015" material="rim"/>
      <geom name="footpeg_right" class="visual" type="capsule" fromto="-0.02 -0.28 -0.12 -0.02 -0.38 -0.12" size="0.015" material="rim"/>
      <!-- Trunk collision: only for falls, so a fall is caught by the floor. -->
      <geom name="torso_collision" class="collision" type="box" size="0.75 0.28 0.22"/>

      <!-- Outriggers: spheres that touch the ground exactly when |phi_b| = 0.088 rad
           (test_model.py::test_outriggers_touch_at_0088_rad). -->
      <geom name="outrigger_arm_left" class="visual" type="capsule" fromto="-0.1 0.26 -0.2 -0.1 0.58 -0.8087" size="0.02" mass="1" material="outrigger"/>
      <geom name="outrigger_arm_right" class="visual" type="capsule" fromto="-0.1 -0.26 -0.2 -0.1 -0.58 -0.8087" size="0.02" mass="1" material="outrigger"/>
      <geom name="outrigger_left" class="outrigger" pos="-0.1 0.58 -0.8087" material="outrigger" mass="1"/>
      <geom name="outrigger_right" class="outrigger" pos="-0.1 -0.58 -0.8087" material="outrigger" mass="1"/>

      <!-- Front wheel: steered about an axis tilted back by the caster angle
           theta_cf = 0.2 rad, through the wheel centre (trail R_f tan theta_cf). -->
      <body name="front_fork" pos="1.05 0 -0.75">
        <joint name="front_steer" axis="-0.19867 0 0.98007" range="-0.3 0.3" damping="5"/>
        <geom name="front_fork" class="visual" type="capsule" fromto="0 0.06 0 -0.06 0.06 0.3" size="0.02" mass="2.5" material="dark"/>
        <geom name="front_fork_2" class="visual" type="capsule" fromto="0 -0.06 0 -0.06 -0.06 0.3" size="0.02" mass="2.5" material="dark"/>
        <body name="front_wheel">
          <joint name="front_wheel" class="wheel" axis="0 1 0"/>
          <geom name="front_tyre" class="tyre"/>
          <geom name="front_rim" class="visual" type="cylinder" size="0.12 0.035" zaxis="0 1 0" mass="8" material="rim"/>
          <geom name="front_spoke" class="visual" type="box" size="0.115 0.037 0.02" material="accent"/>
        </body>
      </body>

      <!-- Rear wheel: theta_cr = 0 (vertical steering axis through the contact),
           steering range [-pi/2, pi/2], driven spin joint. -->
      <body name="rear_yoke" pos="-0.55 0 -0.75">
        <joint name="rear_steer" axis="0 0 1" range="-1.5707963 1.5707963" damping="5"/>
        <geom name="rear_yoke" class="visual" type="capsule" fromto="0 0 0.16 0 0 0.42" size="0.04" mass="5" material="dark"/>
        <body name="rear_wheel">
          <joint name="rear_wheel" class="wheel" axis="0 1 0"/>
          <geom name="rear_tyre" class="tyre"/>
          <geom name="rear_rim" class="visual" type="cylinder" size="0.12 0.035" zaxis="0 1 0" mass="8" material="rim"/>
          <geom name="rear_spoke" class="visual" type="box" size="0.115 0.037 0.02" material="accent"/>
        </body>
      </body>

      <!-- Forelimbs: shoulder, elbow and foot pitch (theta_y), all sagittal. -->
      <body name="lf_upper" pos="0.68 0.27 -0.06">
        <joint name="lf_shoulder" class="limb" axis="0 1 0" range="-1.0 1.2"/>
        <geom name="lf_upper" class="visual" type="capsule" fromto="0 0 0 0 0 -0.42" size="0.075" mass="6" material="scale_red"/>
        <body name="lf_lower" pos="0 0 -0.42">
          <joint name="lf_elbow" class="limb" axis="0 1 0" range="-2.2 0.05"/>
          <geom name="lf_lower" class="visual" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.055" mass="4" material="scale_red"/>
          <body name="lf_foot" pos="0 0 -0.4">
            <joint name="lf_foot" class="limb" axis="0 1 0" range="-1.0 1.2"/>
            <geom name="lf_foot" class="visual" type="box" pos="0.06 0 -0.02" size="0.1 0.06 0.02" mass="2" material="foot"/>
            <geom name="lf_sole" class="foot" type="box" pos="0.06 0 -0.02" size="0.1 0.06 0.02"/>
            <site name="lf_toe" pos="0.16 0 -0.04" size="0.015"/>
          </body>
        </body>
      </body>
      <body name="rf_upper" pos="0.68 -0.27 -0.06">
        <joint name="rf_shoulder" class="limb" axis="0 1 0" range="-1.0 1.2"/>
        <geom name="rf_upper" class="visual" type="capsule" fromto="0 0 0 0 0 -0.42" size="0.075" mass="6" material="scale_red"/>
        <body name="rf_lower" pos="0 0 -0.42">
          <joint name="rf_elbow" class="limb" axis="0 1 0" range="-2.2 0.05"/>
          <geom name="rf_lower" class="visual" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.055" mass="4" material="scale_red"/>
          <body name="rf_foot" pos="0 0 -0.4">
            <joint name="rf_foot" class="limb" axis="0 1 0" range="-1.0 1.2"/>
            <geom name="rf_foot" class="visual" type="box" pos="0.06 0 -0.02" size="0.1 0.06 0.02" mass="2" material="foot"/>
            <geom name="rf_sole" class="foot" type="box" pos="0.06 0 -0.02" size="0.1 0.06 0.02"/>
            <site name="rf_toe" pos="0.16 0 -0.04" size="0.015"/>
          </body>
        </body>
      </body>

      <!-- Hindlimbs: hip and knee, sagittal. -->
      <body name="lh_thigh" pos="-0.55 0.25 -0.02">
        <joint name="lh_hip" class="hindlimb" axis="0 1 0" range="-1.2 1.2"/>
        <geom name="lh_thigh" class="visual" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.09" mass="8" material="scale_red"/>
        <body name="lh_shank" pos="0 0 -0.45">
          <joint name="lh_knee" class="hindlimb" axis="0 1 0" range="0.0 2.2"/>
          <geom name="lh_shank" class="visual" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.06" mass="5" material="scale_red"/>
          <geom name="lh_foot" class="visual" type="sphere" pos="0 0 -0.4" size="0.05" material="foot"/>
          <geom name="lh_sole" class="foot" type="sphere" pos="0 0 -0.4" size="0.05"/>
          <site name="lh_toe" pos="0 0 -0.45" size="0.015"/>
        </body>
      </body>
      <body name="rh_thigh" pos="-0.55 -0.25 -0.02">
        <joint name="rh_hip" class="hindlimb" axis="0 1 0" range="-1.2 1.2"/>
        <geom name="rh_thigh" class="visual" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.09" mass="8" material="scale_red"/>
        <body name="rh_shank" pos="0 0 -0.45">
          <joint name="rh_knee" class="hindlimb" axis="0 1 0" range="0.0 2.2"/>
          <geom name="rh_shank" class="visual" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.06" mass="5" material="scale_red"/>
          <geom name="rh_foot" class="visual" type="sphere" pos="0 0 -0.4" size="0.05" material="foot"/>
          <geom name="rh_sole" class="foot" type="sphere" pos="0 0 -0.4" size="0.05"/>
          <site name="rh_toe" pos="0 0 -0.45" size="0.015"/>
        </body>
      </body>

      <!-- Neck (yaw, then pitch) and head. -->
      <body name="neck" pos="0.78 0 0.2">
        <joint name="neck_yaw" class="neck" axis="0 0 1" range="-0.5 0.5"/>
        <geom name="neck_base" class="visual" type="sphere" size="0.1" mass="3" material="scale_red"/>
        <body name="head" pos="0 0 0">
          <joint name="neck_pitch" class="neck" axis="0 1 0" range="-0.35 0.35"/>
          <geom name="neck" class="visual" type="capsule" fromto="0 0 0 0.3 0 0.2" size="0.09" mass="5" material="scale_red"/>
          <geom name="head" class="visual" type="box" pos="0.45 0 0.22" size="0.2 0.13 0.11" mass="12" material="scale_red"/>
          <geom name="jaw" class="visual" type="box" pos="0.5 0 0.1" size="0.16 0.1 0.03" material="belly_white"/>
          <geom name="eye_left" class="visual" type="sphere" pos="0.55 0.12 0.27" size="0.03" material="accent"/>
          <geom name="eye_right" class="visual" type="sphere" pos="0.55 -0.12 0.27" size="0.03" material="accent"/>
          <geom name="crest" class="visual" type="capsule" fromto="0.35 0 0.33 0.1 0 0.45" size="0.03" material="accent"/>
        </body>
      </body>

      <!-- Rider: 70 kg by default (twin/model/loader.py rescales or removes it).
           rider_lean > 0 leans toward +y (left): the joint axis is -x. -->
      <body name="rider" pos="-0.1 0 0.275">
        <joint name="rider_lean" axis="-1 0 0" range="-0.3 0.3" damping="20" armature="0.5"/>
        <geom name="rider_pelvis" class="visual" type="box" pos="0 0 0.05" size="0.12 0.16 0.07" mass="12" material="rider"/>
        <geom name="rider_torso" class="visual" type="capsule" fromto="0 0 0.12 0.05 0 0.5" size="0.13" mass="30" material="rider"/>
        <geom name="rider_head" class="visual" type="sphere" pos="0.07 0 0.68" size="0.1" mass="5" material="skin"/>
        <geom name="rider_arm_left" class="visual" type="capsule" fromto="0.05 0.17 0.45 0.42 0.22 0.22" size="0.04" mass="3" material="rider"/>
        <geom name="rider_arm_right" class="visual" type="capsule" fromto="0.05 -0.17 0.45 0.42 -0.22 0.22" size="0.04" mass="3" material="rider"/>
        <geom name="rider_thigh_left" class="visual" type="capsule" fromto="0 0.12 0.02 0.2 0.3 -0.12" size="0.07" mass="6" material="rider"/>
        <geom name="rider_thigh_right" class="visual" type="capsule" fromto="0 -0.12 0.02 0.2 -0.3 -0.12" size="0.07" mass="6" material="rider"/>
        <geom name="rider_shin_left" class="visual" type="capsule" fromto="0.2 0.3 -0.12 0.08 0.33 -0.38" size="0.05" mass="2.5" material="dark"/>
        <geom name="rider_shin_right" class="visual" type="capsule" fromto="0.2 -0.3 -0.12 0.08 -0.33 -0.38" size="0.05" mass="2.5" material="dark"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="front_steer" joint="front_steer" class="koraidon" kp="800" kv="40" ctrlrange="-0.3 0.3" forcerange="-150 150"/>
    <position name="rear_steer" joint="rear_steer" class="koraidon" kp="1500" kv="40" ctrlrange="-1.5707963 1.5707963" forcerange="-250 250"/>
    <motor name="rear_wheel" joint="rear_wheel" class="koraidon" ctrlrange="-200 200"/>
    <position name="lf_shoulder" joint="lf_shoulder" class="limb" ctrlrange="-1.0 1.2"/>
    <position name="lf_elbow" joint="lf_elbow" class="limb" ctrlrange="-2.2 0.05"/>
    <position name="lf_foot" joint="lf_foot" class="limb" ctrlrange="-1.0 1.2"/>
    <position name="rf_shoulder" joint="rf_shoulder" class="limb" ctrlrange="-1.0 1.2"/>
    <position name="rf_elbow" joint="rf_elbow" class="limb" ctrlrange="-2.2 0.05"/>
    <position name="rf_foot" joint="rf_foot" class="limb" ctrlrange="-1.0 1.2"/>
    <position name="lh_hip" joint="lh_hip" class="hindlimb" ctrlrange="-1.2 1.2"/>
    <position name="lh_knee" joint="lh_knee" class="hindlimb" ctrlrange="0.0 2.2"/>
    <position name="rh_hip" joint="rh_hip" class="hindlimb" ctrlrange="-1.2 1.2"/>
    <position name="rh_knee" joint="rh_knee" class="hindlimb" ctrlrange="0.0 2.2"/>
    <position name="neck_yaw" joint="neck_yaw" class="neck" ctrlrange="-0.5 0.5"/>
    <position name="neck_pitch" joint="neck_pitch" class="neck" ctrlrange="-0.35 0.35"/>
    <position name="rider_lean" joint="rider_lean" class="koraidon" kp="3000" kv="300" ctrlrange="-0.3 0.3" forcerange="-800 800"/>
  </actuator>

  <sensor>
    <!-- What the paper's robot measures (Fig. 2): body posture from an IMU,
         motor angles, the rear wheel's velocity. -->
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <jointpos name="front_steer_pos" joint="front_steer"/>
    <jointpos name="rear_steer_pos" joint="rear_steer"/>
    <jointvel name="rear_wheel_vel" joint="rear_wheel"/>
    <jointvel name="front_wheel_vel" joint="front_wheel"/>
    <jointpos name="lf_shoulder_pos" joint="lf_shoulder"/>
    <jointpos name="lf_elbow_pos" joint="lf_elbow"/>
    <jointpos name="lf_foot_pos" joint="lf_foot"/>
    <jointpos name="rf_shoulder_pos" joint="rf_shoulder"/>
    <jointpos name="rf_elbow_pos" joint="rf_elbow"/>
    <jointpos name="rf_foot_pos" joint="rf_foot"/>
    <jointpos name="lh_hip_pos" joint="lh_hip"/>
    <jointpos name="lh_knee_pos" joint="lh_knee"/>
    <jointpos name="rh_hip_pos" joint="rh_hip"/>
    <jointpos name="rh_knee_pos" joint="rh_knee"/>
    <jointpos name="neck_yaw_pos" joint="neck_yaw"/>
    <jointpos name="neck_pitch_pos" joint="neck_pitch"/>
    <jointpos name="rider_lean_pos" joint="rider_lean"/>
  </sensor>

  <keyframe>
    <!-- standing: rear wheel sideways, delta_r = +pi/2 (standstill mode) -->
    <key name="home" qpos="0 0 0.9 1 0 0 0 0 0 1.5707963 0 0.5 -0.78 0.28 0.5 -0.78 0.28 -0.4 0.8 -0.4 0.8 0 0 0" ctrl="0 1.5707963 0 0.5 -0.78 0.28 0.5 -0.78 0.28 -0.4 0.8 -0.4 0.8 0 0 0"/>
    <!-- standing with delta_r = -pi/2 -->
    <key name="standing_minus" qpos="0 0 0.9 1 0 0 0 0 0 -1.5707963 0 0.5 -0.78 0.28 0.5 -0.78 0.28 -0.4 0.8 -0.4 0.8 0 0 0" ctrl="0 -1.5707963 0 0.5 -0.78 0.28 0.5 -0.78 0.28 -0.4 0.8 -0.4 0.8 0 0 0"/>
    <!-- riding: rear wheel straight, delta_r = 0 (wheeled locomotion mode) -->
    <key name="riding" qpos="0 0 0.9 1 0 0 0 0 0 0 0 0.5 -0.78 0.28 0.5 -0.78 0.28 -0.4 0.8 -0.4 0.8 0 0 0" ctrl="0 0 0 0.5 -0.78 0.28 0.5 -0.78 0.28 -0.4 0.8 -0.4 0.8 0 0 0"/>
  </keyframe>
</mujoco>
