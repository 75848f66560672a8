<!--
  ROBOTIS OP3 (20 x Dynamixel XM430-W350), biped's MJCF of the robot's body.

  Where the numbers come from
  - Kinematic tree, link frames (body pos/quat), joint names and axes, and every link's mass,
    centre of mass and inertia: the ROBOTIS OP3 URDF (ROBOTIS-GIT/ROBOTIS-OP3-Common,
    op3_description), as converted to MJCF by the MuJoCo Menagerie (robotis_op3, licensed
    under the Apache License 2.0).  The numbers are theirs; this file and its collision
    geometry are biped's own.
  - Soles: the Menagerie's two boxes per foot (a 127 x 56 mm plate and a 114 x 78 mm plate,
    both 8 mm thick, centred under the ankle pitch axis and 13 mm outward of it).
  - Collision geometry: primitives sized to the bounding boxes of the links' convex hulls in
    the Menagerie model (its simplified_convex meshes), no meshes.
  - Actuators and joint friction: see the <default> below.

  Frames: x forward, y left, z up.  Every joint at 0 is the OP3's home position: standing
  straight, legs straight, arms stretched out sideways (a T pose), head level.  The torso
  (body_link) origin is the midpoint between the hip yaw axes, 0.27915 m above the soles
  (hip pitch 0.0285 + thigh 0.11015 + shin 0.110 + ankle to sole 0.0305).

  Conventions kept for biped's own reader of this file (biped's gait planner, no MuJoCo):
  angles in radians; bodies placed by pos and optional quat only; one hinge per body
  (the root has a free joint); the sole geoms are class "sole", named l_sole, l_sole_wide,
  r_sole, r_sole_wide.  No floor, no light, no camera: the simulation world adds them.
