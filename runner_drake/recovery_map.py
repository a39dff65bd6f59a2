"""The recovery map (``runner-drake map``): push magnitude against the push's
phase in the gait cycle, with and without the reflex, as heat maps of the
outcome, with the robust limit and the tipping-energy yardsticks drawn on."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .config import Scenario, with_overrides

STATUS_CODE = {"recovered": 0, "upright": 1, "fell": 2, "diverged": 3, "error": 3}
STATUS_COLOURS = ["#2e9d5b", "#e8c547", "#d1495b", "#888888"]
STATUS_LABELS = ["recovered", "upright, not yet recovered", "fell", "error / diverged"]


def robust_limit_from_rows(rows, phases) -> float:
    """Largest grid force F with every grid force <= F withstood (not fallen,
    no error) at every phase; 0 when the smallest already fails (see
    :func:`limit_text` for what a grid can say)."""
    forces = sorted({r["force"] for r in rows})
    limit = 0.0
    for f in forces:
        cell = [r for r in rows if r["force"] == f]
        ok = (len({r["phase"] for r in cell}) >= len(phases)
              and all(r["status"] in ("recovered", "upright") for r in cell))
        if not ok:
            break
        limit = f
    return limit


def limit_text(rows, phases) -> str:
    """The robust limit as the grid can tell it: "below F0 N" when the
    smallest force already fails, "at least Fn N" when the largest is
    withstood, else "F N"."""
    forces = sorted({r["force"] for r in rows})
    limit = robust_limit_from_rows(rows, phases)
    if not forces or limit < forces[0]:
        return f"below {forces[0]:g} N" if forces else "no runs"
    if limit >= forces[-1]:
        return f"at least {limit:g} N"
    return f"{limit:g} N"


_YARDSTICKS = (("tipping_force_narrow", "--", "tipping energy, feet under hips"),
               ("tipping_force_spread", ":", "tipping energy, push side spread"),
               ("tipping_force_spread_crouched", "-.", "tipping energy, spread and crouched"))


def plot_map(rows, scenario: Scenario, path: str | Path, yardsticks: dict | None = None):
    """Heat maps (one panel per reflex setting and direction) of ``rows``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    panels = sorted({(r["reflex"], r["strategy"] or "", r["direction_deg"]) for r in rows},
                    key=lambda k: (not k[0], k[1], k[2]))
    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 4.4),
                             sharey=True, squeeze=False)
    cmap = ListedColormap(STATUS_COLOURS)
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5], cmap.N)
    T = scenario.cpg.gait_period
    limits = {}
    for ax, (reflex, strategy, direction) in zip(axes[0], panels):
        sel = [r for r in rows if r["reflex"] == reflex and (r["strategy"] or "") == strategy
               and r["direction_deg"] == direction]
        forces = sorted({r["force"] for r in sel})
        phases = sorted({r["phase"] for r in sel})
        grid = np.full((len(forces), len(phases)), np.nan)
        for r in sel:      # replicas: the worst outcome of a cell shows
            i, j = forces.index(r["force"]), phases.index(r["phase"])
            grid[i, j] = np.fmax(grid[i, j], STATUS_CODE.get(r["status"], 3))
        df = np.diff(forces).min() if len(forces) > 1 else 10.0
        # A phase cell runs from its start phase to the next: the axis is [0, 1).
        edges = np.r_[phases, 1.0]
        ax.pcolormesh(edges, np.r_[forces, forces[-1] + df] - df / 2,
                      np.ma.masked_invalid(grid), cmap=cmap, norm=norm, shading="flat")
        limit = robust_limit_from_rows(sel, phases)
        text = limit_text(sel, phases)
        name = f"reflex {strategy}" if reflex else "no reflex"
        limits[f"{name}, {direction:g} deg"] = text
        if limit >= forces[0]:
            ax.axhline(limit, color="k", lw=2)          # through the limit's row
        for key, style, _ in _YARDSTICKS:
            if yardsticks and key in yardsticks:
                ax.axhline(yardsticks[key], color="k", ls=style, lw=1.2)
        side = {0.0: "right", 180.0: "left"}.get(direction, f"{direction:g} deg")
        ax.set_title(f"{name}, push {side}\nrobust limit {text}", fontsize=10)
        ax.set_xlabel(f"push start phase in the gait cycle (T = {T:g} s)")
        ax.set_xlim(0.0, 1.0)
        ax.set_ylim(forces[0] - df / 2, max(forces[-1] + df / 2, 1.05 * max(
            (yardsticks or {}).get(k, 0.0) for k in
            ("tipping_force_spread", "tipping_force_spread_crouched"))))
    axes[0][0].set_ylabel("push magnitude (N), 0.2 s" if scenario.push.duration == 0.2
                          else f"push magnitude (N), {scenario.push.duration:g} s")
    from matplotlib.lines import Line2D
    handles = [Patch(color=c, label=lab) for c, lab in zip(STATUS_COLOURS, STATUS_LABELS)]
    handles.append(Line2D([], [], color="k", lw=2, label="robust limit (all phases)"))
    for key, style, label in _YARDSTICKS:
        if yardsticks and key in yardsticks:
            handles.append(Line2D([], [], color="k", ls=style, lw=1.2,
                                  label=f"{label}: {yardsticks[key]:.0f} N"))
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("Recovery map: outcome of a lateral push by magnitude and gait phase")
    fig.tight_layout(rect=(0, 0.14, 1, 0.95))
    fig.savefig(path)
    plt.close(fig)
    return limits


def make_map(base: Scenario, out: str | Path, *, resume=False, jobs=2, scheduler=None,
             progress=None) -> dict:
    from .systems.diagram import build_diagram
    from .experiments.sweep import load_rows, run_sweep
    from .core.lipm import yardsticks
    out = Path(out)
    result = run_sweep(base, out, resume=resume, jobs=jobs, scheduler=scheduler,
                       progress=progress)
    rows = load_rows(result["results"])
    geometry = build_diagram(with_overrides(base, **{"reflex.enabled": False})).geometry
    yard = yardsticks(geometry, base.reflex, base.push.duration, base.cpg.swing_time)
    path = out / "recovery_map.png"
    limits = plot_map(rows, base, path, yard)
    return dict(result, figure=str(path), robust_limits=limits,
                tipping_force_narrow=yard["tipping_force_narrow"],
                tipping_force_spread=yard["tipping_force_spread"],
                tipping_force_spread_crouched=yard.get("tipping_force_spread_crouched"))
