# The paper's push (Section V-C): 220 N at the CoG from t = 2.5 s for
# 0.2 s, to the robot's right, with the reflex (default strategy).
push:
  enabled: true
  magnitude: 220.0
  start: 2.5
  duration: 0.2
  direction_deg: 0.0
reflex:
  enabled: true
simulation:
  sim_time: 8.0
