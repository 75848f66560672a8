# Bored: dawdling -- slow, short steps with little knee lift, a lazy hip sway (more
# obliquity, less rotation), slouched, head tilted and turned aside, hands hanging still.
description: dawdling, swaying, slouched, head tilted aside, arms still
base: normal
cycle_s: 1.30
double_support: 0.25   # longer: a slow, dawdling walk
support:
  thigh.x: [17.5, 15.6, 4.8, -10.4]
  shin.x: [5.4, 16.3, 6.5, 12.6]
  heel.x: [1.6, ~, ~, 7.7]
airborne:
  thigh.x: [~, -14.7, 18.7, 27.5]
  shin.x: [14.1, 53.2, 65.5, 28.8]
  heel.x: [5.7, -0.4, 5.3, 6.7]
pelvis:
  y: [0.0, 3.5, 4.0, 1.0]
  z: [2.0, 1.5, 0.0, -0.5]
hands:
  right: [[0.039, 0.0, -0.997], [0.057, 0.0, -0.996], [0.074, 0.0, -0.995], [0.091, 0.0, -0.993]]
  left: [[0.109, 0.0, -0.992], [0.091, 0.0, -0.993], [0.074, 0.0, -0.995], [0.057, 0.0, -0.996]]
posture:
  chest.x: 8
  neck.y: 8
  head.y: 6
  head.z: 15
