"""The paper's figures, regenerated from simulations (``runner-drake figures``).

Each figure is a PNG with labelled axes and units, named after the paper's
figure number. The simulations: the Hopf network alone (Figs. 5, 7), the
normal trot (Fig. 17), the push with and without the reflex (Figs. 9,
19-23) and a push of each of the 11 magnitudes of Fig. 24, with the paper's
controller and without a reflex (Fig. 24 and its outcomes). ``quick`` shortens
every run (the push at 1 s, 3 magnitudes) for tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import CpgConfig, Scenario, with_overrides
from .frames import LEGS
from .metrics import outcome

FIGURES = {
    "fig05": "fig05_oscillator_output.png",
    "fig07": "fig07_lm_synchronisation.png",
    "fig09": "fig09_network_output_at_trigger.png",
    "fig17": "fig17_walking_lateral_acc.png",
    "fig19": "fig19_push_lateral_acc.png",
    "fig20": "fig20_cog_zmp_lateral.png",
    "fig21": "fig21_roll_with_without_reflex.png",
    "fig23": "fig23_pitch_with_without_reflex.png",
    "fig24": "fig24_roll_magnitudes.png",
    "fig24_outcomes": "fig24_outcomes.png",
}

#: The paper's Fig. 24 claim (Section V-C): the bare trot withstands up to
#: 160 N; with the reflex every magnitude 50-340 N recovers.
PAPER_NO_REFLEX_LIMIT = 160.0
PAPER_REFLEX_LIMIT = 340.0

LEG_NAMES = {"lf": "1 LF", "rf": "2 RF", "rh": "3 RH", "lh": "4 LH"}
#: In a trot the diagonals 1-3 and 2-4 move together: legs 3 and 4 dashed so
#: both curves of a pair show.
LEG_STYLE = {"lf": "-", "rf": "-", "rh": "--", "lh": "--"}


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3,
                         "axes.spines.top": False, "axes.spines.right": False})
    return plt


@dataclass
class FigureRuns:
    """The simulations behind the figures."""
    trot: tuple
    reflex: tuple
    no_reflex: tuple
    magnitudes: list          # [(force, summary, logs)]: the paper strategy
    push: object              # PushConfig of the push experiment
    bare_magnitudes: list = None   # [(force, summary)]: the same pushes, no reflex
    quick: bool = False       # short runs (figures --quick): marked on each figure
    engine: str = "drake"     # simulation.engine: marked on each figure but Drake's


def figure_scenarios(base: Scenario, *, force: float = 220.0, quick: bool = False):
    """(trot, reflex push, no-reflex push, [magnitude pushes], magnitudes)."""
    full = {"simulation.log_signals": "all"}
    if quick:     # the push at 1 s: the paper's threshold measured on a short trot
        full.update({"simulation.settle_time": 0.5, "reflex.paper.threshold_window": 0.5})
    start, sim = (1.0, 3.0) if quick else (2.5, 8.0)
    trot = with_overrides(base, **{**full, "simulation.sim_time": 3.0 if quick else 8.0,
                                   "push.enabled": False})
    push = with_overrides(base, **{**full, "push.enabled": True, "push.magnitude": force,
                                   "push.start": start, "simulation.sim_time": sim,
                                   "reflex.enabled": True})
    no_reflex = with_overrides(push, **{"reflex.enabled": False})
    forces = [50.0, 195.0, 340.0] if quick else list(base.sweep.forces)
    # Fig. 24 as the paper ran it: its own controller, and the bare trot.
    mags = [with_overrides(push, **{"push.magnitude": f, "simulation.log_signals": "cheap",
                                    "reflex.strategy": "paper"})
            for f in forces]
    bare = [with_overrides(m, **{"reflex.enabled": False}) for m in mags]
    return trot, push, no_reflex, mags + bare, forces


def run_figure_simulations(base: Scenario, *, force: float = 220.0, quick: bool = False,
                           jobs: int = 2, progress=None) -> FigureRuns:
    from .experiments.runs import run_many, summary_and_logs_of
    trot, push, no_reflex, mags, forces = figure_scenarios(base, force=force, quick=quick)
    results = run_many([trot, push, no_reflex, *mags], jobs=jobs, progress=progress,
                       worker=summary_and_logs_of)
    n = len(forces)
    return FigureRuns(trot=results[0], reflex=results[1], no_reflex=results[2],
                      magnitudes=[(f, *r) for f, r in zip(forces, results[3:3 + n])],
                      bare_magnitudes=[(f, r[0]) for f, r in zip(forces, results[3 + n:])],
                      push=push.push, quick=quick, engine=base.simulation.engine)


def shade_push(ax, push, label=True):
    """The push's time window on ``ax`` (a PushConfig), labelled with its force."""
    ax.axvspan(push.start, push.start + push.duration, color="tab:orange", alpha=0.15,
               label=f"push {push.magnitude:g} N" if label else None)


