"""Typed fields: a parameter with its unit, range and doc (``_param``), the
checks of a value against them, and the conversion of plain YAML data into
the dataclass schemas and back (``to_raw``), for any schema."""

import copy
import dataclasses
import math
import typing
from dataclasses import field

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from ..errors import ConfigError

def _param(default, *, lo=None, hi=None, lo_open=False, hi_open=False,
           choices=None, doc=""):
    """A dataclass field with a documented allowed range (or set of choices)."""
    meta = dict(lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                choices=choices, doc=doc)
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: _deepcopy(d),
                     metadata=meta)
    return field(default=default, metadata=meta)


def _deepcopy(value):
    if isinstance(value, list):
        return [_deepcopy(v) for v in value]
    if isinstance(value, dict):
        return {k: _deepcopy(v) for k, v in value.items()}
    return value


def _range_text(meta) -> str:
    if meta.get("choices"):
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo, hi = meta.get("lo"), meta.get("hi")
    left = "(" if (lo is None or meta.get("lo_open")) else "["
    right = ")" if (hi is None or meta.get("hi_open")) else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    return f"in {left}{lo_s}, {hi_s}{right}"


def _check_scalar(name: str, value, meta) -> None:
    if meta.get("choices"):
        if value not in meta["choices"]:
            raise ConfigError(
                f"{name} = {value!r} is not allowed: must be "
                f"{_range_text(meta)}")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    if not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r} is not finite: must be "
                          f"{_range_text(meta)}")
    lo, hi = meta.get("lo"), meta.get("hi")
    bad = False
    if lo is not None:
        bad |= value <= lo if meta.get("lo_open") else value < lo
    if hi is not None:
        bad |= value >= hi if meta.get("hi_open") else value > hi
    if bad:
        raise ConfigError(f"{name} = {value!r} is out of range: must be "
                          f"{_range_text(meta)}")


class _Section:
    """A config section: ``check()`` holds its cross-field rules, run by
    :func:`validate` after every field's range."""

    def check(self) -> None:
        """Cross-field checks; sections override."""


def flat_raw(raw: dict, prefix: str = "") -> dict:
    """A nested dict (to_raw's) as dotted name -> value."""
    out = {}
    for key, value in raw.items():
        if isinstance(value, dict):
            out.update(flat_raw(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def to_raw(config) -> dict:
    """The plain nested dict of a scenario or section (Drake's configs as
    dicts of their fields): what :func:`scenario_from_dict` takes."""
    if _is_drake_config(type(config)):
        return {f.name: getattr(config, f.name) for f in type(config).__fields__}
    out = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value) or _is_drake_config(type(value)):
            value = to_raw(value)
        elif isinstance(value, list):
            value = _deepcopy(value)
        out[f.name] = value
    return out



def _is_drake_config(schema) -> bool:
    return schema in (MultibodyPlantConfig, SimulatorConfig)


def _convert_scalar(schema, data, name: str):
    if schema is bool:
        if not isinstance(data, bool):
            raise ConfigError(f"{name} must be true or false, got {data!r}")
        return data
    if schema is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise ConfigError(f"{name} must be an integer, got {data!r}")
        return data
    if schema is float:
        if isinstance(data, str):     # YAML 1.1 reads 1e3 as a string
            try:
                return float(data)
            except ValueError:
                pass
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise ConfigError(f"{name} must be a number, got {data!r}")
        return float(data)
    if schema is str:
        if not isinstance(data, str):
            raise ConfigError(f"{name} must be a string, got {data!r}")
        return data
    raise ConfigError(f"{name}: unsupported type {schema!r}")


def _mapping(data, path: str, allowed) -> dict:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path.rstrip('.') or 'scenario'} must be a mapping, got "
                          f"{type(data).__name__}")
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        import difflib
        where = path.rstrip(".") or "scenario"
        near = [f"{path}{m}" for u in unknown
                for m in difflib.get_close_matches(str(u), list(allowed), n=2, cutoff=0.6)]
        hint = f" (did you mean {' or '.join(map(repr, near))}?)" if near else ""
        raise ConfigError(
            f"unknown key(s) {', '.join(repr(f'{path}{u}') for u in unknown)} "
            f"in {where}{hint}: allowed keys are {', '.join(sorted(allowed))}")
    return data


def _convert(schema, data, path: str, default=None):
    """Builds an instance of ``schema`` from untyped YAML data; the fields
    the data does not give keep ``default``'s (or the schema's) values."""
    if dataclasses.is_dataclass(schema):
        fields = {f.name: f for f in dataclasses.fields(schema)}
        data = _mapping(data, path, fields)
        hints = typing.get_type_hints(schema)
        kwargs = {}
        for name, value in data.items():
            sub_default = None
            if default is not None:
                sub_default = getattr(default, name)
            elif _is_drake_config(hints[name]):
                sub_default = fields[name].default_factory()
            if not (dataclasses.is_dataclass(hints[name]) or _is_drake_config(hints[name])):
                sub_default = None
            kwargs[name] = _convert(hints[name], value, f"{path}{name}.", sub_default)
        if default is not None:
            return dataclasses.replace(default, **kwargs)
        return schema(**kwargs)
    if _is_drake_config(schema):
        types = {f.name: f.type for f in schema.__fields__}
        data = _mapping(data, path, types)
        out = copy.deepcopy(default) if default is not None else schema()
        for name, value in data.items():
            setattr(out, name, _convert_scalar(types[name], value, f"{path}{name}"))
        return out
    if typing.get_origin(schema) is list:
        if not isinstance(data, list):
            raise ConfigError(f"{path.rstrip('.')} must be a list, got {data!r}")
        (item,) = typing.get_args(schema)
        return [_convert(item, v, path) for v in data]
    return _convert_scalar(schema, data, path.rstrip("."))


def _check_value(name: str, value, meta) -> None:
    if isinstance(value, list):
        flat = [v for row in value for v in row] if value and isinstance(value[0], list) \
            else value
        for v in flat:
            _check_scalar(name, v, meta)
    else:
        _check_scalar(name, value, meta)


def parse_scalar(text: str):
    """A command-line or CSV value: true/false (any case) as bool, then int,
    then float, else the string itself."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text