-->
<mujoco model="biped_op3">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <!-- The geared servo's own dynamics (Dynamixel XM430-W350 at 12 V).  Its DC motor gives
         torque = stall * (duty - speed / no-load speed), stall 4.1 N*m, no load 46 rpm
         (4.82 rad/s; ROBOTIS e-Manual, XM430-W350 specifications): the back-EMF term is a
         damping of 4.1 / 4.82 = 0.851 N*m*s/rad, so that at full duty the torque falls
         linearly to 0 at 276 deg/s (the Menagerie's 1.084 would stop it at 217 deg/s).
         The duty part is the actuator below.  Armature (reflected rotor inertia) 0.045
         kg*m^2 and dry gear friction 0.03 N*m as the Menagerie's OP3.
         Range: the XM430's full turn; the servo angle limits are enforced by biped's servo
         map, the mechanical stops by the collision geometry. -->
    <joint type="hinge" damping="0.851" armature="0.045" frictionloss="0.03"
           range="-3.14159 3.14159"/>
    <!-- Contact time constant 4 ms (twice the 2 ms time step), as the Menagerie's OP3. -->
    <geom solref="0.004 1" rgba="0.75 0.75 0.78 1"/>
    <!-- Dynamixel XM430-W350 in position mode: kp 21.1 N*m/rad as the Menagerie's OP3;
         the drive (the PWM duty times the stall torque) limited to the stall torque, 4.1 N*m
         at 12 V (the Menagerie uses 5 N*m); with the joint's damping above this is the
         servo's torque-speed line.  biped's simulation scales the range by PWM Limit / 885,
         which scales the whole line as a lower duty does. -->
    <position kp="21.1" forcerange="-4.1 4.1" ctrlrange="-3.14159 3.14159"/>
    <default class="torso">
      <geom type="box" rgba="0.25 0.25 0.28 1"/>
    </default>
    <default class="link">
      <geom type="box"/>
    </default>
    <default class="arm">
      <geom type="capsule" size="0.016"/>
    </default>
    <default class="sole">
      <geom type="box" mass="0" rgba="0.15 0.35 0.6 1"/>
    </default>
  </default>

  <worldbody>
    <body name="body_link" pos="0 0 0.27915">
      <freejoint name="root"/>
      <inertial pos="-0.01501 0.00013 0.06582" quat="0.704708 0.704003 0.0667707 -0.0575246"
                mass="1.34928" diaginertia="0.00341264 0.00316574 0.00296931"/>
      <site name="torso" size="0.005"/>
      <!-- The trunk (narrower at its bottom and top), the two handles on its back and the
           two bumps at its front. -->
      <geom name="torso_lower" class="torso" pos="-0.0114 0 0.01825" size="0.0514 0.049 0.01775"/>
      <geom name="torso" class="torso" pos="-0.01625 0 0.07375" size="0.05575 0.0595 0.03775"/>
      <geom name="torso_upper" class="torso" pos="-0.00875 0 0.12375" size="0.03325 0.0595 0.01225"/>
      <geom name="torso_handle_l" class="torso" pos="-0.088 0.0525 0.076" size="0.016 0.005 0.0315"/>
      <geom name="torso_handle_r" class="torso" pos="-0.088 -0.0525 0.076" size="0.016 0.005 0.0315"/>
      <geom name="torso_front_l" class="torso" pos="0.0545 0.052 0.0805" size="0.016 0.005 0.0315"/>
      <geom name="torso_front_r" class="torso" pos="0.0545 -0.052 0.0805" size="0.016 0.005 0.0315"/>

      <body name="head_pan_link" pos="-0.001 0 0.1365">
        <joint name="head_pan" axis="0 0 1"/>
        <inertial pos="0.00233 0 0.00823" quat="0.663575 0.663575 0.244272 -0.244272"
                  mass="0.01176" diaginertia="4.23401e-06 3.60599e-06 1.65e-06"/>
        <geom name="neck" class="link" pos="0.0037 0 0.0155" size="0.0163 0.021 0.0155"/>
        <body name="head_tilt_link" pos="0.01 0.019 0.0285">
          <joint name="head_tilt" axis="0 -1 0"/>
          <inertial pos="0.0023 -0.01863 0.0277" quat="0.997312 0.00973825 0.0726131 -0.00102702"
                    mass="0.13631" diaginertia="0.000107452 8.72266e-05 4.39413e-05"/>
          <!-- The tilt bracket, then the head (with the camera bumps at its front). -->
          <geom name="head_bracket" class="link" pos="0 -0.019 0.00685" size="0.0143 0.019 0.01815"/>
          <geom name="head" class="torso" pos="0.006 -0.01895 0.0459" size="0.0223 0.04705 0.0209"/>
        </body>
      </body>

      <!-- Arms: along +y (left) / -y (right) at the home position. -->
      <body name="l_sho_pitch_link" pos="-0.001 0.06 0.111">
        <joint name="l_sho_pitch" axis="0 1 0"/>
        <inertial pos="0 0.00823 -0.00233" quat="0.244272 0.663575 0.244272 0.663575"
                  mass="0.01176" diaginertia="4.23401e-06 3.60599e-06 1.65e-06"/>
        <geom name="l_shoulder" class="link" pos="0 0.0155 -0.0037" size="0.021 0.0155 0.0163"/>
        <body name="l_sho_roll_link" pos="0.019 0.0285 -0.01">
          <joint name="l_sho_roll" axis="-1 0 0"/>
          <inertial pos="-0.01844 0.04514 0.00028" quat="0.501853 0.50038 -0.498173 0.499588"
                    mass="0.17758" diaginertia="0.000234742 0.00022804 3.04183e-05"/>
          <geom name="l_upper_arm" class="arm" fromto="-0.019 0.005 0 -0.019 0.086 0"/>
          <body name="l_el_link" pos="0 0.0904 -0.0001">
            <joint name="l_el" axis="1 0 0"/>
            <inertial pos="-0.019 0.07033 0.0038" quat="0.483289 0.51617 -0.51617 0.483289"
                      mass="0.04127" diaginertia="6.8785e-05 6.196e-05 1.2065e-05"/>
            <geom name="l_forearm" class="arm" fromto="-0.019 0.013 0 -0.019 0.131 0"/>
          </body>
        </body>
      </body>

      <body name="r_sho_pitch_link" pos="-0.001 -0.06 0.111">
        <joint name="r_sho_pitch" axis="0 -1 0"/>
        <inertial pos="0 -0.00823 -0.00233" quat="-0.244272 0.663575 -0.244272 0.663575"
                  mass="0.01176" diaginertia="4.23401e-06 3.60599e-06 1.65e-06"/>
        <geom name="r_shoulder" class="link" pos="0 -0.0155 -0.0037" size="0.021 0.0155 0.0163"/>
        <body name="r_sho_roll_link" pos="0.019 -0.0285 -0.01">
          <joint name="r_sho_roll" axis="-1 0 0"/>
          <inertial pos="-0.01844 -0.04514 0.00028" quat="0.50038 0.501853 -0.499588 0.498173"
                    mass="0.17758" diaginertia="0.000234742 0.00022804 3.04183e-05"/>
          <geom name="r_upper_arm" class="arm" fromto="-0.019 -0.005 0 -0.019 -0.086 0"/>
          <body name="r_el_link" pos="0 -0.0904 -0.0001">
            <joint name="r_el" axis="1 0 0"/>
            <inertial pos="-0.019 -0.07033 0.0038" quat="0.51617 0.483289 -0.483289 0.51617"
                      mass="0.04127" diaginertia="6.8785e-05 6.196e-05 1.2065e-05"/>
            <geom name="r_forearm" class="arm" fromto="-0.019 -0.013 0 -0.019 -0.131 0"/>
          </body>
        </body>
      </body>

      <!-- Legs: hip yaw axes 0.035 m either side of the torso origin. -->
      <body name="l_hip_yaw_link" pos="0 0.035 0">
        <joint name="l_hip_yaw" axis="0 0 -1"/>
        <inertial pos="-0.00157 0 -0.00774" quat="0.499041 0.500957 0.500957 0.499041"
                  mass="0.01181" diaginertia="4.3e-06 4.12004e-06 1.50996e-06"/>
        <geom name="l_hip_yaw" class="link" pos="-0.0015 0 -0.0155" size="0.0225 0.0125 0.0155"/>
        <body name="l_hip_roll_link" pos="-0.024 0 -0.0285">
          <joint name="l_hip_roll" axis="-1 0 0"/>
          <inertial pos="0.00388 0.00028 -0.01214" quat="0.502657 0.490852 0.498494 0.507842"
                    mass="0.17886" diaginertia="0.000125243 0.000108598 4.65693e-05"/>
          <geom name="l_hip_servos" class="link" pos="0.00115 0 -0.012" size="0.03715 0.017 0.0233"/>
          <body name="l_hip_pitch_link" pos="0.0241 0.019 0">
            <joint name="l_hip_pitch" axis="0 1 0"/>
            <inertial pos="0.00059 -0.01901 -0.08408" quat="0.999682 0.0246915 0.00447825 -0.002482"
                      mass="0.11543" diaginertia="0.000104996 9.63044e-05 2.47492e-05"/>
            <geom name="l_thigh" class="link" pos="0.00045 -0.01875 -0.05945" size="0.01545 0.02325 0.06195"/>
            <body name="l_knee_link" pos="0 0 -0.11015">
              <joint name="l_knee" axis="0 1 0"/>
              <inertial pos="0 -0.02151 -0.055" mass="0.04015" diaginertia="3.715e-05 2.751e-05 1.511e-05"/>
              <geom name="l_shin" class="link" pos="0 -0.02 -0.055" size="0.015 0.022 0.0575"/>
              <body name="l_ank_pitch_link" pos="0 0 -0.11">
                <joint name="l_ank_pitch" axis="0 -1 0"/>
                <inertial pos="-0.02022 -0.01872 0.01214" quat="0.490852 0.502657 0.507842 0.498494"
                          mass="0.17886" diaginertia="0.000125243 0.000108598 4.65693e-05"/>
                <geom name="l_ankle_servos" class="link" pos="-0.02295 -0.019 0.012" size="0.03715 0.017 0.0233"/>
                <body name="l_ank_roll_link" pos="-0.0241 -0.019 0">
                  <joint name="l_ank_roll" axis="1 0 0"/>
                  <inertial pos="0.02373 0.01037 -0.0276" quat="0.0078515 0.707601 0.0113965 0.706477"
                            mass="0.06934" diaginertia="0.000115818 7.87135e-05 4.03389e-05"/>
                  <geom name="l_sole" class="sole" pos="0.024 0.013 -0.0265" size="0.0635 0.028 0.004"/>
                  <geom name="l_sole_wide" class="sole" pos="0.024 0.0125 -0.0265" size="0.057 0.039 0.004"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="r_hip_yaw_link" pos="0 -0.035 0">
        <joint name="r_hip_yaw" axis="0 0 -1"/>
        <inertial pos="-0.00157 0 -0.00774" quat="0.499041 0.500957 0.500957 0.499041"
                  mass="0.01181" diaginertia="4.3e-06 4.12004e-06 1.50996e-06"/>
        <geom name="r_hip_yaw" class="link" pos="-0.0015 0 -0.0155" size="0.0225 0.0125 0.0155"/>
        <body name="r_hip_roll_link" pos="-0.024 0 -0.0285">
          <joint name="r_hip_roll" axis="-1 0 0"/>
          <inertial pos="0.00388 -0.00028 -0.01214" quat="0.507842 0.498494 0.490852 0.502657"
                    mass="0.17886" diaginertia="0.000125243 0.000108598 4.65693e-05"/>
          <geom name="r_hip_servos" class="link" pos="0.00115 0 -0.012" size="0.03715 0.017 0.0233"/>
          <body name="r_hip_pitch_link" pos="0.0241 -0.019 0">
            <joint name="r_hip_pitch" axis="0 -1 0"/>
            <inertial pos="0.00059 0.01901 -0.08408" quat="0.999682 -0.0246915 0.00447825 0.002482"
                      mass="0.11543" diaginertia="0.000104996 9.63044e-05 2.47492e-05"/>
            <geom name="r_thigh" class="link" pos="0.00045 0.01875 -0.05945" size="0.01545 0.02325 0.06195"/>
            <body name="r_knee_link" pos="0 0 -0.11015">
              <joint name="r_knee" axis="0 -1 0"/>
              <inertial pos="0 0.02151 -0.055" mass="0.04015" diaginertia="3.715e-05 2.751e-05 1.511e-05"/>
              <geom name="r_shin" class="link" pos="0 0.02 -0.055" size="0.015 0.022 0.0575"/>
              <body name="r_ank_pitch_link" pos="0 0 -0.11">
                <joint name="r_ank_pitch" axis="0 1 0"/>
                <inertial pos="-0.02022 0.01872 0.01214" quat="0.498494 0.507842 0.502657 0.490852"
                          mass="0.17886" diaginertia="0.000125243 0.000108598 4.65693e-05"/>
                <geom name="r_ankle_servos" class="link" pos="-0.02295 0.019 0.012" size="0.03715 0.017 0.0233"/>
                <body name="r_ank_roll_link" pos="-0.0241 0.019 0">
                  <joint name="r_ank_roll" axis="1 0 0"/>
                  <inertial pos="0.02373 -0.01037 -0.0276" quat="-0.0078515 0.707601 -0.0113965 0.706477"
                            mass="0.06934" diaginertia="0.000115818 7.87135e-05 4.03389e-05"/>
                  <geom name="r_sole" class="sole" pos="0.024 -0.013 -0.0265" size="0.0635 0.028 0.004"/>
                  <geom name="r_sole_wide" class="sole" pos="0.024 -0.0125 -0.0265" size="0.057 0.039 0.004"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- The thigh's top overlaps the hip yaw bracket at rest (they are two links apart). -->
    <exclude body1="l_hip_yaw_link" body2="l_hip_pitch_link"/>
    <exclude body1="r_hip_yaw_link" body2="r_hip_pitch_link"/>
  </contact>

  <!-- One position servo per joint, named like the joint, in Dynamixel id order (1..20). -->
  <actuator>
    <position name="r_sho_pitch" joint="r_sho_pitch"/>
    <position name="l_sho_pitch" joint="l_sho_pitch"/>
    <position name="r_sho_roll" joint="r_sho_roll"/>
    <position name="l_sho_roll" joint="l_sho_roll"/>
    <position name="r_el" joint="r_el"/>
    <position name="l_el" joint="l_el"/>
    <position name="r_hip_yaw" joint="r_hip_yaw"/>
    <position name="l_hip_yaw" joint="l_hip_yaw"/>
    <position name="r_hip_roll" joint="r_hip_roll"/>
    <position name="l_hip_roll" joint="l_hip_roll"/>
    <position name="r_hip_pitch" joint="r_hip_pitch"/>
    <position name="l_hip_pitch" joint="l_hip_pitch"/>
    <position name="r_knee" joint="r_knee"/>
    <position name="l_knee" joint="l_knee"/>
    <position name="r_ank_pitch" joint="r_ank_pitch"/>
    <position name="l_ank_pitch" joint="l_ank_pitch"/>
    <position name="r_ank_roll" joint="r_ank_roll"/>
    <position name="l_ank_roll" joint="l_ank_roll"/>
    <position name="head_pan" joint="head_pan"/>
    <position name="head_tilt" joint="head_tilt"/>
  </actuator>
</mujoco>
