# The paper's normal trot (Section V-C): 1.67 Hz, duty ratio 0.5, no push.
# Fields left out keep their defaults (runner_drake/config.py).
simulation:
  sim_time: 10.0
