# The paper's push with the paper's controller as written: acceleration
# trigger, LIPM capture steps on all four LM oscillators, Eqs. 9-13.
push:
  enabled: true
  magnitude: 220.0
  start: 2.5
  duration: 0.2
reflex:
  enabled: true
  strategy: paper
  trigger: paper
simulation:
  sim_time: 8.0
