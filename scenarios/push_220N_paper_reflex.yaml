# The paper's push with the paper's controller as its text reads: the
# filtered-acceleration trigger with its threshold measured on the trot,
# LIPM capture steps across the stance diagonal taken by the swing legs,
# loaded legs holding their offset, release at zero crossings, a lead-screw
# LM drive, Eqs. 9-13 (reflex.paper; docs/PAPER.md). strategy:
# paper_literal is the literal rule.
push:
  enabled: true
  magnitude: 220.0
  start: 2.5
  duration: 0.2
reflex:
  enabled: true
  strategy: paper
simulation:
  sim_time: 8.0
