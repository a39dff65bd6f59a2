"""What each element of the paper's controller is worth (``runner-drake ablation``).

The ``paper`` strategy reads the paper's text where the equations leave room
(reflex.paper, and push.point); ``paper_literal`` is the literal rule. The
ablation starts from the literal rule, switches each element to its
faithful reading alone, then all of them, then all but each one. For every
row it measures

* the paper's push (220 N for 0.2 s at t = 2.5 s) from the right and from
  the left: withstood or not, recovered or not;
* the paper-protocol limit: the largest push at t = 2.5 s withstood with
  every smaller one on a 10 N grid (``limit --timings 1``);
* the robust limit over ``timings`` push times spread over a gait cycle;
* whether the reflex harms: a robust limit below the trot's own under the
  same push (point), so some push the trot alone withstands at every
  timing falls with the reflex.

The other way round (``ablation --from paper --add LIST`` and ``--from
brace --remove LIST``, :func:`run_change_ablation`) asks which of the
default strategy's changes over the paper's controller (CHANGES: the fast
trigger, the crouch, the widening foothold, planting and yielding, the
compliant LM drive) carry its result: each is added alone to the ``paper``
strategy, or taken alone from ``brace``, then all of them, under a limit
protocol (limit.PROTOCOLS), with the same columns.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path

from ..config import PAPER_LITERAL, PaperConfig, PushConfig, Scenario, with_overrides
from .limit import PROTOCOLS, protocol_scenario, push_timings, robust_limit, withstood
from .runs import make_pool, push_scenario, run_many


@dataclass(frozen=True)
class Element:
    """One element of the paper's controller: its letter, the scenario
    field, the faithful and the literal value, and what it is."""
    letter: str
    field: str
    faithful: object
    literal: object
    meaning: str


def _paper(name):
    return getattr(PaperConfig(), name)


#: The elements, by letter (docs/PAPER.md explains each).
ELEMENTS = {e.letter: e for e in (
    Element("a", "reflex.paper.release", _paper("release"), PAPER_LITERAL["release"],
            "release at the next zero crossing"),
    Element("b", "reflex.paper.threshold", _paper("threshold"), PAPER_LITERAL["threshold"],
            "threshold measured on the trot"),
    Element("c", "reflex.paper.stance", _paper("stance"), PAPER_LITERAL["stance"],
            "loaded legs hold their offset"),
    Element("d", "reflex.paper.lead_screw_gain", _paper("lead_screw_gain"),
            PAPER_LITERAL["lead_screw_gain"], "lead-screw LM drive"),
    Element("e", "push.point", PushConfig().point, "body_com", "push at the CoG"),
    Element("f", "reflex.paper.foothold", _paper("foothold"), PAPER_LITERAL["foothold"],
            "pendulum across the stance diagonal"),
)}


def ablation_rows(letters: str) -> list[tuple[str, set]]:
    """(row name, letters switched to their faithful reading): the literal
    rule, each element alone, all, all but each."""
    letters = list(letters)
    rows = [("literal", set())]
    rows += [(f"+{x}", {x}) for x in letters]
    rows += [("all", set(letters))]
    if len(letters) > 1:
        rows += [(f"all-{x}", set(letters) - {x}) for x in letters]
    return rows


def row_scenario(base: Scenario, faithful: set, letters: str) -> Scenario:
    """``base`` with the paper strategy, the elements in ``faithful`` at
    their faithful reading and the others (of ``letters``) literal."""
    over = {"reflex.enabled": True, "reflex.strategy": "paper"}
    for x in letters:
        e = ELEMENTS[x]
        over[e.field] = e.faithful if x in faithful else e.literal
    return with_overrides(base, **over)


def _limits(scenario, *, start, robust_times, max_force, grid, jobs, pool, progress):
    """(limit at ``start``, robust limit, simulations) of ``scenario`` on a
    ``grid`` N grid: the two searches share their runs at ``start``."""
    runs = {}
    kw = dict(max_force=max_force, grid=grid, resolution=grid / 2, jobs=jobs, pool=pool,
              progress=progress, results=runs)
    at_start = robust_limit(scenario, timings=[start], **kw)["max_force"]
    robust = robust_limit(scenario, timings=robust_times, **kw)["max_force"]
    return at_start, robust, len(runs)


def _measure(scenario, *, force, **kw) -> dict:
    """A row's measurements: the ``force`` push at ``start`` from both sides
    and the two limits (_limits)."""
    pushes = [push_scenario(scenario, magnitude=force, start=kw["start"], direction_deg=d)
              for d in (0.0, 180.0)]
    right, left = run_many(pushes, jobs=kw["jobs"], pool=kw["pool"], progress=kw["progress"])
    paper_limit, robust, n = _limits(scenario, **kw)
    return dict(right=right, left=left, paper=paper_limit, robust=robust, sims=n + 2)


def _row_columns(m: dict, ref_paper: float, ref_robust: float) -> dict:
    """The columns every ablation row has: the two pushes, the threshold,
    the two limits against the bare trot's (ref_*) and whether it harms."""
    return dict(
        push_right_withstood=withstood(m["right"]),
        push_right_recovered=m["right"].get("recovered"),
        push_left_withstood=withstood(m["left"]),
        push_left_recovered=m["left"].get("recovered"),
        acc_threshold=m["right"].get("acc_threshold"),
        paper_protocol_limit_n=m["paper"], robust_limit_n=m["robust"],
        no_reflex_paper_protocol_limit_n=ref_paper, no_reflex_robust_limit_n=ref_robust,
        harms=m["robust"] < ref_robust,
        paper_protocol_ratio=m["paper"] / ref_paper if ref_paper else None)


