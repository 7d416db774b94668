<mujoco model="quadrotor">
  <!--
    A 450 mm-class X-frame quadrotor (F450-type frame, 2212 motors, 10x4.5 propellers, 3S 2200 mAh battery).
    Body frame: x forward, y left, z up. Where each number comes from: assets/README.md.
    Rotor order (read by name): front_left, front_right, rear_right, rear_left.
  -->
  <compiler angle="radian"/>

  <default>
    <default class="quad">
      <default class="quad_visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="quad_collision">
        <geom group="3" contype="1" conaffinity="1" density="0" condim="3" friction="0.8 0.01 0.001"/>
      </default>
      <default class="quad_gear">
        <geom type="sphere" size="0.012" group="3" contype="1" conaffinity="1" density="0" condim="3" friction="1.0 0.01 0.001" solref="0.004 1"/>
      </default>
      <default class="rotor">
        <!-- ctrl is rotor thrust in N along the site's z axis; max 6 N each gives thrust-to-weight 2.04. -->
        <motor ctrllimited="true" ctrlrange="0 6.0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="quad_frame" rgba="0.15 0.15 0.17 1"/>
    <material name="quad_arm_front" rgba="0.85 0.2 0.15 1"/>
    <material name="quad_arm_rear" rgba="0.9 0.9 0.9 1"/>
    <material name="quad_battery" rgba="0.2 0.35 0.8 1"/>
    <material name="quad_prop" rgba="0.6 0.6 0.6 0.5"/>
  </asset>

  <worldbody>
    <body name="quad" pos="0 0 1" childclass="quad">
      <freejoint name="quad_root"/>
      <!-- Lumped rigid body: mass and principal inertia from the component budget in assets/README.md. -->
      <inertial pos="0 0 0" mass="1.2" diaginertia="0.00976 0.00991 0.01945"/>

      <geom name="quad_core" class="quad_visual" type="box" size="0.07 0.07 0.025" material="quad_frame"/>
      <geom name="quad_battery" class="quad_visual" type="box" size="0.0525 0.017 0.012" pos="0 0 -0.037" material="quad_battery"/>
      <geom name="quad_arm_fl" class="quad_visual" type="capsule" size="0.008" fromto="0 0 0 0.159 0.159 0" material="quad_arm_front"/>
      <geom name="quad_arm_fr" class="quad_visual" type="capsule" size="0.008" fromto="0 0 0 0.159 -0.159 0" material="quad_arm_front"/>
      <geom name="quad_arm_rr" class="quad_visual" type="capsule" size="0.008" fromto="0 0 0 -0.159 -0.159 0" material="quad_arm_rear"/>
      <geom name="quad_arm_rl" class="quad_visual" type="capsule" size="0.008" fromto="0 0 0 -0.159 0.159 0" material="quad_arm_rear"/>
      <geom name="quad_motor_fl" class="quad_visual" type="cylinder" size="0.014 0.015" pos="0.159 0.159 0.01" material="quad_frame"/>
      <geom name="quad_motor_fr" class="quad_visual" type="cylinder" size="0.014 0.015" pos="0.159 -0.159 0.01" material="quad_frame"/>
      <geom name="quad_motor_rr" class="quad_visual" type="cylinder" size="0.014 0.015" pos="-0.159 -0.159 0.01" material="quad_frame"/>
      <geom name="quad_motor_rl" class="quad_visual" type="cylinder" size="0.014 0.015" pos="-0.159 0.159 0.01" material="quad_frame"/>
      <geom name="quad_prop_fl" class="quad_visual" type="cylinder" size="0.127 0.002" pos="0.159 0.159 0.03" material="quad_prop"/>
      <geom name="quad_prop_fr" class="quad_visual" type="cylinder" size="0.127 0.002" pos="0.159 -0.159 0.03" material="quad_prop"/>
      <geom name="quad_prop_rr" class="quad_visual" type="cylinder" size="0.127 0.002" pos="-0.159 -0.159 0.03" material="quad_prop"/>
      <geom name="quad_prop_rl" class="quad_visual" type="cylinder" size="0.127 0.002" pos="-0.159 0.159 0.03" material="quad_prop"/>

      <geom name="quad_hull" class="quad_collision" type="box" size="0.07 0.07 0.05" pos="0 0 -0.02"/>
      <geom name="quad_guard_fl" class="quad_collision" type="sphere" size="0.03" pos="0.159 0.159 0"/>
      <geom name="quad_guard_fr" class="quad_collision" type="sphere" size="0.03" pos="0.159 -0.159 0"/>
      <geom name="quad_guard_rr" class="quad_collision" type="sphere" size="0.03" pos="-0.159 -0.159 0"/>
      <geom name="quad_guard_rl" class="quad_collision" type="sphere" size="0.03" pos="-0.159 0.159 0"/>
      <!-- landing gear: four rubber feet under the hull (a 450-class landing-gear kit: 0.14 m track, feet 0.1 m
           below the centre of mass); the quad rests on them 0.112 m above the surface -->
      <geom name="quad_foot_fl" class="quad_gear" pos="0.07 0.07 -0.1"/>
      <geom name="quad_foot_fr" class="quad_gear" pos="0.07 -0.07 -0.1"/>
      <geom name="quad_foot_rr" class="quad_gear" pos="-0.07 -0.07 -0.1"/>
      <geom name="quad_foot_rl" class="quad_gear" pos="-0.07 0.07 -0.1"/>
      <!-- contact switches in the feet (a touch sensor reads the normal force inside its site) -->
      <site name="quad_foot_fl" pos="0.07 0.07 -0.1" size="0.016" group="4"/>
      <site name="quad_foot_fr" pos="0.07 -0.07 -0.1" size="0.016" group="4"/>
      <site name="quad_foot_rr" pos="-0.07 -0.07 -0.1" size="0.016" group="4"/>
      <site name="quad_foot_rl" pos="-0.07 0.07 -0.1" size="0.016" group="4"/>
      <geom name="quad_leg_l" class="quad_visual" type="capsule" size="0.005" fromto="0.07 0.07 -0.1 -0.07 0.07 -0.1" material="quad_frame"/>
      <geom name="quad_leg_r" class="quad_visual" type="capsule" size="0.005" fromto="0.07 -0.07 -0.1 -0.07 -0.07 -0.1" material="quad_frame"/>

      <!-- gripper: a suction cup under the centre of mass (assets/README.md); its pad is a massless body of its own,
           welded to the quad, so that the adhesion actuator acts on its contacts only. It collides with the payload
           alone (contype/conaffinity 2), and its face is 22 mm above the feet's bottom: a landed quad never
           touches the pad with it. margin = gap = 2 mm: MuJoCo finds the payload's face within 2 mm of the cup's (the
           lip of a suction cup), where the adhesion pulls but no contact force acts until they touch; a face tilted
           by a degree stays held across the cup instead of hinging on one edge. -->
      <geom name="quad_gripper_stem" class="quad_visual" type="cylinder" size="0.006 0.0075" pos="0 0 -0.0775" material="quad_frame"/>
      <geom name="quad_gripper_cup" class="quad_visual" type="cylinder" size="0.025 0.0025" pos="0 0 -0.0875" rgba="0.9 0.5 0.1 1"/>
      <body name="quad_gripper" pos="0 0 0">
        <geom name="quad_gripper" type="box" size="0.025 0.025 0.0025" pos="0 0 -0.0875" margin="0.002" gap="0.002" group="3" contype="2" conaffinity="2" density="0" condim="3" friction="1.0 0.01 0.001" solref="0.004 1"/>
        <!-- the gripper's contact switch (a touch sensor reads the normal force inside its site) -->
        <site name="quad_gripper" type="box" size="0.027 0.027 0.004" pos="0 0 -0.0885" group="4"/>
      </body>

      <site name="quad_imu" pos="0 0 0" size="0.01" rgba="1 1 0 1" group="4"/>
      <!-- Rotor sites on the rotor plane (z = 0, through the centre of mass); thrust acts along site z. -->
      <site name="rotor_front_left" pos="0.159 0.159 0" size="0.01" group="4"/>
      <site name="rotor_front_right" pos="0.159 -0.159 0" size="0.01" group="4"/>
      <site name="rotor_rear_right" pos="-0.159 -0.159 0" size="0.01" group="4"/>
      <site name="rotor_rear_left" pos="-0.159 0.159 0" size="0.01" group="4"/>
      <!-- Downward camera: looks along body -z, image up = body +x. -->
      <camera name="quad_down" pos="0 0 -0.05" xyaxes="0 -1 0 1 0 0" fovy="90"/>
      <camera name="quad_chase" pos="-1.6 0 0.8" xyaxes="0 -1 0 0.45 0 0.89" mode="track"/>
    </body>
  </worldbody>

  <custom>
    <!-- k_f: each rotor's thrust per rotor speed squared, N / (rad/s)^2 (T = k_f w^2; assets/README.md), for a
         mixer that speaks rotor speeds (Airframe.rotor_thrust_coeff); nothing simulated reads it -->
    <numeric name="rotor_thrust_coeff" data="1.42e-5"/>
  </custom>

  <actuator>
    <!-- gear = [force (3), torque (3)] in the site frame: unit thrust along z and the propeller's reaction
         yaw moment k = 0.016 N m per N. Front-left and rear-right spin counter-clockwise seen from above
         (reaction -z); front-right and rear-left spin clockwise (reaction +z). -->
    <motor name="thrust_front_left" class="rotor" site="rotor_front_left" gear="0 0 1 0 0 -0.016"/>
    <motor name="thrust_front_right" class="rotor" site="rotor_front_right" gear="0 0 1 0 0 0.016"/>
    <motor name="thrust_rear_right" class="rotor" site="rotor_rear_right" gear="0 0 1 0 0 -0.016"/>
    <motor name="thrust_rear_left" class="rotor" site="rotor_rear_left" gear="0 0 1 0 0 0.016"/>
    <!-- the gripper: ctrl 0 (off) or 1 (on) pulls what its pad touches with 30 N (assets/README.md); MuJoCo's
         adhesion acts only on the contacts it finds (within the cup's 2 mm margin), so it cannot grasp from a
         distance -->
    <adhesion name="gripper" body="quad_gripper" ctrlrange="0 1" gain="30"/>
  </actuator>

  <sensor>
    <gyro name="quad_gyro" site="quad_imu"/>
    <accelerometer name="quad_accel" site="quad_imu"/>
    <framepos name="quad_pos" objtype="site" objname="quad_imu"/>
    <framequat name="quad_quat" objtype="site" objname="quad_imu"/>
    <framelinvel name="quad_linvel" objtype="site" objname="quad_imu"/>
    <touch name="quad_touch_fl" site="quad_foot_fl"/>
    <touch name="quad_touch_fr" site="quad_foot_fr"/>
    <touch name="quad_touch_rr" site="quad_foot_rr"/>
    <touch name="quad_touch_rl" site="quad_foot_rl"/>
    <touch name="quad_gripper_touch" site="quad_gripper"/>
  </sensor>

  <keyframe>
    <!-- m g / 4 = 1.2 * 9.81 / 4 = 2.943 N per rotor holds the quad still at 1 m. -->
    <key name="hover" qpos="0 0 1 1 0 0 0" ctrl="2.943 2.943 2.943 2.943 0"/>
  </keyframe>
</mujoco>
