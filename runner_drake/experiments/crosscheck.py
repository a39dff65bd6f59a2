"""The same experiments on both engines (``runner-drake crosscheck``).

Every experiment runs once with ``simulation.engine: drake`` and once with
``mujoco``, from the same scenario, and each pair of numbers is marked
``agree`` or ``differ`` by the tolerances of TOLERANCES:

* the trot (``trot_time`` s, no push): gait frequency, forward speed, the
  roll and pitch bands after the start-up transient;
* the paper's push (``force`` N, 0.2 s at the CoG at 2.5 s unless the
  protocol says otherwise) from the right and from the left, for no reflex,
  the paper's controller and the default strategy: the outcome word;
* the limit at 2.5 s and the robust limit over ``timings`` push times under
  the protocol (limit.PROTOCOLS), for the three controllers and for the
  element ablation's ``literal`` row and its best row (``all but f``: the
  one whose robust limit is the bare trot's, docs/RESULTS.md).

The verdict answers one question on each engine: does "the paper's
controller does not raise the robust limit; the default does" hold? The
paper's controller raises it when its robust limit exceeds the bare trot's
by more than one grid step; the default raises it when it exceeds the bare
trot's by a quarter or more.
"""

from __future__ import annotations

import time

from ..config import Scenario, with_overrides
from ..metrics import outcome
from .ablation import _limits, row_scenario
from .limit import PROTOCOLS, protocol_scenario, push_timings
from .runs import make_pool, push_scenario, run_many

ENGINES = ("drake", "mujoco")
#: The controllers, as scenario overrides on the base (``default``: its reflex).
CONTROLLERS = {"none": {"reflex.enabled": False},
               "paper": {"reflex.enabled": True, "reflex.strategy": "paper"},
               "default": {}}
#: Element-ablation rows beside the controllers: (name, faithful letters);
#: the ``paper`` controller is the ablation's ``all`` row.
ABLATION_ROWS = (("literal", set()), ("all but f", set("abcde")))
#: (relative, absolute) tolerance of each kind of number; a pair agrees when
#: |a - b| <= max(relative * max(|a|, |b|), absolute).
TOLERANCES = {
    "gait_frequency_hz": (0.02, 0.0),
    "forward_speed": (0.20, 0.02),
    "band_deg": (0.0, 1.0),
    "limit_n": (0.20, 20.0),
}
#: How much the default must lift the bare trot's robust limit to "raise" it.
RAISE = 1.25


def agree(a, b, kind: str) -> bool | None:
    """Whether two numbers agree by TOLERANCES[kind] (None if either is missing)."""
    if a is None or b is None:
        return None
    rel, absolute = TOLERANCES[kind]
    return abs(a - b) <= max(rel * max(abs(a), abs(b)), absolute)


def _pair(name, kind, drake, mujoco) -> dict:
    ok = (drake == mujoco) if kind == "outcome" else agree(drake, mujoco, kind)
    return dict(quantity=name, kind=kind, drake=drake, mujoco=mujoco,
                verdict=None if ok is None else ("agree" if ok else "differ"))


def _trot(base: Scenario, trot_time: float) -> dict:
    from ..simulate import simulate
    s = simulate(with_overrides(base, **{"push.enabled": False,
                                         "simulation.sim_time": trot_time})).summary
    peak = lambda band: max(abs(band[0]), abs(band[1])) if band[0] is not None else None
    return dict(gait_frequency_hz=s["gait_frequency_hz"], forward_speed=s["forward_speed"],
                roll_peak_deg=peak(s["roll_deg"]), pitch_peak_deg=peak(s["pitch_deg"]),
                fell=s["fell"], real_time_factor=s["real_time_factor"])


def holds(limits: dict, grid: float) -> bool | None:
    """The verdict on one engine from its robust limits (controller -> N)."""
    none, paper, default = (limits.get(k) for k in ("none", "paper", "default"))
    if None in (none, paper, default):
        return None
    return paper <= none + grid and default >= RAISE * none


