"""The scenario a command runs: the --scenario file with --set and the
command's flags written into its fields."""

from __future__ import annotations

from ..config import ConfigError, Scenario, load_scenario, set_overrides, with_overrides

# (argument, scenario key) of the flags that set one field when given.
PUSH_FIELDS = (("force", "push.magnitude"), ("start", "push.start"),
               ("duration", "push.duration"), ("direction", "push.direction_deg"))
GRID_FIELDS = (("forces", "sweep.forces"), ("directions", "sweep.directions_deg"),
               ("phases", "sweep.phases"), ("durations", "sweep.durations"),
               ("reflex", "sweep.reflex"), ("strategies", "sweep.strategies"),
               ("replicas", "sweep.replicas"))


def _set_keys(args) -> dict:
    """key -> value of the --set overrides (a bad item is an error)."""
    return set_overrides(args.set)


def _given(args, fields) -> dict:
    """The fields whose flag the command has and was given. A flag and a
    --set of the same field together are an error naming both."""
    over = {}
    set_keys = _set_keys(args)
    for flag, key in fields:
        value = getattr(args, flag, None)
        if value is not None:
            if key in set_keys:
                raise ConfigError(
                    f"--{flag.replace('_', '-')} and --set {key} both set {key}: "
                    "give one of them")
            over[key] = value
    return over


def _scenario(args) -> Scenario:
    """--scenario (or the defaults), then --set and --sim-time."""
    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    overrides = _set_keys(args)
    overrides.update(_given(args, (("sim_time", "simulation.sim_time"),)))
    return with_overrides(scenario, **overrides) if overrides else scenario


def _reflex_overrides(args) -> dict:
    """--no-reflex / --strategy as scenario fields (each strategy brings its
    own trigger unless the scenario sets reflex.trigger)."""
    over = {}
    if args.no_reflex:
        over["reflex.enabled"] = False
    if args.strategy:
        over["reflex.strategy"] = args.strategy
    return over


def _push_overrides(args) -> dict:
    """The push flags the command has and the reflex flags, as fields."""
    return {**_given(args, PUSH_FIELDS), **_reflex_overrides(args)}


def _file_sets(args, key: str) -> bool:
    """Whether the --scenario file itself gives ``key`` (a dotted name)."""
    if not args.scenario:
        return False
    from pydrake.common.yaml import yaml_load
    try:
        node = yaml_load(filename=str(args.scenario))
    except Exception:            # load_scenario reports the parse error
        return False
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


def _push_scenario(args) -> Scenario:
    """The push experiment: the push on, 8 s simulated unless --sim-time,
    --set or the scenario file gives the time (a file starts from the
    command's defaults in every field it does not set)."""
    over = {"push.enabled": True, **_push_overrides(args)}
    if (args.sim_time is None and "simulation.sim_time" not in _set_keys(args)
            and not _file_sets(args, "simulation.sim_time")):
        over["simulation.sim_time"] = 8.0
    return with_overrides(_scenario(args), **over)


def _batch_scenario(args) -> Scenario:
    """The scenario of a command that runs many pushes (limit, sweep, map,
    ablation, robustness): each run ends once its outcome is known
    (simulation.stop_on_outcome) unless --set or the scenario file says
    otherwise."""
    scenario = _scenario(args)
    key = "simulation.stop_on_outcome"
    if key in _set_keys(args) or _file_sets(args, key):
        return scenario
    return with_overrides(scenario, **{key: True})


def _sweep_scenario(args) -> Scenario:
    """The scenario with the grid flags written into its ``sweep`` section."""
    if args.sim_time is not None:
        raise ConfigError("--sim-time does not apply to sweeps: each run ends "
                          "sweep.after seconds after its push (--set sweep.after=S)")
    scenario = _batch_scenario(args)
    over = _given(args, GRID_FIELDS)
    return with_overrides(scenario, **over) if over else scenario