def run_ablation(base: Scenario, *, letters: str = "abcdef", force: float = 220.0,
                 start: float = 2.5, timings: int = 6, max_force: float = 600.0,
                 jobs: int = 1, scheduler: str | None = None, progress=None) -> dict:
    """The ablation table (the module docstring) and the trot's own limits."""
    wall0 = time.perf_counter()
    robust_times = push_timings(base, timings, first=start)
    pool = make_pool(jobs, scheduler)

    kw = dict(start=start, robust_times=robust_times, max_force=max_force, grid=10.0,
              jobs=jobs, pool=pool, progress=progress)

    bare = {}          # push.point -> the trot's own (paper-protocol, robust) limits
    sims = 0

    def bare_limits(point):
        nonlocal sims
        if point not in bare:
            *bare[point], n = _limits(with_overrides(
                base, **{"reflex.enabled": False, "push.point": point}), **kw)
            sims += n
        return bare[point]

    try:
        bare_paper, bare_robust = bare_limits(base.push.point)
        rows = []
        for name, faithful in ablation_rows(letters):
            scenario = row_scenario(base, faithful, letters)
            m = _measure(scenario, force=force, **kw)
            sims += m["sims"]
            # Against the trot alone under the same push (point).
            ref_paper, ref_robust = bare_limits(scenario.push.point)
            rows.append(dict(row=name, faithful="".join(sorted(faithful)) or "-",
                             push_point=scenario.push.point,
                             **_row_columns(m, ref_paper, ref_robust)))
    finally:
        if pool is not None:
            pool.shutdown()
    wall = time.perf_counter() - wall0
    return dict(
        elements={x: dict(field=ELEMENTS[x].field, faithful=ELEMENTS[x].faithful,
                          literal=ELEMENTS[x].literal, meaning=ELEMENTS[x].meaning)
                  for x in letters},
        push=dict(force_n=force, start_s=start, duration_s=base.push.duration),
        timings=robust_times, no_reflex_paper_protocol_limit_n=bare_paper,
        no_reflex_robust_limit_n=bare_robust,
        no_reflex_by_push_point={k: dict(paper_protocol_limit_n=v[0], robust_limit_n=v[1])
                                 for k, v in bare.items()},
        rows=rows, simulations=sims, wall_time=wall,
        runs_per_minute=60.0 * sims / wall if sims else None)


@dataclass(frozen=True)
class Change:
    """One of the default strategy's changes over the paper's controller:
    the fields that add it to the ``paper`` strategy, those that take it
    from ``brace`` (``paper_addition``: the reflex.paper_additions entry
    that adds it), and what it is."""
    name: str
    add: dict
    remove: dict
    meaning: str
    paper_addition: str | None = None


#: The default's changes, in the order the tables list them.
CHANGES = {c.name: c for c in (
    Change("fast_trigger", {"reflex.trigger": "fast"}, {"reflex.trigger": "paper"},
           "the fast trigger (CoM speed, a lasting unfiltered acceleration)"),
    Change("crouch", {}, {"reflex.crouch.depth": 0.0}, "the crouch while stepping",
           "crouch"),
    Change("widen", {}, {"reflex.widen.fraction": 0.0},
           "the widening foothold (push-side feet out to their reach)", "widen"),
    Change("plant_yield", {}, {"reflex.strategy": "widen"},
           "planted push-side legs, yielding loaded LM joints", "plant_yield"),
    Change("compliant_lm", {"reflex.lm_drive": "compliant"},
           {"reflex.lm_drive": "lead_screw"}, "the compliant LM drive (no lead screw)"),
)}
#: The starting strategies of the change ablation and their direction.
FROM = {"paper": "add", "brace": "remove"}


