"""The commands that run one scenario or a few: trot, push, compare."""

from __future__ import annotations

from ..config import with_overrides
from .progress import Progress
from .scenarios import _push_scenario, _scenario
from .tables import COMPARE_COLUMNS, PUSH_HEADLINE, TROT_HEADLINE, _emit, print_table, write_json


def _simulate_and_emit(scenario, args, headline) -> int:
    """One simulation with a bar over simulated time (and a Meshcat replay
    for --replay), then its summary."""
    from ..simulate import simulate
    with Progress(args, "sim s", total=scenario.simulation.sim_time) as bar:
        if getattr(args, "replay", None):
            from ..visual import simulate_with_replay
            result = simulate_with_replay(scenario, args.replay, progress=bar.reach)
            headline = [*headline, "replay"]
        else:
            result = simulate(scenario, progress=bar.reach)
    _emit(result.summary, args, headline)
    return 0


def cmd_trot(args) -> int:
    return _simulate_and_emit(_scenario(args), args, TROT_HEADLINE)


def cmd_push(args) -> int:
    return _simulate_and_emit(_push_scenario(args), args, PUSH_HEADLINE)


def cmd_compare(args) -> int:
    """The paper's comparison: the push without the reflex, with the paper's
    strategy and with the default strategy."""
    from ..config import ReflexConfig
    from ..experiments.runs import run_many
    base = _push_scenario(args)
    default = ReflexConfig().strategy
    variants = [("no reflex", {"reflex.enabled": False}),
                ("reflex, paper", {"reflex.enabled": True, "reflex.strategy": "paper"})]
    if default != "paper":
        variants.append((f"reflex, {default} (default)",
                         {"reflex.enabled": True, "reflex.strategy": default}))
    scenarios = [with_overrides(base, **over) for _, over in variants]
    summaries = run_many(scenarios, jobs=args.jobs)
    rows = [dict(controller=name, **s) for (name, _), s in zip(variants, summaries)]
    if write_json(rows, args):
        return 0
    p = base.push
    print(f"{p.magnitude:g} N push at t = {p.start:g} s for {p.duration:g} s, "
          f"direction {p.direction_deg:g} deg (0 = right), {base.simulation.sim_time:g} s simulated\n")
    print_table([{**r, "recovered": "not judged" if r.get("recovered") is None
                  and r.get("recovery_note") else r.get("recovered")} for r in rows],
                COMPARE_COLUMNS)
    for r in rows:
        if r.get("recovered") is None and r.get("recovery_note"):
            print(f"\n{r['controller']}: not judged: {r['recovery_note']}")
    return 0
