# Tired (the paper's example): slower, shorter steps, less knee lift in swing, weak
# push-off (as slow walkers show in the normative gait data of Schwartz et al. 2008: a
# smaller knee swing peak and hip range, a weaker push-off), trunk and head bent forward,
# arms hanging with little swing.
description: slow, short, shuffling steps, bent forward, arms hanging
base: normal
cycle_s: 1.40
double_support: 0.29   # longer: slow steps, the weight moved over with care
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
