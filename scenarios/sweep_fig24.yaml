# The paper's Fig. 24 sweep: 11 push magnitudes, 50..340 N, 0.2 s at t = 2.5 s,
# with and without the reflex (runner-drake sweep --scenario scenarios/sweep_fig24.yaml).
sweep:
  forces: [50.0, 79.0, 108.0, 137.0, 166.0, 195.0, 224.0, 253.0, 282.0, 311.0, 340.0]
  directions_deg: [0.0]
  phases: [0.0]
  durations: [0.2]
  reflex: [true, false]
  after: 2.5
push:
  start: 2.5
