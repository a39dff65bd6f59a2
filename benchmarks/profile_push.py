"""The default push experiment, for a profiler (a benchmark, not a test):

    py-spy record --native -r 200 -f raw -o push.txt -- python benchmarks/profile_push.py
    python benchmarks/profile_push.py --summarise push.txt

The second form prints the share of samples under the plant's step, the
controller (fused: its tick, the compiled ticks in it; block diagram: the
block systems), the integrator and the logs. Extra arguments are scenario
overrides, e.g. simulation.implementation=diagram.
"""

import re
import sys
from collections import Counter

GROUPS = {
    "plant step (SAP)": "SapDriver",
    "fused controller tick (FusedController._update)": "FusedController._update",
    "of which the compiled ticks (sensing_tick, control_tick)": "sensing_tick|control_tick",
    "block systems (BlockSystem)": "BlockSystem",
    "integrator": "IntegratorBase",
    "logging": "VectorLogSink",
    "fall check": "FallMonitor._check",
    "IMU chain (Drake's sensors, noise, sampling, latency)": "Accelerometer|Gyroscope|"
        "ZeroOrderHold|DiscreteTimeDelay|RandomSource|Adder",
}


def summarise(path: str) -> None:
    total, inclusive = 0, Counter()
    for line in open(path):
        stack, n = line.rsplit(" ", 1)
        n = int(n)
        total += n
        for name, key in GROUPS.items():
            if any(k in stack for k in key.split("|")):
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
    if argv and argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0
    if len(argv) == 2 and argv[0] == "--summarise":
        summarise(argv[1])
        return 0
    from runner_drake.config import Scenario, parse_scalar, with_overrides
    from runner_drake.simulate import simulate
    overrides = dict(kv.split("=", 1) for kv in argv)
    scenario = with_overrides(Scenario(), **{"push.enabled": True, "simulation.sim_time": 8.0,
                                             **{k: parse_scalar(v) for k, v in overrides.items()}})
    for _ in range(3):
        simulate(scenario)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
