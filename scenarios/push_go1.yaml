# The paper's push scaled to a Unitree Go1 (pip install -e ".[robots]"):
# 1.02 g, as 220 N is on the 22 kg Runner (131 N on 13.1 kg), at the CoG
# from t = 2.5 s for 0.2 s, to the robot's right, with the default reflex.
# The Go1's gait and reflex settings are its defaults (robot.model).
robot:
  model: go1
push:
  enabled: true
  magnitude: 131.0
  start: 2.5
  duration: 0.2
  direction_deg: 0.0
simulation:
  sim_time: 8.0
