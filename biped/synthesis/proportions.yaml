# Segment lengths in metres (see biped/synthesis/proportions.py for what each one measures).
# human: an adult of about 1.75 m (anthropometric tables, rounded).
# op3: the ROBOTIS OP3.  Leg and foot from its link lengths (REFERENCE.md section 3):
#   hip to knee 0.110, knee to ankle 0.110, ankle axes to sole 0.0305, hips 0.070 apart,
#   sole 0.040 behind to 0.088 in front of the ankle.  The OP3 has no toe joint: its "toe"
#   here is the last 10 mm of the sole, so a toe rotation barely moves anything.
#   Trunk, head and arm lengths are approximate (scaled from photographs and the robot's
#   0.51 m height), not taken from its URDF.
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
  thigh: 0.110
  shin: 0.110
  ankle_height: 0.0305
  hip_width: 0.070
  heel_back: 0.040
  ball_front: 0.078
  toe: 0.010
  abdomen: 0.060
  chest: 0.100
  neck: 0.030
  head: 0.070
  shoulder_width: 0.150
  upper_arm: 0.075
  forearm: 0.090
  hand: 0.030
