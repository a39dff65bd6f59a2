# The paper's push (Section V-C) with the default reflex, on the MuJoCo
# engine (pip install -e ".[mujoco]"): the same controller and sensors,
# point-contact feet; MuJoCo's contact options as the defaults give them.
push:
  enabled: true
  magnitude: 220.0
  start: 2.5
  duration: 0.2
  direction_deg: 0.0
simulation:
  sim_time: 8.0
  engine: mujoco
mujoco:
  cone: elliptic
  impratio: 10.0
  contact_timeconst: 0.02
  substeps: 2
