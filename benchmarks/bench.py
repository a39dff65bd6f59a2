"""Real-time factors on this machine: python benchmarks/bench.py [--json PATH].

Same as ``runner-drake bench``: medians of 3 runs of the default trot and push
experiments, and of the plant alone replaying the push run's joint targets.
"""

import sys

from runner_drake.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
