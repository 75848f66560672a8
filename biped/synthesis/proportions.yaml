# Segment lengths in metres (see biped/synthesis/proportions.py for what each one measures),
# and how the hips and arms are jointed (hip_order, arm; the paper's skeleton when left out).
#
# human: an adult of about 1.75 m (anthropometric tables, rounded).
#
# op3: the ROBOTIS OP3, every number from the link positions of its URDF (as converted to
#   MJCF by the MuJoCo Menagerie, robotis_op3).  The skeleton's pelvis joint is the centre
#   between the hips, where the hip roll and pitch axes cross: 0.0285 m below the hip yaw
#   servos' origin, the origin of the OP3's body frame.
human:
  thigh: 0.430
  shin: 0.420
  ankle_height: 0.080
  hip_width: 0.180
  heel_back: 0.060
  ball_front: 0.150
  toe: 0.050
  abdomen: 0.200
  chest: 0.300
  neck: 0.100
  head: 0.200
  shoulder_width: 0.380
  upper_arm: 0.300
  forearm: 0.260
  hand: 0.080
op3:
  # The hip: yaw servo at the body, roll under it, pitch last (the URDF's chain); the yaw
  # axes are 0.035 m either side of the body centre, the roll and pitch axes cross 0.0285 m
  # below the yaw origin (on the yaw axis, 0.1 mm off).
  hip_order: yaw-roll-pitch
  hip_width: 0.070           # 2 x 0.035 between the hip yaw axes
  thigh: 0.11015             # hip pitch axis -> knee axis
  shin: 0.110                # knee axis -> ankle pitch axis
  ankle_height: 0.0305       # ankle pitch/roll axes (they cross) -> sole
  # The sole: a rigid plate 0.127 m long, centred under the ankle pitch axis (its centre
  # 0.1 mm behind it), its centre line 0.013 m outward of the ankle.  The OP3 has no toe
  # joint: the skeleton's "toe" is the last 5 mm of the plate, and the OP3's config
  # leaves toe.x undriven.
  heel_back: 0.0635          # ankle axis -> back edge of the plate
  ball_front: 0.0585         # ankle axis -> the skeleton's toe joint
  toe: 0.005                 # -> front edge of the plate (0.0635 in front of the ankle)
  sole_lateral: 0.013        # sole centre line outward of the ankle
  # The trunk is rigid; the skeleton splits it at the body frame's origin.
  abdomen: 0.0285            # hip centre -> body origin (the hip yaw servos' origin)
  chest: 0.111               # body origin -> the shoulder pitch axes
  neck: 0.054                # shoulder pitch axes -> head tilt axis (pan axis 0.1365 above
                             # the body origin, tilt axis 0.0285 above the pan)
  head: 0.067                # head tilt axis -> top of the head
  # The arm: shoulder pitch (about the lateral axis), then roll (about the forward axis),
  # then an elbow parallel to the roll (arm: pitch-roll).  The pitch axes are 0.06 m either
  # side of the centre, 0.111 m above the body origin; the roll axis is 0.0285 m further out
  # and 0.010 m below the pitch axis.  The skeleton's shoulder is one point: on the pitch
  # axis (a line across the body, so any point of it serves), straight above where the arm
  # hangs, so a hanging arm and its pitch swing are exact; only a rolled arm is off by the
  # roll axis' 0.010 m drop.
  arm: pitch-roll
  shoulder_width: 0.177      # 2 x (0.06 + 0.0285): where the arms hang
  upper_arm: 0.1004          # shoulder roll axis -> elbow axis 0.0904, + the 0.010 drop
  forearm: 0.145             # elbow axis -> wrist
  hand: 0.002                # wrist -> end of the forearm link
