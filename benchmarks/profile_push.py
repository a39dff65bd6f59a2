"""The default push experiment, for a profiler (a benchmark, not a test):

    py-spy record --native -r 200 -f raw -o push.txt -- python benchmarks/profile_push.py
    python benchmarks/profile_push.py --summarise push.txt

The second form prints the share of samples under the plant's step, the
compiled blocks, the integrator and each Python block of the controller.
"""

import re
import sys
from collections import Counter

GROUPS = {
    "plant step (SAP)": "SapDriver",
    "compiled blocks (SymbolicVectorSystem)": "SymbolicVectorSystem",
    "RK2 integrator": "IntegratorBase",
    "logging": "VectorLogSink",
}


def summarise(path: str) -> None:
    total, inclusive = 0, Counter()
    for line in open(path):
        stack, n = line.rsplit(" ", 1)
        n = int(n)
        total += n
        for name, key in GROUPS.items():
            if key in stack:
                inclusive[name] += n
        seen = set()
        for frame in stack.split(";"):
            m = re.match(r"(\w+\.\w+) \((runner_drake/[^:]+)", frame)
            if m and m.group(1) not in seen:
                seen.add(m.group(1))
                inclusive[m.group(1)] += n
    for name, n in inclusive.most_common(16):
        print(f"{100 * n / total:5.1f}%  {name}")


def main(argv) -> int:
    if len(argv) == 2 and argv[0] == "--summarise":
        summarise(argv[1])
        return 0
    from runner_drake.config import Scenario, with_overrides
    from runner_drake.simulate import simulate
    scenario = with_overrides(Scenario(), **{"push.enabled": True, "simulation.sim_time": 8.0})
    for _ in range(3):
        simulate(scenario)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
