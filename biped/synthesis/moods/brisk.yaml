# Brisk: fast, long strides, strong push-off, high knee in swing, upright, elbows bent
# and a big arm swing.
description: fast and purposeful, long strides, elbows bent, big arm swing
base: normal
cycle_s: 0.95
double_support: 0.16   # shorter: a fast walk spends less of its cycle on both feet
support:
  thigh.x: [26.9, 19.9, 6.0, -11.0]
  shin.x: [6.5, 20.0, 11.0, 12.0]
  heel.x: [1.5, ~, ~, 9.0]
airborne:
  thigh.x: [~, -18.1, 24.0, 30.0]
  shin.x: [18.0, 50.0, 68.0, 30.0]
  heel.x: [8.0, -20.0, 5.0, 7.0]
pelvis:
  y: [0.0, 2.5, 2.8, 0.6]
  z: [6.0, 4.5, 0.0, -1.5]
hands:
  right: [[-0.044, 0.0, -0.865], [0.1, 0.0, -0.838], [0.57, 0.0, -0.513], [0.694, 0.0, -0.14]]
  left: [[0.699, 0.0, -0.116], [0.684, 0.0, -0.279], [0.57, 0.0, -0.513], [0.047, 0.0, -0.856]]
posture:
  abdomen.x: 2
  head.x: -3
