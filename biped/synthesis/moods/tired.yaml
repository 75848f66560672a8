# Tired (the paper's example): slower, shorter steps, less knee lift in swing, weak
# push-off (REFERENCE.md: slow walkers), trunk and head bent forward, arms hanging with
# little swing.
description: slow, short, shuffling steps, bent forward, arms hanging
base: normal
cycle_s: 1.40
support:
  thigh.x: [18.7, 13.5, 6.4, -8.8]
  shin.x: [4.8, 14.3, 8.3, 12.4]
  heel.x: [1.9, ~, ~, 9.6]
airborne:
  thigh.x: [~, -9.7, 18.8, 25.4]
  shin.x: [22.9, 49.9, 62.1, 26.6]
  heel.x: [8.5, -0.2, 6.0, 7.0]
pelvis:
  y: [0.0, 1.5, 1.7, 0.4]
  z: [3.0, 2.3, 0.0, -0.8]
hands:
  right: [[-0.029, 0.0, -0.996], [0.005, 0.0, -0.996], [0.092, 0.0, -0.992], [0.178, 0.0, -0.98]]
  left: [[0.195, 0.0, -0.977], [0.161, 0.0, -0.983], [0.092, 0.0, -0.992], [0.005, 0.0, -0.996]]
posture:
  abdomen.x: 10
  chest.x: 6
  neck.x: 8
  head.x: 10
for_proportions:
  op3:   # the same mood for the robot's proportions (longer foot, shorter leg)
    support:
      thigh.x: [24.6, 12.4, 4.6, -19.8]
      shin.x: [1.4, 12.2, 5.4, 19.7]
      heel.x: [4.2, ~, ~, 9.7]
    airborne:
      thigh.x: [~, -17.9, 23.3, 34.0]
      shin.x: [28.5, 52.4, 93.0, 43.5]
      heel.x: [4.0, -1.4, 7.7, 8.7]
