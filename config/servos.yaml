# biped servo configuration: ROBOTIS OP3 (20 x Dynamixel XM430-W350, Protocol 2.0).
#
# Check a config with `biped check-config [FILE]`; another file is used with
# `--config FILE` or $BIPED_CONFIG.  Every unit is said where the key is.
#
# How a skeleton angle becomes a servo position (per servo):
#   joint angle [deg]  = sign * (skeleton dof angle [deg]) + offset [deg]
#   position [steps]   = zero position + round(joint angle * steps / range)
#                        (XM430: 2048 + angle * 4096 / 360; AX-12A: 512 + angle * 1024 / 300)
# The joint angle is then kept within min..max here and the model's range (and, for the
# paper's walk of skeleton angles, the skeleton's own range of the dof, mapped through sign
# and offset; the robot gait commands the robot's own angles), and its change per frame
# within speed_limit; every clamp is counted per joint and reported.

name: ROBOTIS OP3            # text, shown by check-config and play

bus:
  port: /dev/ttyUSB0          # serial device of the U2D2 (or a pseudo-terminal from `biped virtual-bus`)
  baudrate: 2000000           # bit/s; one the SDK can open (57600, 115200, 1000000, 2000000, 3000000, 4000000 ...)
  protocol: 2.0               # Dynamixel protocol: 1.0 (AX, MX on 1.0) or 2.0 (X series, MX on 2.0, XL-320)

# Lengths of the legs and arms for the skeleton's kinematics, and how the hips and arms
# are jointed: a name from biped/synthesis/proportions.yaml ("op3": the ROBOTIS URDF's
# numbers; "human") or a mapping of the lengths in metres (thigh, shin, ankle_height,
# hip_width, heel_back, ball_front, toe, abdomen, chest, neck, head, shoulder_width,
# upper_arm, forearm, hand; optional: sole_lateral, hip_order, arm), or base: <name> and
# the lengths that differ.  A mood is fitted to these proportions when a walk is built.
proportions: op3

# The robot's mass and kinematic model: links, joints and their axes, masses, centres of mass
# and inertias, the soles, the servos' stiffness (MJCF, the format MuJoCo reads).  The
# balanced walk (--gait robot, the default) is planned on it and the simulation (--sim) runs
# it.  A name of a packaged model ("op3": biped/robots/op3.xml, from the ROBOTIS OP3 URDF) or
# a file, relative to this config.  Without it only the paper's walk (--gait paper) can play.
body: op3

# The pose the robot rests in (soft start, end of a walk): skeleton dof -> degrees, clinical
# signs (flexion, abduction, internal rotation, dorsiflexion, inversion positive; see
# biped/synthesis/skeleton.py).  Dofs not listed are 0, which is the skeleton standing
# straight with the arms hanging (on the OP3 every servo at 2048 is the arms stretched out
# sideways: see the shoulders below).  A slight crouch with the soles flat (ankle
# dorsiflexion = knee flexion - hip flexion); the arms hang at the sides, rolled 10 deg out
# with the elbows bent 16 deg toward the body, the shape of a walk's arm (a hand hanging
# 0.99 arm lengths below the shoulder).  For comparison, ROBOTIS's own initial pose
# (op3_base_module ini_pose.yaml) is a squat (hip 70, knee 140, ankle 70 deg) with the arms
# rolled 45 out of the T pose and the elbows bent 45 back toward the body.
rest_pose:
  right_thigh.x: 15.0
  left_thigh.x: 15.0
  right_shin.x: 30.0
  left_shin.x: 30.0
  right_heel.x: 15.0
  left_heel.x: 15.0
  right_upper_arm.y: 10.0
  left_upper_arm.y: 10.0
  right_forearm.x: 16.0
  left_forearm.x: 16.0

# Skeleton dofs the OP3 has no servo for.  Every one of the skeleton's 55 dofs is either
# followed by a servo below or listed here; nothing is dropped silently.
#  - pelvis: the orientation of the whole robot, not a joint; the hips' yaw and roll take the
#    thighs' part of the pelvis' rotation (thigh.z, thigh.y are relative to the pelvis).
#  - the trunk (abdomen, chest), the neck and the clavicles: rigid on the OP3.
#  - head.y (sideways tilt), upper_arm.z (arm twist), the hands, heel.z (foot twist) and the
#    toes: no such joint.
not_driven: [
  pelvis.x, pelvis.y, pelvis.z,
  abdomen.x, abdomen.y, abdomen.z,
  chest.x, chest.y, chest.z,
  neck.x, neck.y, neck.z,
  head.y,
  right_clavicle.x, right_clavicle.y, right_clavicle.z,
  left_clavicle.x, left_clavicle.y, left_clavicle.z,
  right_upper_arm.z, left_upper_arm.z,
  right_hand.x, right_hand.y, right_hand.z,
  left_hand.x, left_hand.y, left_hand.z,
  right_heel.z, left_heel.z,
  right_toe.x, right_toe.y, right_toe.z,
  left_toe.x, left_toe.y, left_toe.z,
]

