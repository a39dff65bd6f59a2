"""The robust largest push withstood.

The largest magnitude M (5 N resolution) such that M and every smaller
magnitude on a 10 N grid are withstood (no fall) at each of the push start
times, spread over one gait cycle. Non-monotone outcomes (a larger push
passing where a smaller one failed) cannot inflate the figure: every grid
value below it is checked at every timing.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ..config import Scenario, with_overrides
from .runs import make_pool, push_scenario, run_many


@dataclass(frozen=True)
class Protocol:
    """A named push for the limit search: where it lands, how long it
    lasts, and the search's default cap."""
    name: str
    point: str              # push.point
    top: bool               # with point 'side': at the torso's top edge
    duration: float         # s
    max_force: float        # N, the search's default cap
    meaning: str


#: The limit protocols (``runner-drake limit --protocol``).
PROTOCOLS = {p.name: p for p in (
    Protocol("paper", "cog", False, 0.2, 600.0,
             "the paper's: 0.2 s at the robot's CoG (Section V-C)"),
    Protocol("kick", "side", True, 0.1, 1500.0,
             "a kick or a collision: 0.1 s on the torso's side face at its top edge"),
)}


def side_top_height(scenario: Scenario) -> float:
    """The height (m) of push.body's top edge above the robot's standing
    CoG: push.height of a push on the side face at the top."""
    from pydrake.systems.framework import DiagramBuilder
    from ..systems.model import add_runner
    from ..systems.push import body_box, cog_in_body
    plant, scene_graph, _ = add_runner(DiagramBuilder(), scenario)
    body = plant.GetBodyByName(scenario.push.body)
    centre, half = body_box(plant, scene_graph, body)
    return float(centre[2] + half[2] - cog_in_body(plant, body)[2])


def protocol_scenario(base: Scenario, protocol: str) -> Scenario:
    """``base`` with the push of the named protocol (PROTOCOLS): its
    point, height and duration; magnitude and start are the search's."""
    p = PROTOCOLS[protocol]
    over = {"push.point": p.point, "push.duration": p.duration, "push.height": 0.0}
    if p.top:
        over["push.height"] = side_top_height(with_overrides(base, **{"push.point": "side"}))
    return with_overrides(base, **over)


def push_timings(scenario: Scenario, count: int = 6, first: float = 2.5):
    """``count`` push start times spread evenly over one gait cycle from ``first``."""
    T = scenario.cpg.gait_period
    return [round(first + k * T / count, 6) for k in range(count)]


def withstood(summary: dict) -> bool:
    return summary.get("fell") is False and not summary.get("diverged", False)


def robust_limit(base: Scenario, *, timings=None, grid: float = 10.0,
                 resolution: float = 5.0, max_force: float = 600.0, jobs: int = 1,
                 after: float = 2.0, progress=None, pool=None, results=None) -> dict:
    """Measures the robust limit for ``base`` (its reflex and push settings),
    on ``jobs`` local processes or on ``pool`` (an executor the caller keeps
    open and shuts down). ``results`` ((magnitude, start) -> summary) holds
    runs of the same ``base`` and ``after`` already made, for searches over
    other timings to reuse; the search adds its own."""
    timings = list(timings or push_timings(base))
    wall0 = time.perf_counter()
    known = {} if results is None else results      # (magnitude, timing) -> summary
    results = {}                                    # the runs this search uses
    own = pool is None
    pool = pool if pool is not None else make_pool(jobs)

    def run(pairs):
        new = [p for p in pairs if p not in known]
        scen = [push_scenario(base, magnitude=m, start=t, after=after) for m, t in new]
        for p, s in zip(new, run_many(scen, jobs=jobs, progress=progress, pool=pool)):
            known[p] = s
        results.update({p: known[p] for p in pairs})
    try:
        return _search(base, timings, grid, resolution, max_force, run, results, wall0)
    finally:
        if own and pool is not None:
            pool.shutdown()


def _lever_height(base) -> float:
    """The push's height above the standing CoG (m): push.height on the
    side, the offset's z otherwise (0 at the CoG)."""
    if base.push.point == "side":
        return base.push.height + base.push.offset[2]
    if base.push.point == "cog":
        return base.push.offset[2]
    return None


def _search(base, timings, grid, resolution, max_force, run, results, wall0):

    # Ascend the grid, all timings of one magnitude at a time (in parallel).
    per_timing = {t: None for t in timings}      # largest grid value withstood with all below
    alive = list(timings)
    m = grid
    while alive and m <= max_force + 1e-9:
        run([(m, t) for t in alive])
        for t in list(alive):
            if withstood(results[(m, t)]):
                per_timing[t] = m
            else:
                alive.remove(t)
        m += grid
    grid_limit = min((v or 0.0) for v in per_timing.values())
    # The 5 N step above the robust grid value, at every timing.
    max_withstood = grid_limit
    cand = grid_limit + resolution
    run([(cand, t) for t in timings])
    if all(withstood(results[(cand, t)]) for t in timings):
        max_withstood = cand
    per_timing_5 = {}
    for t in timings:
        g = per_timing[t] or 0.0
        cand = g + resolution
        if (cand, t) in results:
            per_timing_5[t] = cand if withstood(results[(cand, t)]) else g
        else:
            per_timing_5[t] = g
    # The runs the limit stands on: withstood, at or below it.
    under = [r for (m, t), r in results.items()
             if m <= max_withstood and withstood(r) and r.get("peak_joint_speed_ratio") is not None]
    fastest = max(under, key=lambda r: r["peak_joint_speed_ratio"], default={})
    from pydrake.systems.framework import DiagramBuilder
    from ..core.lipm import yardsticks
    from ..frames import GRAVITY
    from ..systems.model import make_runner
    geometry = make_runner(DiagramBuilder(), base)[3]
    return dict(
        max_force=float(max_withstood),
        grid_limit=float(grid_limit),
        simulations=len(results),
        timings=timings,
        per_timing_limits={f"{t:.4f}": float(v) for t, v in per_timing_5.items()},
        per_timing_grid_limits={f"{t:.4f}": float(v or 0.0) for t, v in per_timing.items()},
        duration=base.push.duration,
        push_point=base.push.point,
        push_height_m=base.push.height if base.push.point == "side" else None,
        max_impulse=float(max_withstood * base.push.duration),
        max_force_g=float(max_withstood / (geometry.total_mass * GRAVITY)),
        robot=base.robot.model,
        search_cap=float(max_force),
        at_cap=bool(max_withstood >= max_force),
        peak_joint_speed_ratio=fastest.get("peak_joint_speed_ratio"),
        peak_joint_speed_joint=fastest.get("peak_joint_speed_joint"),
        reflex_enabled=base.reflex.enabled,
        strategy=base.reflex.strategy if base.reflex.enabled else None,
        engine=base.simulation.engine,
        wall_time=time.perf_counter() - wall0,
        runs_per_minute=60.0 * len(results) / max(time.perf_counter() - wall0, 1e-9),
        yardsticks=yardsticks(geometry, base.reflex, base.push.duration,
                              base.cpg.swing_time, push_height=_lever_height(base)),
        outcomes=[dict(force=m, start=t, withstood=withstood(s), fell=s.get("fell"),
                       error=s.get("error"), sim_time=s.get("sim_time"),
                       impulse=s.get("push_impulse"), lateral_travel_m=s.get("lateral_travel_m"),
                       peak_joint_speed_ratio=s.get("peak_joint_speed_ratio"),
                       stopped_on_outcome=s.get("stopped_on_outcome"))
                  for (m, t), s in sorted(results.items())],
    )