def change_scenario(base: Scenario, start: str, names) -> Scenario:
    """``base`` with the reflex on, strategy ``start`` ('paper' or
    'brace'), and the changes ``names`` added to it ('paper') or taken from
    it ('brace')."""
    over = {"reflex.enabled": True, "reflex.strategy": start}
    additions = []
    for name in names:
        c = CHANGES[name]
        if FROM[start] == "add":
            over.update(c.add)
            if c.paper_addition:
                additions.append(c.paper_addition)
        else:
            over.update(c.remove)
    if additions:
        over["reflex.paper_additions"] = additions
    return with_overrides(base, **over)


def change_rows(start: str, names) -> list[tuple[str, list]]:
    """(row name, changes) of the change ablation: the start alone, each
    change alone, then all of them."""
    sign = "+" if FROM[start] == "add" else "-"
    rows = [(start, [])] + [(f"{sign}{n}", [n]) for n in names]
    if len(names) > 1:
        rows.append((f"{sign}all", list(names)))
    return rows


def run_change_ablation(base: Scenario, *, start_from: str, changes, protocol: str = "paper",
                        force: float = 220.0, start: float = 2.5, timings: int = 6,
                        max_force: float | None = None, grid: float = 10.0, jobs: int = 1,
                        scheduler: str | None = None, progress=None) -> dict:
    """The change ablation (the module docstring) under ``protocol``: rows
    of change_rows, each measured as the element ablation's, against the
    bare trot under the same protocol."""
    unknown = [c for c in changes if c not in CHANGES]
    if start_from not in FROM:
        from ..errors import ConfigError
        raise ConfigError(f"--from {start_from!r}: must be one of {', '.join(FROM)}")
    if unknown or not changes or len(set(changes)) != len(changes):
        from ..errors import ConfigError
        raise ConfigError(f"the changes {list(changes)!r}: give each of "
                          f"{', '.join(CHANGES)} at most once")
    wall0 = time.perf_counter()
    base = protocol_scenario(base, protocol)
    cap = max_force or PROTOCOLS[protocol].max_force
    robust_times = push_timings(base, timings, first=start)
    pool = make_pool(jobs, scheduler)
    kw = dict(force=force, start=start, robust_times=robust_times, max_force=cap, grid=grid,
              jobs=jobs, pool=pool, progress=progress)
    try:
        bare = _measure(with_overrides(base, **{"reflex.enabled": False}), **kw)
        sims = bare["sims"]
        ref_paper, ref_robust = bare["paper"], bare["robust"]
        rows = []
        for name, names in change_rows(start_from, list(changes)):
            scenario = change_scenario(base, start_from, names)
            m = _measure(scenario, **kw)
            sims += m["sims"]
            robust = m["robust"]
            rows.append(dict(
                row=name, changes=",".join(names) or "-", strategy=scenario.reflex.strategy,
                **_row_columns(m, ref_paper, ref_robust),
                robust_impulse_ns=robust * base.push.duration,
                limit_at_cap=bool(robust >= cap),
                robust_ratio=robust / ref_robust if ref_robust else None))
    finally:
        if pool is not None:
            pool.shutdown()
    wall = time.perf_counter() - wall0
    return dict(
        start_from=start_from, direction=FROM[start_from], protocol=protocol,
        changes={n: dict(meaning=CHANGES[n].meaning,
                         fields=(CHANGES[n].add or {"reflex.paper_additions":
                                                     [CHANGES[n].paper_addition]})
                         if FROM[start_from] == "add" else CHANGES[n].remove)
                 for n in changes},
        push=dict(force_n=force, start_s=start, duration_s=base.push.duration,
                  point=base.push.point, height_m=base.push.height),
        search=dict(cap_n=cap, grid_n=grid, resolution_n=grid / 2),
        timings=robust_times, no_reflex_paper_protocol_limit_n=ref_paper,
        no_reflex_robust_limit_n=ref_robust,
        no_reflex_by_push_point={base.push.point: dict(paper_protocol_limit_n=ref_paper,
                                                       robust_limit_n=ref_robust)},
        rows=rows, simulations=sims, wall_time=wall,
        runs_per_minute=60.0 * sims / wall if sims else None)


