# biped servo configuration: an 18-servo AX-12A humanoid (ROBOTIS Bioloid Premium, type A),
# Protocol 1.0 at 1 Mbaud.  Use it with `biped play --config config/examples/bioloid-ax12.yaml`
# or BIPED_CONFIG=config/examples/bioloid-ax12.yaml; check it with
# `biped check-config config/examples/bioloid-ax12.yaml`.
#
# Every key is explained in config/servos.yaml (the OP3).  What differs here:
#  - Protocol 1.0 and the AX-12A: 1024 steps over 300 deg, position 512 is the joint's zero,
#    so a servo reaches -150..+149.7 deg (min/max must lie inside) and one step is 0.29 deg;
#    position = 512 + round(angle * 1024 / 300).
#  - No head servos: head.x and head.z are not driven.
#  - The ids and joint names follow the Bioloid Premium type A numbering, which the OP3 took
#    over for its first 18 ids.
#
# The signs assume joint axes laid out like the OP3's (see the table in config/servos.yaml),
# and the joints chained as on the OP3: hips yaw-roll-pitch, ankles pitch-roll, shoulders
# pitch-roll with the elbow parallel to the roll.  The arms' zero is taken as hanging (the
# OP3's is stretched out sideways: if your kit's is too, give sho_roll the OP3's offsets,
# -90 / +90).  The Bioloid's frames differ from kit to kit: check each joint's direction at
# low speed before a walk, then fix `sign` and `offset` here (`biped calibrate` rewrites
# `offset`).

name: Bioloid Premium (AX-12A)

bus:
  port: /dev/ttyUSB0          # USB2Dynamixel / U2D2
  baudrate: 1000000           # bit/s; the AX-12A's fastest rate (BAUD_RATE register 1)
  protocol: 1.0

# The Bioloid is about 0.40 m tall; lengths in metres, measured joint to joint.
proportions:
  name: bioloid
  hip_order: yaw-roll-pitch   # the hip yaw servo at the pelvis, then roll, then pitch
  arm: pitch-roll             # shoulder pitch, then roll; the elbow parallel to the roll
  thigh: 0.075
  shin: 0.075
  ankle_height: 0.033
  hip_width: 0.064
  heel_back: 0.040
  ball_front: 0.060
  toe: 0.010
  abdomen: 0.040
  chest: 0.060
  neck: 0.020
  head: 0.050
  shoulder_width: 0.100
  upper_arm: 0.068
  forearm: 0.070
  hand: 0.020

# Skeleton dof -> degrees: a slight crouch with the soles flat; the arms hang at the sides,
# rolled 10 deg out, the elbows bent 16 deg toward the body (as on the OP3).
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

not_driven: [
  pelvis.x, pelvis.y, pelvis.z,
  abdomen.x, abdomen.y, abdomen.z,
  chest.x, chest.y, chest.z,
  neck.x, neck.y, neck.z,
  head.x, head.y, head.z,
  right_clavicle.x, right_clavicle.y, right_clavicle.z,
  left_clavicle.x, left_clavicle.y, left_clavicle.z,
  right_upper_arm.z, left_upper_arm.z,
  right_hand.x, right_hand.y, right_hand.z,
  left_hand.x, left_hand.y, left_hand.z,
  right_heel.z, left_heel.z,
  right_toe.x, right_toe.y, right_toe.z,
  left_toe.x, left_toe.y, left_toe.z,
]

# Limits (deg from the servo's zero): kept inside the AX-12A's -150..149.7 and, as on the
# OP3, short of where the legs meet each other or the frame; the elbows bend 0..100 toward
# the body, as the OP3's.  speed_limit in deg/s: the AX-12A turns about 354 deg/s (59 rpm)
# without load at 12 V; 300 keeps some reserve.
servos:
  - {joint: r_sho_pitch, id: 1,  model: AX-12A, dof: right_upper_arm.x, sign:  1, offset: 0.0, min:  -60.0, max: 140.0, speed_limit: 300.0}
  - {joint: l_sho_pitch, id: 2,  model: AX-12A, dof: left_upper_arm.x,  sign: -1, offset: 0.0, min: -140.0, max:  60.0, speed_limit: 300.0}
  - {joint: r_sho_roll,  id: 3,  model: AX-12A, dof: right_upper_arm.y, sign:  1, offset: 0.0, min:   -5.0, max: 100.0, speed_limit: 300.0}
  - {joint: l_sho_roll,  id: 4,  model: AX-12A, dof: left_upper_arm.y,  sign: -1, offset: 0.0, min: -100.0, max:   5.0, speed_limit: 300.0}
  - {joint: r_el,        id: 5,  model: AX-12A, dof: right_forearm.x,   sign:  1, offset: 0.0, min:    0.0, max: 100.0, speed_limit: 300.0}
  - {joint: l_el,        id: 6,  model: AX-12A, dof: left_forearm.x,    sign: -1, offset: 0.0, min: -100.0, max:   0.0, speed_limit: 300.0}
  - {joint: r_hip_yaw,   id: 7,  model: AX-12A, dof: right_thigh.z,     sign: -1, offset: 0.0, min:  -30.0, max:  30.0, speed_limit: 300.0}
  - {joint: l_hip_yaw,   id: 8,  model: AX-12A, dof: left_thigh.z,      sign:  1, offset: 0.0, min:  -30.0, max:  30.0, speed_limit: 300.0}
  - {joint: r_hip_roll,  id: 9,  model: AX-12A, dof: right_thigh.y,     sign:  1, offset: 0.0, min:  -10.0, max:  30.0, speed_limit: 300.0}
  - {joint: l_hip_roll,  id: 10, model: AX-12A, dof: left_thigh.y,      sign: -1, offset: 0.0, min:  -30.0, max:  10.0, speed_limit: 300.0}
  - {joint: r_hip_pitch, id: 11, model: AX-12A, dof: right_thigh.x,     sign:  1, offset: 0.0, min:  -30.0, max:  90.0, speed_limit: 300.0}
  - {joint: l_hip_pitch, id: 12, model: AX-12A, dof: left_thigh.x,      sign: -1, offset: 0.0, min:  -90.0, max:  30.0, speed_limit: 300.0}
  - {joint: r_knee,      id: 13, model: AX-12A, dof: right_shin.x,      sign: -1, offset: 0.0, min: -120.0, max:   0.0, speed_limit: 300.0}
  - {joint: l_knee,      id: 14, model: AX-12A, dof: left_shin.x,       sign:  1, offset: 0.0, min:    0.0, max: 120.0, speed_limit: 300.0}
  - {joint: r_ank_pitch, id: 15, model: AX-12A, dof: right_heel.x,      sign: -1, offset: 0.0, min:  -35.0, max:  45.0, speed_limit: 300.0}
  - {joint: l_ank_pitch, id: 16, model: AX-12A, dof: left_heel.x,       sign:  1, offset: 0.0, min:  -45.0, max:  35.0, speed_limit: 300.0}
  - {joint: r_ank_roll,  id: 17, model: AX-12A, dof: right_heel.y,      sign:  1, offset: 0.0, min:  -20.0, max:  25.0, speed_limit: 300.0}
  - {joint: l_ank_roll,  id: 18, model: AX-12A, dof: left_heel.y,       sign: -1, offset: 0.0, min:  -25.0, max:  20.0, speed_limit: 300.0}
