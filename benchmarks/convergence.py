"""Convergence study: python benchmarks/convergence.py [--json PATH] [--limits]
[--meshes 0,0.02] [--time-steps 0.0005,0.001,0.002,0.005]
[--approximations sap,similar,lagged] [--jobs N] [--set simulation.engine=mujoco]

Runs the probe experiments of runner_drake.experiments.convergence at every
setting and prints the Markdown table docs/RESULTS.md quotes. ``--limits`` also
measures the robust limit at the finest setting and at every setting with
the default approximation (about a hundred simulations each). With
``--set simulation.engine=mujoco`` the settings are the time steps and
``--substeps`` (MuJoCo's steps per plant step; its contact is the
scenario's mujoco section).
"""

import argparse
import json
import sys

from tqdm import tqdm

from runner_drake.config import Scenario, set_overrides, with_overrides
from runner_drake.experiments.convergence import run_study, settings, table


def floats(text):
    return [float(v) for v in text.split(",") if v]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="PATH")
    ap.add_argument("--limits", action="store_true")
    ap.add_argument("--time-steps", type=floats, default=[0.0005, 0.001, 0.002, 0.005])
    ap.add_argument("--approximations", default="sap,similar,lagged")
    ap.add_argument("--meshes", type=floats, default=[0.0])
    ap.add_argument("--substeps", default="1", help=(
        "with --set simulation.engine=mujoco: MuJoCo steps per plant step, "
        "comma separated (e.g. 1,2,4)"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scenario field, e.g. --set sensing.mode=truth")
    args = ap.parse_args(argv)
    base = with_overrides(Scenario(), **set_overrides(args.set))
    chosen = settings(args.time_steps, args.approximations.split(","), args.meshes,
                      engine=base.simulation.engine,
                      substeps=[int(v) for v in args.substeps.split(",")])
    limit_settings = ([st for st in chosen
                       if st.contact_approximation == base.plant_config.discrete_contact_approximation
                       and st.foot_mesh_resolution == 0.0] if args.limits else [])
    bar = tqdm(total=len(chosen) * 5, desc="convergence", unit="run")
    study = run_study(base, chosen, jobs=args.jobs, limit_settings=limit_settings,
                      progress=bar.update)
    bar.close()
    print(table(study))
    print(f"\nfinest: {study['finest']}; fastest agreeing: {study['fastest_agreeing']}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(study, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
