"""The commands that show the model rather than run it: the diagram (drawn with
Graphviz) and the resolved scenario (config)."""

from __future__ import annotations

from ..config import with_overrides
from .scenarios import _reflex_overrides, _scenario


def cmd_diagram(args) -> int:
    from ..visual import render_diagram
    scenario = _scenario(args)
    if scenario.simulation.engine != "drake":
        from ..errors import ConfigError
        raise ConfigError(f"simulation.engine = {scenario.simulation.engine!r}: diagram draws "
                          "Drake's block diagram (the engine is 'drake')")
    over = _reflex_overrides(args)
    if not args.fused and scenario.simulation.implementation == "fused":
        # The drawing shows the paper's modules: the block diagram whose
        # work the fused controller does inside one system.
        over["simulation.implementation"] = "diagram"
    if over:
        scenario = with_overrides(scenario, **over)
    path = render_diagram(scenario, args.out, max_depth=args.max_depth)
    print(path)
    return 0


def cmd_config(args) -> int:
    """The scenario the other commands would run (--scenario, then --set),
    as YAML with each field's meaning, unit and range; it loads back as a
    scenario file."""
    from ..config import describe_scenario
    print(describe_scenario(_scenario(args)), end="")
    return 0
