"""Scenarios from YAML and ``--set`` overrides, and back to text."""

import copy
import dataclasses
from pathlib import Path
from typing import Any

from pydrake.common.yaml import yaml_dump_typed, yaml_load

from ..errors import ConfigError
from .fields import _convert, _is_drake_config, _range_text, parse_scalar
from .scenario import DRAKE_FIELDS, Scenario, validate

def set_overrides(items) -> dict:
    """key -> value of ``--set KEY=VALUE`` items (values read by
    :func:`parse_scalar`); an item without ``=`` is an error."""
    overrides = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        overrides[key.strip()] = parse_scalar(value.strip())
    return overrides


def load_scenario(filename: str | Path | None = None, *, data: str | None = None,
                  schema=Scenario, base=None):
    """Loads a scenario from a YAML file or string (parsed by
    pydrake.common.yaml) and validates it. The fields the YAML does not give
    keep ``base``'s values (default: the schema's defaults)."""
    if filename is not None:
        if not Path(filename).is_file():
            raise ConfigError(f"scenario file {str(filename)!r} does not exist")
    try:
        if filename is not None:
            raw = yaml_load(filename=str(filename))
        elif data is not None:
            raw = yaml_load(data=data)
        else:
            raw = {}
    except Exception as e:   # PyYAML's and pydrake's parse errors
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise ConfigError(
            f"{filename or 'scenario'}: not valid YAML{where}: {first}") from None
    return validate(_convert(schema, with_robot_defaults(schema, raw, base), "", base))


def scenario_from_dict(raw: dict[str, Any], schema=Scenario):
    """Builds a scenario from a nested dict with the same checks as YAML."""
    return validate(_convert(schema, with_robot_defaults(schema, raw, None), ""))


def with_robot_defaults(schema, raw, base):
    """``raw`` (nested YAML data for ``schema`` over ``base``) with, when it
    switches robot.model away from ``base``'s (default 'runner'), every
    robot-dependent field it does not set taken from the new model's
    defaults (robots/*.py ``defaults``; a field only another model sets
    returns to the schema's default). Otherwise ``raw`` itself."""
    if schema is not Scenario or not isinstance(raw, dict):
        return raw
    robot = raw.get("robot")
    if not isinstance(robot, dict) or "model" not in robot:
        return raw
    from ..robots import ROBOT_MODELS, description
    new = robot["model"]
    old = base.robot.model if base is not None else Scenario().robot.model
    if new == old or new not in ROBOT_MODELS:
        return raw
    schema_default = Scenario()
    target = description(new).defaults(schema_default)
    keys = set(target)
    for name in ROBOT_MODELS:
        if name != new:
            keys |= set(description(name).defaults(schema_default))
    out = copy.deepcopy(raw)
    for key in sorted(keys):
        *sections, last = key.split(".")
        node = out
        for part in sections:
            node = node.setdefault(part, {})
        if last in node:
            continue
        if key in target:
            node[last] = target[key]
        else:
            value = schema_default
            for part in key.split("."):
                value = getattr(value, part)
            node[last] = copy.deepcopy(value)
    return out


def dump_scenario(scenario) -> str:
    """The scenario as YAML (round-trips through :func:`load_scenario`)."""
    return yaml_dump_typed(scenario)


def with_overrides(config, **dotted: Any):
    """A copy of ``config`` (a Scenario or one of its sections) with fields
    replaced, e.g. ``with_overrides(s, **{"simulation.sim_time": 2.0})``;
    validated."""
    raw: dict = {}
    for key, value in dotted.items():
        node = raw
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"unknown key {key!r}")
        node[parts[-1]] = value
    try:
        raw = with_robot_defaults(type(config), raw, config)
        return validate(_convert(type(config), raw, "", config))
    except ConfigError as e:
        if "unknown key" in str(e) or "must be a mapping" in str(e):
            raise ConfigError(f"{e} (in the override of {', '.join(dotted)})") from None
        raise


def _yaml_scalar(value) -> str:
    import json
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (int, list)):
        return json.dumps(value)
    return json.dumps(str(value))


def describe_scenario(scenario) -> str:
    """The whole scenario as YAML that loads back to it, each field with its
    meaning, unit and allowed range as a comment (``runner-drake config``)."""
    lines: list[str] = []

    def comment(meta) -> str:
        parts = [meta.get("doc", "")]
        if meta.get("choices") or meta.get("lo") is not None or meta.get("hi") is not None:
            parts.append(_range_text(meta))
        text = "; ".join(p for p in parts if p)
        return f"  # {text}" if text else ""

    def section(config, indent: str, name: str):
        if _is_drake_config(type(config)):
            lines.append(f"{indent}{name}:  # Drake's {type(config).__name__}")
            checks = DRAKE_FIELDS.get(name, {})
            for f in type(config).__fields__:
                value = getattr(config, f.name)
                lines.append(f"{indent}  {f.name}: {_yaml_scalar(value)}"
                             f"{comment(checks.get(f.name, {}))}")
            return
        doc = (type(config).__doc__ or "").strip().splitlines()[0]
        lines.append(f"{indent}{name}:  # {doc}" if name else f"# {doc}")
        inner = indent + "  " if name else indent
        for f in dataclasses.fields(config):
            value = getattr(config, f.name)
            if dataclasses.is_dataclass(value) or _is_drake_config(type(value)):
                section(value, inner, f.name)
            else:
                lines.append(f"{inner}{f.name}: {_yaml_scalar(value)}{comment(f.metadata)}")

    section(scenario, "", "")
    return "\n".join(lines) + "\n"