def shade_reflex(ax, logs, label=True):
    """The intervals where the reflex was active (from a run's logs) on ``ax``."""
    if "reflex_state" not in logs:
        return
    t, rs = logs["reflex_state"]
    active = rs[0] > 0.5
    edges = np.flatnonzero(np.diff(active.astype(int)))
    starts = list(t[edges[active[edges + 1]] + 1]) if edges.size else []
    if active.size and active[0]:
        starts.insert(0, t[0])
    for k, t0 in enumerate(starts):
        after = t[(t > t0) & ~active]
        t1 = after[0] if after.size else t[-1]
        ax.axvspan(t0, t1, color="tab:green", alpha=0.12,
                   label="reflex active" if label and k == 0 else None)


def _save(fig, out: Path, key: str, quick: bool = False, engine: str = "drake") -> Path:
    path = out / FIGURES[key]
    fig.tight_layout()
    marks = (["quick mode: short runs"] if quick else []) + (
        [f"simulated on {engine}"] if engine != "drake" else [])
    if marks:   # say so on the figure itself
        fig.text(0.995, 0.005, "; ".join(marks), ha="right", va="bottom",
                 fontsize=8, color="tab:red")
    fig.savefig(path)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


def fig05(out: Path, config: CpgConfig, quick=False) -> Path:
    """Oscillator outputs of the trot network (x drives the hips, y the knees)."""
    from .systems.diagram import simulate_network
    plt = _pyplot()
    t, x, y = simulate_network(config, 3.0, n=4, dt=2e-3)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for i, leg in enumerate(LEGS):
        axes[0].plot(t, x[i], LEG_STYLE[leg], label=f"x{i + 1} (leg {LEG_NAMES[leg]})")
        axes[1].plot(t, y[i], LEG_STYLE[leg], label=f"y{i + 1}")
    axes[0].set_ylabel("x (oscillator units)")
    axes[1].set_ylabel("y (oscillator units)")
    axes[1].set_xlabel("time (s)")
    axes[0].set_title(f"Fig. 5: Hopf trot network, T = {config.gait_period:g} s, "
                      f"beta = {config.duty_ratio:g} (y > 0: stance)")
    axes[0].legend(ncol=4, fontsize=8, loc="upper right")
    axes[1].legend(ncol=4, fontsize=8, loc="upper right")
    return _save(fig, out, "fig05", quick)


def fig07(out: Path, config: CpgConfig, quick=False) -> Path:
    """LM oscillator 5 locking to hip oscillator 1 for lambda = 1 and 5."""
    from .systems.diagram import simulate_network
    plt = _pyplot()
    t_on = 1.0
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, lam in zip(axes, (1.0, 5.0)):
        cfg = with_overrides(config, coupling_lambda=lam)
        t, x, y = simulate_network(cfg, 4.0, n=8, enable_at=t_on, dt=2e-3)
        ax.plot(t, x[0], label="hip oscillator 1 (x1)")
        ax.plot(t, x[4], label="LM oscillator 5 (x5)")
        ax.axvline(t_on, color="k", ls="--", lw=0.8, label="LM oscillators enabled")
        ax.set_ylabel("x (oscillator units)")
        ax.set_title(f"lambda = {lam:g}")
        ax.legend(fontsize=8, loc="upper right")
    axes[1].set_xlabel("time (s)")
    fig.suptitle("Fig. 7: LM synchronisation with the hip (K_tc = lambda I)")
    return _save(fig, out, "fig07", quick)


