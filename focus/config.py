"""Typed configuration: YAML blocks merged over a base, then built into frozen dataclasses.

Every key is checked: an unknown key, a missing key, a value of the wrong type or outside its
range (`Bounds`, attached with `typing.Annotated`) raises a `ConfigError` that names it (dotted
path). Floats must be finite.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import types
import typing
from pathlib import Path
from typing import Annotated, Any, TypeVar

import yaml

from focus.errors import ConfigError

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"

T = TypeVar("T")


@dataclasses.dataclass(frozen=True)
class Bounds:
    """The range of a config number: `low <= value <= high`; `low` excluded when `open_low`."""

    low: float | None = None
    high: float | None = None
    open_low: bool = False

    def check(self, value: float, where: str) -> None:
        below = self.low is not None and (value <= self.low if self.open_low else value < self.low)
        above = self.high is not None and value > self.high
        if below or above:
            raise ConfigError(f"config key '{where}' must be {self.describe()}, got {value!r}")

    def describe(self) -> str:
        low = "" if self.low is None else f"{'>' if self.open_low else '>='} {self.low:g}"
        high = "" if self.high is None else f"<= {self.high:g}"
        return " and ".join(part for part in (low, high) if part)


PositiveInt = Annotated[int, Bounds(low=1)]
NonNegativeInt = Annotated[int, Bounds(low=0)]
PositiveFloat = Annotated[float, Bounds(low=0.0, open_low=True)]
NonNegativeFloat = Annotated[float, Bounds(low=0.0)]
UnitFloat = Annotated[float, Bounds(low=0.0, high=1.0)]  # a fraction or probability


def read_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ConfigError(f"cannot read config {path}: {err}") from err
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return data


def merge(base: dict[str, Any], overrides: dict[str, Any], where: str = "") -> dict[str, Any]:
    """`base` with `overrides` applied recursively; overriding an unknown key is an error."""
    merged = copy.deepcopy(base)
    for key, value in overrides.items():
        if key not in merged:
            raise ConfigError(f"unknown config key '{where}{key}'; known: {sorted(merged)}")
        if isinstance(merged[key], dict) and isinstance(value, dict):
            merged[key] = merge(merged[key], value, f"{where}{key}.")
        else:
            merged[key] = value
    return merged


def union(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """`base` with `extra` applied recursively, new keys allowed (overlays of overlays, checked
    when the result is merged into a config)."""
    merged = copy.deepcopy(base)
    for key, value in extra.items():
        if isinstance(merged.get(key), dict) and isinstance(value, dict):
            merged[key] = union(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _coerce(kind: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(kind)
    if origin is Annotated:
        base, *extras = typing.get_args(kind)
        result = _coerce(base, value, where)
        for bounds in extras:
            bounds.check(result, where)
        return result
    if dataclasses.is_dataclass(kind):
        return value if isinstance(value, kind) else build(kind, value, where)
    if origin is tuple:
        args = typing.get_args(kind)
        if not isinstance(value, list | tuple):
            raise ConfigError(f"config key '{where}' must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"config key '{where}' needs {len(args)} items, got {value!r}")
        pairs = enumerate(zip(args, value, strict=True))
        return tuple(_coerce(a, v, f"{where}[{i}]") for i, (a, v) in pairs)
    if origin in (typing.Union, types.UnionType):
        options = [o for o in typing.get_args(kind) if o is not type(None)]
        if value is None and len(options) < len(typing.get_args(kind)):
            return None
        if len(options) == 1:  # `X | None` with a value: X's own error names what is wrong
            return _coerce(options[0], value, where)
        for option in options:
            try:
                return _coerce(option, value, where)
            except ConfigError:
                continue
        raise ConfigError(f"config key '{where}' has an invalid value {value!r}")
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"config key '{where}' must be a mapping, got {value!r}")
        return dict(value)
    if origin is typing.Literal:
        if value not in typing.get_args(kind):
            raise ConfigError(
                f"config key '{where}' must be one of {list(typing.get_args(kind))}, got {value!r}"
            )
        return value
    if kind is float and isinstance(value, int | float) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise ConfigError(f"config key '{where}' must be a finite number, got {value!r}")
        return float(value)
    if kind is type(None) and value is None:
        return None
    if kind in (int, str, bool) and type(value) is kind:
        return value
    name = getattr(kind, "__name__", kind)
    raise ConfigError(f"config key '{where}' must be {name}, got {value!r}")


def build(cls: type[T], data: Any, where: str = "") -> T:
    """Builds dataclass `cls` from a mapping, strictly."""
    if not isinstance(data, dict):
        raise ConfigError(f"config key '{where or cls.__name__}' must be a mapping")
    hints = typing.get_type_hints(cls, include_extras=True)
    names = {f.name for f in dataclasses.fields(cls)}
    prefix = f"{where}." if where else ""
    unknown = set(data) - names
    if unknown:
        raise ConfigError(f"unknown config key(s) {sorted(f'{prefix}{k}' for k in unknown)}")
    missing = names - set(data)
    if missing:
        raise ConfigError(f"missing config key(s) {sorted(f'{prefix}{k}' for k in missing)}")
    values = {name: _coerce(hints[name], data[name], f"{prefix}{name}") for name in names}
    return cls(**values)


def to_dict(config: Any) -> dict[str, Any]:
    """A plain, YAML-friendly dict of a config dataclass (tuples become lists)."""

    def plain(value: Any) -> Any:
        if isinstance(value, tuple | list):
            return [plain(v) for v in value]
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        return value

    return plain(dataclasses.asdict(config))
