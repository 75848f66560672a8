# Sad: slow, short, heavy steps, head hung low, chest caved in, shoulders forward, arms
# hanging without swing.
description: slow and heavy, head hung low, chest caved in, arms limp
base: normal
cycle_s: 1.50
double_support: 0.32   # longest: slow, heavy steps
support:
  thigh.x: [12.8, 10.2, 5.0, -8.4]
  shin.x: [1.6, 11.3, 7.1, 14.5]
  heel.x: [2.5, ~, ~, 7.3]
airborne:
  thigh.x: [~, -12.4, 20.1, 25.1]
  shin.x: [16.1, 49.1, 59.5, 25.2]
  heel.x: [2.7, 0.1, 5.3, 6.3]
pelvis:
  y: [0.0, 1.5, 1.7, 0.4]
  z: [2.5, 1.8, 0.0, -0.6]
hands:
  right: [[-0.006, 0.0, -0.999], [0.011, 0.0, -0.999], [0.046, 0.0, -0.998], [0.081, 0.0, -0.996]]
  left: [[0.098, 0.0, -0.994], [0.081, 0.0, -0.996], [0.046, 0.0, -0.998], [0.011, 0.0, -0.999]]
posture:
  chest.x: 14
  neck.x: 22
  head.x: 18
  right_clavicle.z: 8
  left_clavicle.z: 8