def fig09(out: Path, runs: FigureRuns) -> Path:
    """Network outputs around the trigger: hips and LM oscillators."""
    plt = _pyplot()
    summary, logs = runs.reflex
    t, x = logs["cpg_x"]
    p = runs.push
    window = (t >= p.start - 0.6) & (t <= p.start + 2.0)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for i, leg in enumerate(LEGS):
        axes[0].plot(t[window], x[i, window], LEG_STYLE[leg],
                     label=f"x{i + 1} hip {LEG_NAMES[leg]}")
        axes[1].plot(t[window], x[4 + i, window], LEG_STYLE[leg],
                     label=f"x{i + 5} LM {LEG_NAMES[leg]}")
    for ax in axes:
        shade_push(ax, p)
        shade_reflex(ax, logs)
        ax.set_ylabel("x (oscillator units)")
        ax.legend(ncol=3, fontsize=7, loc="upper right")
    axes[1].set_xlabel("time (s)")
    axes[0].set_title(f"Fig. 9: network output around the trigger "
                      f"(reflex on at {_fmt_time(summary.get('reflex_on_time'))})")
    return _save(fig, out, "fig09", runs.quick, runs.engine)


def _fmt_time(t):
    return "-" if t is None else f"{t:.3f} s"


def fig17(out: Path, runs: FigureRuns, threshold: float) -> Path:
    """Normal walking: lateral acceleration (raw and filtered) and the threshold."""
    plt = _pyplot()
    _, logs = runs.trot
    fig, ax = plt.subplots(figsize=(8, 3.5))
    if "lateral_acc" in logs:
        t, a = logs["lateral_acc"]
        ax.plot(t, a[0], color="0.7", lw=0.6, label="IMU lateral acceleration")
    t, a = logs["lateral_acc_filtered"]
    ax.plot(t, a[0], label="Butterworth filtered")
    for s in (1, -1):
        ax.axhline(s * threshold, color="tab:red", ls="--", lw=1,
                   label="threshold" if s == 1 else None)
    ax.set_ylim(-2 * threshold, 2 * threshold)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("lateral acceleration (m/s$^2$)")
    ax.set_title("Fig. 17: lateral acceleration in normal walking")
    ax.legend(fontsize=8, loc="upper right")
    return _save(fig, out, "fig17", runs.quick, runs.engine)


def fig19(out: Path, runs: FigureRuns, threshold: float) -> Path:
    """Lateral acceleration around the push, with and without the reflex."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for (summary, logs), name in ((runs.reflex, "with reflex"), (runs.no_reflex, "without reflex")):
        t, a = logs["lateral_acc_filtered"]
        ax.plot(t, a[0], label=f"filtered, {name}{' (fell)' if summary.get('fell') else ''}")
    shade_push(ax, runs.push)
    shade_reflex(ax, runs.reflex[1])
    ax.axhline(threshold, color="tab:red", ls="--", lw=1, label="threshold")
    ax.axhline(-threshold, color="tab:red", ls="--", lw=1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("lateral acceleration (m/s$^2$)")
    ax.set_title("Fig. 19: lateral acceleration around the push")
    ax.legend(fontsize=8, loc="upper right")
    return _save(fig, out, "fig19", runs.quick, runs.engine)


def fig20(out: Path, runs: FigureRuns) -> Path:
    """CoG and ZMP lateral position (Eq. 15) and the measured CoP."""
    plt = _pyplot()
    summary, logs = runs.reflex
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for name, label, style in (("com_lateral", "CoG", "-"), ("zmp_lateral", "ZMP (Eq. 15)", "-"),
                               ("cop_lateral", "CoP (contact forces)", ":")):
        if name in logs:
            t, v = logs[name]
            ax.plot(t, 1e3 * v[0], style, label=label)
    shade_push(ax, runs.push)
    shade_reflex(ax, logs)
    ax.set_ylim(-400, 400)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("lateral position (mm, + right)")
    ax.set_title("Fig. 20: CoG and ZMP lateral position, with the reflex"
                 + (" (fell)" if summary.get("fell") else ""))
    ax.legend(fontsize=8, loc="upper right")
    return _save(fig, out, "fig20", runs.quick, runs.engine)


def _attitude(out: Path, runs: FigureRuns, row: int, key: str, title: str) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for (summary, logs), name in ((runs.reflex, "with reflex"), (runs.no_reflex, "without reflex")):
        t, rpy = logs["rpy"]
        ax.plot(t, np.degrees(rpy[row]),
                label=f"{name}{' (fell at %.2f s)' % summary['fall_time'] if summary.get('fell') else ''}")
    shade_push(ax, runs.push)
    shade_reflex(ax, runs.reflex[1])
    ax.set_ylim(-70, 70)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{'roll' if row == 0 else 'pitch'} (deg)")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="upper left")
    return _save(fig, out, key, runs.quick, runs.engine)


def fig24(out: Path, runs: FigureRuns) -> Path:
    """Roll for each push magnitude, with the reflex."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4))
    cmap = plt.get_cmap("viridis")
    n = len(runs.magnitudes)
    for k, (force, summary, logs) in enumerate(runs.magnitudes):
        t, rpy = logs["rpy"]
        ax.plot(t, np.degrees(rpy[0]), color=cmap(k / max(1, n - 1)),
                label=f"{force:g} N{' fell' if summary.get('fell') else ''}")
    shade_push(ax, runs.push, label=False)
    ax.set_ylim(-70, 70)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("roll (deg)")
    ax.set_title("Fig. 24: roll for each push magnitude, the paper's controller")
    ax.legend(ncol=4, fontsize=7, loc="upper left")
    return _save(fig, out, "fig24", runs.quick, runs.engine)


