# The paper's push without the reflex: the 4-oscillator trot network.
push:
  enabled: true
  magnitude: 220.0
  start: 2.5
  duration: 0.2
reflex:
  enabled: false
simulation:
  sim_time: 8.0
