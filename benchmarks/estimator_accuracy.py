"""How close the onboard estimate is to the simulator's truth.

    python benchmarks/estimator_accuracy.py [--sim-time S] [--set KEY=VALUE ...]
                                            [--json PATH]

Runs the trot and the 220 N push (default scenario, ``sensing.mode:
onboard``) and compares the estimator's state (``estimator_memory`` log)
with the plant's, sample by sample after 0.5 s: roll, pitch and yaw (deg),
the torso velocity along each world axis (m/s) and its height (m), as rms
and max errors; for the push also over the push and the 0.5 s after it.
Also each foot's estimated loaded fraction and how often the leg odometry
was accepted.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from runner_drake.config import Scenario, set_overrides, with_overrides
from runner_drake.metrics import estimation_errors
from runner_drake.simulate import simulate


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-time", type=float, default=6.0, help="trot length (s)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args(argv)
    over = {"sensing.mode": "onboard", "simulation.sim_time": args.sim_time,
            **set_overrides(args.set)}
    base = with_overrides(Scenario(), **over)
    trot = simulate(base)
    push_over = {"push.enabled": True}
    if base.simulation.sim_time < base.push.start + base.push.duration + 0.5:
        push_over["simulation.sim_time"] = base.push.start + base.push.duration + 0.5
    push = simulate(with_overrides(base, **push_over))
    p = push.built.scenario.push
    result = dict(
        trot=estimation_errors(trot), push=estimation_errors(push),
        push_window=estimation_errors(push, (p.start, p.start + p.duration + 0.5)),
        sensing={k: getattr(base.sensing, k) for k in (
            "imu_rate", "accel_noise", "gyro_noise", "accel_bias", "latency", "seed",
            "attitude_gain")})
    text = json.dumps(result, indent=2)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    for name in ("trot", "push", "push_window"):
        r = result[name]
        print(f"{name}: " + ", ".join(
            f"{k} {v['rms']:.3g} rms / {v['max']:.3g} max" for k, v in r.items()
            if isinstance(v, dict)))
        print(f"  loaded fraction {np.round(r['loaded_fraction'], 2).tolist()}, "
              f"odometry accepted {r['odometry_accepted_fraction']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