def run_crosscheck(base: Scenario, *, protocol: str = "paper", force: float = 220.0,
                   timings: int = 6, grid: float = 10.0, max_force: float | None = None,
                   trot_time: float = 10.0, rows: bool = True, jobs: int = 1,
                   scheduler: str | None = None, progress=None) -> dict:
    """The crosscheck's table (the module docstring): pairs of numbers, the
    per-engine results and the verdict."""
    wall0 = time.perf_counter()
    max_force = max_force or PROTOCOLS[protocol].max_force
    pool = make_pool(jobs, scheduler)
    per_engine = {}
    sims = 0
    try:
        for engine in ENGINES:
            b = with_overrides(base, **{"simulation.engine": engine})
            limit_base = protocol_scenario(b, protocol)
            robust_times = push_timings(limit_base, timings)
            kw = dict(start=robust_times[0], robust_times=robust_times, max_force=max_force,
                      grid=grid, jobs=jobs, pool=pool, progress=progress)
            t0 = time.perf_counter()
            result = dict(trot=_trot(b, trot_time), pushes={}, limits={})
            subjects = {name: with_overrides(b, **over) for name, over in CONTROLLERS.items()}
            pushes = [(name, side, push_scenario(s, magnitude=force, start=2.5,
                                                 direction_deg=d))
                      for name, s in subjects.items()
                      for side, d in (("right", 0.0), ("left", 180.0))]
            outs = run_many([p[2] for p in pushes], jobs=jobs, pool=pool, progress=progress)
            for (name, side, _), summary in zip(pushes, outs):
                result["pushes"][f"{name} {side}"] = outcome(summary)
            sims += len(pushes) + 1
            if rows:
                for name, faithful in ABLATION_ROWS:
                    subjects[name] = row_scenario(b, faithful, "abcdef")
            for name, s in subjects.items():
                s = protocol_scenario(s, protocol)
                at_start, robust, n = _limits(s, **kw)
                result["limits"][name] = dict(at_start=at_start, robust=robust)
                sims += n
            result["wall_time"] = time.perf_counter() - t0
            per_engine[engine] = result
    finally:
        if pool is not None:
            pool.shutdown()
    d, m = per_engine["drake"], per_engine["mujoco"]
    pairs = [_pair("gait frequency (Hz)", "gait_frequency_hz", d["trot"]["gait_frequency_hz"],
                   m["trot"]["gait_frequency_hz"]),
             _pair("forward speed (m/s)", "forward_speed", d["trot"]["forward_speed"],
                   m["trot"]["forward_speed"]),
             _pair("peak |roll| after 2 s (deg)", "band_deg", d["trot"]["roll_peak_deg"],
                   m["trot"]["roll_peak_deg"]),
             _pair("peak |pitch| after 2 s (deg)", "band_deg", d["trot"]["pitch_peak_deg"],
                   m["trot"]["pitch_peak_deg"])]
    for key in d["pushes"]:
        pairs.append(_pair(f"{force:g} N {key}", "outcome", d["pushes"][key], m["pushes"][key]))
    for name in d["limits"]:
        start = kw["start"]
        pairs.append(_pair(f"{name}: limit at {start:g} s (N)", "limit_n",
                           d["limits"][name]["at_start"], m["limits"][name]["at_start"]))
        pairs.append(_pair(f"{name}: robust limit (N)", "limit_n",
                           d["limits"][name]["robust"], m["limits"][name]["robust"]))
    verdicts = {e: holds({k: v["robust"] for k, v in per_engine[e]["limits"].items()}, grid)
                for e in ENGINES}
    both = all(verdicts.values())
    line = ("holds on both engines" if both else
            "holds on " + (", ".join(e for e, v in verdicts.items() if v) or "neither engine"))
    wall = time.perf_counter() - wall0
    return dict(
        protocol=protocol, force_n=force, timings=robust_times, grid_n=grid,
        max_force_n=max_force, tolerances={k: dict(relative=r, absolute=a)
                                           for k, (r, a) in TOLERANCES.items()},
        engines=per_engine, pairs=pairs,
        agree=sum(p["verdict"] == "agree" for p in pairs),
        differ=sum(p["verdict"] == "differ" for p in pairs),
        verdict_by_engine=verdicts, conclusion_holds_on_both=both,
        verdict=("'the paper's controller does not raise the limit; the default does' "
                 + line),
        simulations=sims, wall_time=wall, runs_per_minute=60.0 * sims / wall if wall else None)


def write_outputs(result: dict, out) -> dict:
    """crosscheck.json, crosscheck.csv (the pairs) and crosscheck.png in ``out``."""
    import csv
    import json
    from pathlib import Path
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = dict(json=out / "crosscheck.json", csv=out / "crosscheck.csv",
                 chart=out / "crosscheck.png")
    files["json"].write_text(json.dumps(result, indent=2) + "\n")
    with files["csv"].open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["quantity", "kind", "drake", "mujoco",
                                               "verdict"])
        writer.writeheader()
        writer.writerows(result["pairs"])
    plot_crosscheck(result, files["chart"])
    return {k: str(v) for k, v in files.items()}


def plot_crosscheck(result: dict, path) -> None:
    """The robust limits of every subject on both engines, side by side."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    names = list(result["engines"]["drake"]["limits"])
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    colours = {"drake": "#1f5fa8", "mujoco": "#d9822b"}
    for i, engine in enumerate(ENGINES):
        lim = result["engines"][engine]["limits"]
        ax.bar(x + (i - 0.5) * 0.38, [lim[n]["robust"] for n in names], 0.36,
               color=colours[engine], label=f"{engine}: robust limit")
        ax.scatter(x + (i - 0.5) * 0.38, [lim[n]["at_start"] for n in names], color="black",
                   marker="_", s=300, zorder=3,
                   label="limit at the first timing" if i == 0 else None)
    bare = result["engines"]["drake"]["limits"].get("none", {}).get("robust")
    if bare:
        ax.axhline(bare, color="#1f5fa8", lw=0.8, ls="--",
                   label=f"no reflex on drake: {bare:g} N")
    cap = result["max_force_n"]
    top = 1.25 * max(max(lim[n][k] for n in names for k in ("robust", "at_start"))
                     for lim in (result["engines"][e]["limits"] for e in ENGINES))
    if cap <= top:
        ax.axhline(cap, color="grey", lw=0.8, ls=":", label=f"search cap {cap:g} N")
    else:       # the cap off the chart: named, not drawn
        ax.plot([], [], color="grey", lw=0.8, ls=":", label=f"search cap {cap:g} N (not reached)")
        ax.set_ylim(0, top)
    ax.set_xticks(x, names)
    ax.set_ylabel("push (N)")
    ax.set_title(f"Both engines, {result['protocol']} protocol: "
                 f"{result['agree']} pairs agree, {result['differ']} differ")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
