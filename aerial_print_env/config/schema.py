"""Strict loading of plain mappings (parsed YAML) into frozen, validated dataclasses.

Every config section is a frozen dataclass whose fields may carry bounds and choices in their
metadata (see :func:`bounded` and :func:`choice`). :func:`from_mapping` builds one from a dict and
refuses unknown keys, wrong types and out-of-range values with an error that names the dotted key
and the value, so that a typo in a YAML file never passes silently.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path
from typing import Any, Mapping, TypeVar

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value is unknown, of the wrong type, or out of range."""


def bounded(
    default: Any,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    doc: str = "",
) -> Any:
    """A dataclass field with numeric bounds, checked on load and on construction."""
    return dataclasses.field(
        default=default,
        metadata={"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "doc": doc},
    )


def choice(default: str, options: tuple[str, ...], doc: str = "") -> Any:
    """A string field restricted to ``options``."""
    return dataclasses.field(default=default, metadata={"choices": options, "doc": doc})


def flag(default: bool, doc: str = "") -> Any:
    """A true/false field (YAML ``true``/``false`` only: ``1`` or ``"yes"`` is refused on load)."""
    return dataclasses.field(default=default, metadata={"doc": doc})


def nested(factory: Any) -> Any:
    """A field holding another config dataclass, built with its defaults."""
    return dataclasses.field(default_factory=factory)


def _check_number(key: str, value: float, meta: Mapping[str, Any]) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"config key '{key}' must be finite, got {value!r}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None and (value < lo or (meta.get("lo_open") and value == lo)):
        op = ">" if meta.get("lo_open") else ">="
        raise ConfigError(f"config key '{key}' must be {op} {lo}, got {value!r}")
    if hi is not None and (value > hi or (meta.get("hi_open") and value == hi)):
        op = "<" if meta.get("hi_open") else "<="
        raise ConfigError(f"config key '{key}' must be {op} {hi}, got {value!r}")


def validate(obj: Any, prefix: str = "") -> None:
    """Check the bounds and choices of every field of a config dataclass (recursively)."""
    for f in dataclasses.fields(obj):
        key = f"{prefix}{f.name}"
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            validate(value, key + ".")
            continue
        if "choices" in f.metadata and value not in f.metadata["choices"]:
            raise ConfigError(
                f"config key '{key}' must be one of {list(f.metadata['choices'])}, got {value!r}"
            )
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            _check_number(key, value, f.metadata)
        elif isinstance(value, tuple):
            for i, item in enumerate(value):
                if dataclasses.is_dataclass(item):
                    validate(item, f"{key}[{i}].")
                elif isinstance(item, (int, float)) and not isinstance(item, bool):
                    _check_number(f"{key}[{i}]", item, f.metadata)


def _convert(key: str, tp: Any, value: Any) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(key, arg, value)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if errors else f"config key '{key}' has an invalid value {value!r}")
    if origin is typing.Literal:
        if value not in typing.get_args(tp):
            raise ConfigError(
                f"config key '{key}' must be one of {list(typing.get_args(tp))}, got {value!r}"
            )
        return value
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"config key '{key}' must be a mapping, got {value!r}")
        return _build(tp, value, key + ".")
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"config key '{key}' must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(f"{key}[{i}]", args[0], v) for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"config key '{key}' must have {len(args)} items, got {value!r}")
        return tuple(_convert(f"{key}[{i}]", a, v) for i, (a, v) in enumerate(zip(args, value)))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"config key '{key}' must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"config key '{key}' must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"config key '{key}' must be a number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"config key '{key}' must be a string, got {value!r}")
        return value
    return value


def _build(cls: type[T], data: Mapping[str, Any], prefix: str) -> T:
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(
            f"unknown config key '{prefix}{unknown[0]}' (known keys of '{prefix.rstrip('.') or cls.__name__}':"
            f" {', '.join(sorted(names))})"
        )
    kwargs = {k: _convert(prefix + k, hints[k], v) for k, v in data.items()}
    obj = cls(**kwargs)
    validate(obj, prefix)
    return obj


def from_mapping(cls: type[T], data: Mapping[str, Any] | None) -> T:
    """Build the config dataclass ``cls`` from a mapping, refusing unknown or invalid keys."""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"a config must be a mapping at the top level, got {type(data).__name__}")
    return _build(cls, data, "")


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML file into a dict (an empty file is an empty dict)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    with path.open() as fh:
        data = yaml.safe_load(fh)
    return {} if data is None else data


def to_mapping(obj: Any) -> dict[str, Any]:
    """The plain-dict form of a config dataclass (tuples become lists), for YAML/JSON output."""

    def plain(v: Any) -> Any:
        if dataclasses.is_dataclass(v):
            return {f.name: plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, tuple):
            return [plain(x) for x in v]
        return v

    return plain(obj)


def merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """Deep-merge ``override`` into ``base`` (mappings merge, everything else replaces)."""
    out = dict(base)
    for k, v in override.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def parse_override(text: str) -> dict[str, Any]:
    """``"ppo.n_steps=256"`` -> ``{"ppo": {"n_steps": 256}}`` (the value parsed as YAML): a
    command line's ``--set KEY=VALUE``."""
    if "=" not in text:
        raise ConfigError(f"an override must look like key=value, got {text!r}")
    key, raw = text.split("=", 1)
    if not key.strip():
        raise ConfigError(f"an override needs a key before '=', got {text!r}")
    value: Any = yaml.safe_load(raw) if raw.strip() else ""
    for part in reversed(key.strip().split(".")):
        value = {part: value}
    return value
