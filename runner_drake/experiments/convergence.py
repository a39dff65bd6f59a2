"""Convergence study: do the headline results depend on the plant's step,
contact approximation or foot mesh?

For every setting (time step x discrete contact approximation x foot mesh
resolution) the same probe experiments run: the normal trot, the paper's
220 N push with and without the reflex, a 150 N push and a 120 N push from
the left (default controller). Each gives its outcome (fell / recovered),
max |roll| and the reflex on/off times. The robust limit
(:mod:`.limit`) is measured for the settings named in ``limit_settings``
(it costs about a hundred simulations each).

A setting *agrees* with the finest one when, on every probe: the same
outcomes, max |roll| within 1 deg (for runs that stay up: a fallen run's max
roll is only where the fall check caught it), reflex on and off times within
one controller period; and, where both limits were measured, the limit
within 5 N. The fastest agreeing setting is the one to use by default
(docs/RESULTS.md: "Convergence").
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

from ..config import Scenario, with_overrides
from ..core.blocks import controller_period
from .runs import make_pool, push_scenario, run_many

#: Probe experiments: name -> scenario overrides on top of a push.
PROBES = {
    "trot": None,
    "push_220N": dict(magnitude=220.0, start=2.5),
    "push_220N_no_reflex": dict(magnitude=220.0, start=2.5, reflex=False),
    "push_150N": dict(magnitude=150.0, start=2.5),
    "push_120N_left": dict(magnitude=120.0, start=2.5, direction_deg=180.0),
}

ROLL_TOLERANCE_DEG = 1.0
LIMIT_TOLERANCE_N = 5.0


@dataclass(frozen=True)
class Setting:
    """A plant step and Drake's contact options; on MuJoCo (the base's
    simulation.engine) the step alone, MuJoCo's contact is the scenario's
    mujoco section."""
    time_step: float
    contact_approximation: str
    foot_mesh_resolution: float      # 0: the URDF's hint
    engine: str = "drake"
    substeps: int = 1                # MuJoCo's steps per plant step

    @property
    def key(self) -> str:
        if self.engine == "mujoco":
            return (f"{self.time_step * 1e3:g}ms/mujoco x{self.substeps} "
                    f"({self.time_step / self.substeps * 1e3:g} ms)")
        mesh = "urdf" if self.foot_mesh_resolution == 0 else f"{self.foot_mesh_resolution:g}"
        return f"{self.time_step * 1e3:g}ms/{self.contact_approximation}/mesh={mesh}"

    def apply(self, base: Scenario) -> Scenario:
        if self.engine == "mujoco":
            return with_overrides(base, **{"plant_config.time_step": self.time_step,
                                           "mujoco.substeps": self.substeps})
        return with_overrides(base, **{
            "plant_config.time_step": self.time_step,
            "plant_config.discrete_contact_approximation": self.contact_approximation,
            "robot.foot_mesh_resolution": self.foot_mesh_resolution})


def settings(time_steps=(0.0005, 0.001, 0.002, 0.005),
             approximations=("sap", "similar", "lagged"), meshes=(0.0,), engine="drake",
             substeps=(1,)):
    if engine == "mujoco":
        return [Setting(dt, "sap", 0.0, "mujoco", n)
                for dt, n in itertools.product(time_steps, substeps)]
    return [Setting(dt, a, m) for dt, a, m in itertools.product(time_steps, approximations, meshes)]


def probe_scenarios(base: Scenario, setting: Setting, trot_time: float = 6.0):
    s = setting.apply(base)
    out = {}
    for name, push in PROBES.items():
        if push is None:
            out[name] = with_overrides(s, **{"simulation.sim_time": trot_time,
                                             "push.enabled": False})
        else:
            out[name] = push_scenario(s, **push)
    return out


def probe_metrics(summary: dict) -> dict:
    roll = summary.get("roll_deg") or [None, None]
    return dict(
        fell=summary.get("fell"),
        recovered=summary.get("recovered"),
        diverged=summary.get("diverged"),
        error=summary.get("error"),
        max_abs_roll_deg=(max(abs(roll[0]), abs(roll[1])) if roll[0] is not None else None),
        reflex_on_time=summary.get("reflex_on_time"),
        reflex_off_time=summary.get("reflex_off_time"),
        real_time_factor=summary.get("real_time_factor"),
        wall_time=summary.get("wall_time"),
    )


def run_study(base: Scenario | None = None, setting_list=None, *, jobs: int = 2,
              limit_settings=(), progress=None) -> dict:
    """Runs every probe at every setting (and the limit where asked)."""
    from .limit import robust_limit
    base = base or Scenario()
    setting_list = list(setting_list or settings())
    wall0 = time.perf_counter()
    jobs_list = [(st, name, sc) for st in setting_list
                 for name, sc in probe_scenarios(base, st).items()]
    pool = make_pool(jobs)
    try:
        summaries = run_many([sc for _, _, sc in jobs_list], jobs=jobs, pool=pool,
                             progress=progress)
    finally:
        if pool is not None:
            pool.shutdown()
    rows = {}
    for (st, name, _), summary in zip(jobs_list, summaries):
        rows.setdefault(st.key, dict(setting=st.__dict__.copy(), probes={}))
        rows[st.key]["probes"][name] = probe_metrics(summary)
    for st in setting_list:
        row = rows[st.key]
        walls = [p["wall_time"] for p in row["probes"].values() if p["wall_time"]]
        sims = [p["real_time_factor"] * p["wall_time"] for p in row["probes"].values()
                if p["wall_time"] and p["real_time_factor"]]
        row["real_time_factor"] = sum(sims) / sum(walls) if walls else None
        if st in limit_settings or st.key in limit_settings:
            lim = robust_limit(st.apply(base), jobs=jobs)
            row["limit"] = lim["max_force"]
            row["limit_simulations"] = lim["simulations"]
    finest = min(setting_list, key=lambda st: (st.time_step / st.substeps,
                                               st.contact_approximation != "sap",
                                               -(st.foot_mesh_resolution or 1.0)))
    period = controller_period(base)
    for st in setting_list:
        rows[st.key]["agreement"] = compare(rows[finest.key], rows[st.key], period)
    agreeing = [st for st in setting_list if rows[st.key]["agreement"]["agrees"]]
    fastest = max(agreeing, key=lambda st: rows[st.key]["real_time_factor"] or 0.0,
                  default=None)
    return dict(finest=finest.key, fastest_agreeing=fastest.key if fastest else None,
                controller_period=period, rows=rows,
                wall_time=time.perf_counter() - wall0)


def compare(ref: dict, row: dict, period: float) -> dict:
    """Whether ``row`` agrees with ``ref`` (the finest setting), and why not."""
    reasons = []
    for name, r in ref["probes"].items():
        p = row["probes"][name]
        for key in ("fell", "recovered", "diverged"):
            if p[key] != r[key]:
                reasons.append(f"{name}: {key} {p[key]} (finest: {r[key]})")
        # A fallen run's max roll is where the fall check caught it (the
        # fall angle plus what the body rolled in one check period): compared
        # only when the robot stayed up in both.
        both_up = not p["fell"] and not r["fell"]
        if both_up and p["max_abs_roll_deg"] is not None and r["max_abs_roll_deg"] is not None:
            d = abs(p["max_abs_roll_deg"] - r["max_abs_roll_deg"])
            if d > ROLL_TOLERANCE_DEG:
                reasons.append(f"{name}: max abs roll differs by {d:.2f} deg")
        for key in ("reflex_on_time", "reflex_off_time"):
            if (p[key] is None) != (r[key] is None):
                reasons.append(f"{name}: {key} {p[key]} (finest: {r[key]})")
            elif p[key] is not None and abs(p[key] - r[key]) > period + 1e-9:
                reasons.append(f"{name}: {key} differs by {abs(p[key] - r[key]) * 1e3:.0f} ms")
    if "limit" in ref and "limit" in row:
        d = abs(ref["limit"] - row["limit"])
        if d > LIMIT_TOLERANCE_N:
            reasons.append(f"limit differs by {d:.0f} N")
    return dict(agrees=not reasons, reasons=reasons)


def table(study: dict) -> str:
    """A Markdown table of the study for docs/RESULTS.md."""
    head = ("| setting | RTF | trot roll | 220 N reflex | 220 N no reflex | 150 N | "
            "120 N left | limit | agrees |")
    lines = [head, "|" + "---|" * 9]

    def cell(p):
        out = "fell" if p["fell"] else ("recovered" if p["recovered"] else "upright")
        if p["max_abs_roll_deg"] is not None:
            out += f", {p['max_abs_roll_deg']:.1f} deg"
        if p["reflex_on_time"] is not None:
            off = p["reflex_off_time"]
            out += f", {p['reflex_on_time']:.3f}-{off:.3f} s" if off else f", {p['reflex_on_time']:.3f}- s"
        return out

    for key, row in study["rows"].items():
        pr = row["probes"]
        rtf = row["real_time_factor"]
        agree = "finest" if key == study["finest"] else (
            "yes" if row["agreement"]["agrees"] else "no: " + "; ".join(row["agreement"]["reasons"][:2]))
        lines.append(
            f"| {key} | {rtf:.2f} | {pr['trot']['max_abs_roll_deg']:.2f} | {cell(pr['push_220N'])} | "
            f"{cell(pr['push_220N_no_reflex'])} | {cell(pr['push_150N'])} | "
            f"{cell(pr['push_120N_left'])} | {row.get('limit', '')} | {agree} |")
    return "\n".join(lines)