# One entry per servo, in the order of sync writes, telemetry and CSV columns.
#   joint        name of the joint (lower-case, unique)
#   id           Dynamixel id (0..252 on Protocol 2.0, 0..253 on 1.0), unique
#   model        XM430-W350, XM430-W210, XL430-W250, XM540-W270, MX-28, MX-64, AX-12A,
#                AX-18A, XL-320 (MX-28 / MX-64 take the bus' protocol)
#   dof          the skeleton dof it follows (<object>.<axis>), or null to hold `offset`
#   sign         1 or -1: -1 when a positive skeleton angle turns the servo negative
#   offset       deg, optional (default 0): the servo's angle when the dof is 0;
#                `biped calibrate` rewrites this key, reading the robot in the calibration
#                pose (standing straight, arms hanging), not the home (T) pose below
#   min, max     deg, the servo's angle limits (from its zero position, after sign/offset);
#                must lie within the model's range (XM430: -180..179.9) and contain offset
#   speed_limit  deg/s, > 0: largest change of the commanded angle per second.  The
#                XM430-W350 turns at most 276 deg/s at 12 V without load (e-Manual; its
#                torque falls linearly from 4.1 N*m stalled to 0 there); 240 is the
#                speed it still reaches carrying 0.55 N*m, and a command never moves
#                faster than that (the robot gait's own test of what a servo can follow
#                is its drive's duty: docs/gait.md)
#
# Signs: the OP3's joint axes (x forward, y left, z up; positive by the right-hand rule)
# compared with the skeleton's clinical signs (the same for both sides).  Every servo at
# 2048 (joint angle 0) is the OP3's home pose: standing straight, arms stretched out
# sideways (a T pose).  The OP3's arm is a "pitch-roll" arm (biped/synthesis/proportions.yaml):
# upper_arm.x is the shoulder pitch, upper_arm.y the roll out of hanging, forearm.x the elbow.
#   sho_pitch: r -y, l +y. The pitch swings the arm forward about -y: r +1, l -1.
#   sho_roll:  -x both. Hanging is r -90 / l +90 (0 is the T pose), so offset -90 / +90;
#              rolling out of hanging raises the right arm toward -y (about -x) and the
#              left toward +y (about +x): r +1, l -1.
#   el:        +x both, parallel to the roll.  With the arm hanging it bends the forearm
#              toward the body, in the arm's frontal plane (not forward as a human elbow):
#              the right forearm to +y (about +x), the left to -y: r +1, l -1.  The
#              skeleton's elbow flexion on this arm is that bend; the arm solver rolls the
#              upper arm out as far as the bend brings the hand in, so the hand stays under
#              the shoulder, off the torso and the thighs.
#   hip_yaw:   -z both. Internal rotation turns the right toes to the left (about +z) and the
#              left toes to the right (about -z): r -1, l +1.
#   hip_roll:  -x both. Abduction moves the right foot to -y (about -x), the left to +y:
#              r +1, l -1.
#   hip_pitch: r -y, l +y. Flexion swings the foot forward, about -y: r +1, l -1.
#   knee:      r -y, l +y. Flexion swings the shank back, about +y: r -1, l +1.
#   ank_pitch: r +y, l -y. Dorsiflexion lifts the toes, about -y: r -1, l +1.
#   ank_roll:  +x both. Inversion turns the right sole to +y (about +x), the left to -y:
#              r +1, l -1.
#   head_pan:  +z, follows head.z (positive turns the face to the left, about +z): +1.
#   head_tilt: -y, follows head.x (flexion, the face down, about +y): -1.  head.x rather
#              than neck.x because the OP3's tilt axis sits under the head, where the
#              skeleton's head joint is; the OP3's neck is rigid.
#
# Limits (deg, in servo angles).  The real OP3's motion range (ROBOTIS Japan's OP3 joint
# table, robotis-japan-support robotis-op3/joints_op3.md "Motion Range", in joint terms:
# shoulder pitch +-179, shoulder roll -100..+120, elbow +-135, hip yaw 90 out / 45 in, hip
# roll 90 out / 45 in, hip pitch 135 forward / 28 back, knee 148, ankle pitch 110 toes-up /
# 28 toes-down, ankle roll 80 / 90, head pan +-135, tilt -90..+135; the distributed URDF
# has no limits, +-0.9 pi everywhere).  Within it, tighter where the OP3 would meet itself
# (distances measured on the collision meshes of the ROBOTIS URDF, as converted by the
# MuJoCo Menagerie):
#   hip_yaw   +-30: the feet touch each other beyond about 40 of toe-in.
#   hip_roll  30 out, 10 in: adducting further crosses the other leg (hips 70 mm apart).
#   hip_pitch 90 forward, 28 back (the real range's back end).
#   knee      0..130 of flexion, no hyperextension.
#   ank_pitch 70 toes-up: ROBOTIS's own initial pose (op3_base_module ini_pose.yaml, a squat
#             with hip 70, knee 140, ankle 70) bends it that far; 28 toes-down, the real
#             range's end.
#   ank_roll  25 inversion, 20 eversion: the sole's edge nears the other foot.
#   sho_pitch 150 forward, 60 back.
#   sho_roll  3 in of hanging (r -93 / l 93: a hanging forearm is 4 mm from the thigh at 4,
#             touches it at 6), 120 out of hanging (r 30 / l -30: 30 above the T pose).
#   el        0..100 toward the body: a hanging arm bent 10 with no roll out touches the
#             thigh, so the elbow only bends with the roll that keeps the hand under the
#             shoulder; 100 is the forearm folded back to 80 from the upper arm.
#   head_pan  +-60, head_tilt 35 down, 25 up: the cables and the head's rim.
servos:
  - {joint: r_sho_pitch, id: 1,  model: XM430-W350, dof: right_upper_arm.x, sign:  1, offset: 0.0, min:  -60.0, max: 150.0, speed_limit: 240.0}
  - {joint: l_sho_pitch, id: 2,  model: XM430-W350, dof: left_upper_arm.x,  sign: -1, offset: 0.0, min: -150.0, max:  60.0, speed_limit: 240.0}
  - {joint: r_sho_roll,  id: 3,  model: XM430-W350, dof: right_upper_arm.y, sign:  1, offset: -90.0, min:  -93.0, max:  30.0, speed_limit: 240.0}
  - {joint: l_sho_roll,  id: 4,  model: XM430-W350, dof: left_upper_arm.y,  sign: -1, offset:  90.0, min:  -30.0, max:  93.0, speed_limit: 240.0}
  - {joint: r_el,        id: 5,  model: XM430-W350, dof: right_forearm.x,   sign:  1, offset: 0.0, min:    0.0, max: 100.0, speed_limit: 240.0}
  - {joint: l_el,        id: 6,  model: XM430-W350, dof: left_forearm.x,    sign: -1, offset: 0.0, min: -100.0, max:   0.0, speed_limit: 240.0}
  - {joint: r_hip_yaw,   id: 7,  model: XM430-W350, dof: right_thigh.z,     sign: -1, offset: 0.0, min:  -30.0, max:  30.0, speed_limit: 240.0}
  - {joint: l_hip_yaw,   id: 8,  model: XM430-W350, dof: left_thigh.z,      sign:  1, offset: 0.0, min:  -30.0, max:  30.0, speed_limit: 240.0}
  - {joint: r_hip_roll,  id: 9,  model: XM430-W350, dof: right_thigh.y,     sign:  1, offset: 0.0, min:  -10.0, max:  30.0, speed_limit: 240.0}
  - {joint: l_hip_roll,  id: 10, model: XM430-W350, dof: left_thigh.y,      sign: -1, offset: 0.0, min:  -30.0, max:  10.0, speed_limit: 240.0}
  - {joint: r_hip_pitch, id: 11, model: XM430-W350, dof: right_thigh.x,     sign:  1, offset: 0.0, min:  -28.0, max:  90.0, speed_limit: 240.0}
  - {joint: l_hip_pitch, id: 12, model: XM430-W350, dof: left_thigh.x,      sign: -1, offset: 0.0, min:  -90.0, max:  28.0, speed_limit: 240.0}
  - {joint: r_knee,      id: 13, model: XM430-W350, dof: right_shin.x,      sign: -1, offset: 0.0, min: -130.0, max:   0.0, speed_limit: 240.0}
  - {joint: l_knee,      id: 14, model: XM430-W350, dof: left_shin.x,       sign:  1, offset: 0.0, min:    0.0, max: 130.0, speed_limit: 240.0}
  - {joint: r_ank_pitch, id: 15, model: XM430-W350, dof: right_heel.x,      sign: -1, offset: 0.0, min:  -70.0, max:  28.0, speed_limit: 240.0}
  - {joint: l_ank_pitch, id: 16, model: XM430-W350, dof: left_heel.x,       sign:  1, offset: 0.0, min:  -28.0, max:  70.0, speed_limit: 240.0}
  - {joint: r_ank_roll,  id: 17, model: XM430-W350, dof: right_heel.y,      sign:  1, offset: 0.0, min:  -20.0, max:  25.0, speed_limit: 240.0}
  - {joint: l_ank_roll,  id: 18, model: XM430-W350, dof: left_heel.y,       sign: -1, offset: 0.0, min:  -25.0, max:  20.0, speed_limit: 240.0}
  - {joint: head_pan,    id: 19, model: XM430-W350, dof: head.z,            sign:  1, offset: 0.0, min:  -60.0, max:  60.0, speed_limit: 180.0}
  - {joint: head_tilt,   id: 20, model: XM430-W350, dof: head.x,            sign: -1, offset: 0.0, min:  -35.0, max:  25.0, speed_limit: 180.0}

# The IMU on the servo bus: the OpenCR board answers as id 200 (Protocol 2.0, model 0x7400).
# Its gyro and accelerometer are read every frame with the positions (telemetry columns
# imu.gyro_x.rad_s ... imu.acc_z.m_s2, ROBOTIS's conversion and axes: x forward, y left,
# z up).  It also switches the servos' power: scan, play and calibrate write 1 to its
# address 24 (dynamixel power) first, as ROBOTIS's own tools do.  Leave it out on a robot
# without one.
imu: {id: 200, model: OpenCR}