COLUMNS = ["row", "faithful", "push_point", "push_right_withstood", "push_right_recovered",
           "push_left_withstood", "push_left_recovered", "acc_threshold",
           "paper_protocol_limit_n", "no_reflex_paper_protocol_limit_n", "paper_protocol_ratio",
           "robust_limit_n", "no_reflex_robust_limit_n", "harms"]


CHANGE_COLUMNS = ["row", "changes", "strategy", "push_right_withstood", "push_right_recovered",
                  "push_left_withstood", "push_left_recovered", "acc_threshold",
                  "paper_protocol_limit_n", "no_reflex_paper_protocol_limit_n",
                  "paper_protocol_ratio", "robust_limit_n", "robust_impulse_ns", "limit_at_cap",
                  "no_reflex_robust_limit_n", "robust_ratio", "harms"]


def write_outputs(result: dict, out: Path) -> dict:
    """ablation.csv, ablation.json and ablation.png in ``out`` (a change
    ablation: named by its start and protocol, so the runs of one ``out``
    do not overwrite each other); their paths."""
    out.mkdir(parents=True, exist_ok=True)
    stem = "ablation"
    columns = COLUMNS
    if "start_from" in result:
        stem = f"ablation_{result['start_from']}_{result['protocol']}"
        columns = CHANGE_COLUMNS
    paths = {"csv": out / f"{stem}.csv", "json": out / f"{stem}.json",
             "figure": out / f"{stem}.png"}
    with open(paths["csv"], "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for r in result["rows"]:
            w.writerow({k: r[k] for k in columns})
    paths["json"].write_text(json.dumps(result, indent=2) + "\n")
    plot_ablation(result, paths["figure"])
    return {k: str(v) for k, v in paths.items()}


def plot_ablation(result: dict, path: Path) -> None:
    """Bars of the two limits per row, the trot's own limits and the
    paper's figures as lines."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    rows = result["rows"]
    names = [r["row"] for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.75 * len(rows) + 2.5), 4.2))
    ax.bar(x - 0.2, [r["paper_protocol_limit_n"] for r in rows], 0.4,
           label=f"push at t = {result['push']['start_s']:g} s", color="tab:blue")
    ax.bar(x + 0.2, [r["robust_limit_n"] for r in rows], 0.4,
           label=f"every timing ({len(result['timings'])} over a gait cycle)",
           color="tab:orange")
    # Each row's own reference: the trot alone under the same push point.
    for i, r in enumerate(rows):
        for key, color, dx in (("no_reflex_paper_protocol_limit_n", "tab:blue", -0.2),
                               ("no_reflex_robust_limit_n", "tab:orange", 0.2)):
            ax.plot([i + dx - 0.2, i + dx + 0.2], [r[key]] * 2, color="k", lw=1.5,
                    label=("no reflex, same push" if i == 0 and dx < 0 else None))
    if result["push"].get("point", "cog") == "cog" and result["push"]["duration_s"] == 0.2:
        ax.axhline(340.0, color="0.3", ls=":", lw=1, label="the paper: 340 N with its reflex")
    for i, r in enumerate(rows):
        mark = ("R" if r["push_right_withstood"] else "r") + ("L" if r["push_left_withstood"]
                                                              else "l")
        ax.text(i, 5, mark, ha="center", va="bottom", fontsize=8, color="white")
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.set_ylabel(f"largest push withstood (N, {result['push']['duration_s']:g} s)")
    cap = result.get("search", {}).get("cap_n")
    tallest = max([r[k] for r in rows for k in ("paper_protocol_limit_n", "robust_limit_n",
                                                "no_reflex_robust_limit_n")] + [1.0])
    if cap and tallest >= 0.6 * cap:
        ax.axhline(cap, color="tab:red", ls="--", lw=1, label=f"the search's cap ({cap:g} N)")
    elif cap:
        # A cap far above every bar would flatten them: say it instead.
        ax.set_ylim(0.0, 1.35 * tallest)
        ax.plot([], [], " ", label=f"search cap {cap:g} N, not reached")
    f = result["push"]["force_n"]
    if "start_from" in result:
        what = ("the paper's controller with each of the default's changes"
                if result["direction"] == "add" else "the default without each of its changes")
        title = (f"{what[0].upper()}{what[1:]}, {result['protocol']} protocol\n"
                 f"(R/L: {f:g} N from the right/left withstood; r/l: fell)")
    else:
        title = (f"The paper's controller, element by element (R/L: {f:g} N from the "
                 "right/left withstood; r/l: fell)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