def fig24_outcomes(out: Path, runs: FigureRuns) -> Path:
    """Per magnitude of Fig. 24: recovered, upright but not recovered, or
    fell, for the bare trot and the paper's controller, each beside the
    paper's claim."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 3.4))
    forces = [f for f, _ in runs.bare_magnitudes]
    rows = [
        ("the paper: no reflex", {f: "recovered" if f <= PAPER_NO_REFLEX_LIMIT else "fell"
                                  for f in forces}),
        ("this model: no reflex", {f: outcome(s) for f, s in runs.bare_magnitudes}),
        ("the paper: its reflex", {f: "recovered" if f <= PAPER_REFLEX_LIMIT else "fell"
                                   for f in forces}),
        ("this model: paper strategy", {f: outcome(s) for f, s, _ in runs.magnitudes}),
    ]
    style = {"recovered": dict(marker="o", color="tab:green", label="recovered"),
             "upright": dict(marker="o", mfc="none", color="tab:olive",
                             label="upright, not yet recovered"),
             "fell": dict(marker="x", color="tab:red", label="fell")}
    seen = set()
    for k, (name, outcome_of) in enumerate(rows):
        y = len(rows) - 1 - k
        for f in forces:
            kind = outcome_of[f] if outcome_of[f] in style else "fell"   # diverged, error
            st = dict(style[kind])
            label = st.pop("label")
            label = label if kind not in seen else None
            seen.add(kind)
            ax.plot([f], [y], ls="none", ms=9, mew=2, label=label, **st)
    ax.set_yticks(range(len(rows)), [name for name, _ in reversed(rows)])
    ax.set_xticks(forces, [f"{f:g}" for f in forces], fontsize=8)
    ax.set_xlabel(f"push magnitude (N, {runs.push.duration:g} s from t = "
                  f"{runs.push.start:g} s)")
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_title("Fig. 24's pushes: the paper's claim and this model")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=3)
    return _save(fig, out, "fig24_outcomes", runs.quick, runs.engine)


def make_figures(base: Scenario, out: str | Path, *, force: float = 220.0,
                 quick: bool = False, jobs: int = 2, progress=None) -> dict:
    """Runs the simulations and writes every figure; returns name -> path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = run_figure_simulations(base, force=force, quick=quick, jobs=jobs,
                                  progress=progress)
    thr = base.reflex.acc_threshold
    paths = {
        "fig05": fig05(out, base.cpg, quick),
        "fig07": fig07(out, base.cpg, quick),
        "fig09": fig09(out, runs),
        "fig17": fig17(out, runs, thr),
        "fig19": fig19(out, runs, thr),
        "fig20": fig20(out, runs),
        "fig21": _attitude(out, runs, 0, "fig21", "Fig. 21: roll, with and without the reflex"),
        "fig23": _attitude(out, runs, 1, "fig23", "Fig. 23: pitch, with and without the reflex"),
        "fig24": fig24(out, runs),
        "fig24_outcomes": fig24_outcomes(out, runs),
    }
    summaries = dict(reflex=runs.reflex[0], no_reflex=runs.no_reflex[0],
                     magnitudes={f"{f:g}": outcome(s) for f, s, _ in runs.magnitudes},
                     no_reflex_magnitudes={f"{f:g}": outcome(s)
                                           for f, s in runs.bare_magnitudes})
    return dict(figures={k: str(v) for k, v in paths.items()}, summaries=summaries,
                force=force, quick=quick, engine=base.simulation.engine)
