"""Real-time factors on this machine: python benchmarks/bench.py [--json PATH].

Same as ``runner-drake bench``: medians of 5 rounds of paired runs of the
default trot and push experiments, the plant alone replaying the push run's
joint targets and the idle controller, with each figure's spread.
"""

import sys

from runner_drake.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
