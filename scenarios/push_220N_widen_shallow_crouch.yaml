# The paper's push with the 'widen' strategy, a shallower, slower crouch and
# feet spread to 80 % of their reach: the nested reflex sections (fast,
# widen, brace, crouch, amplitudes) each hold one part of the reflex, and
# plant_config / simulator_config are Drake's own MultibodyPlantConfig and
# SimulatorConfig (runner_drake/config.py lists every field).
push:
  enabled: true
  magnitude: 220.0
  start: 2.5
  duration: 0.2
reflex:
  enabled: true
  strategy: widen
  widen:
    fraction: 0.8
  crouch:
    depth: 0.05
    speed: 1.0
plant_config:
  time_step: 0.002
  discrete_contact_approximation: sap
simulation:
  sim_time: 8.0
