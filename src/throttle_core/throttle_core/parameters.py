"""Parameter schemas: one declaration serves the ROS nodes and the offline simulator.

Each node of the graph has a schema, a tuple of :class:`Param`.  A ROS node
declares its parameters from it (description, unit, range, read-only); the
offline simulator validates a scenario file's sections against the same
schema.  :func:`validate` checks a whole set of values at once and raises
:class:`ParameterError` naming the first bad value and why, so an update is
applied entirely or not at all.

Names follow the ROS convention of dotted groups (``speed_surface.lambda1``
would be ``lambda1`` on the ``speed_surface`` node) and carry their unit where
it could be ambiguous (``_s``, ``_rpm``, ``_deg``, ``_kg_s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping


class ParameterError(ValueError):
    """A parameter value that is of the wrong type, not finite, out of range or inconsistent."""


@dataclass(frozen=True)
class Param:
    """One parameter: its default (which fixes its type), description and bounds."""

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    read_only: bool = False
    #: exclusive bounds (``low < x``) instead of inclusive
    open_low: bool = False

    @property
    def kind(self) -> type:
        """The Python type of the value (list for arrays)."""
        if isinstance(self.default, bool):
            return bool
        if isinstance(self.default, (list, tuple)):
            return list
        return type(self.default)

    def check(self, value):
        """Return ``value`` converted to this parameter's type, or raise ParameterError."""
        kind = self.kind
        if kind is bool:
            if not isinstance(value, bool):
                raise ParameterError(f"{self.name}: expected true/false, got {value!r}")
            return value
        if kind is str:
            if not isinstance(value, str):
                raise ParameterError(f"{self.name}: expected a string, got {value!r}")
            if self.choices and value not in self.choices:
                raise ParameterError(
                    f"{self.name}: '{value}' is not one of {', '.join(self.choices)}"
                )
            return value
        if kind is list:
            if not isinstance(value, (list, tuple)):
                raise ParameterError(f"{self.name}: expected a list of numbers, got {value!r}")
            return [self._number(v, float) for v in value]
        return self._number(value, kind)

    def _number(self, value, kind):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{self.name}: expected a number, got {value!r}")
        if kind is int and not float(value).is_integer():
            raise ParameterError(f"{self.name}: expected a whole number, got {value!r}")
        if kind is float and isinstance(value, int):
            # ROS types parameters strictly: a file saying `10` for a double is
            # refused by the node, so the offline loader refuses it too.
            raise ParameterError(
                f"{self.name}: expected a floating-point number, got the integer "
                f"{value!r} (write {value}.0)"
            )
        value = kind(value)
        if not math.isfinite(value):
            raise ParameterError(f"{self.name}: {value} is not a finite number")
        if self.low is not None and (value <= self.low if self.open_low else value < self.low):
            sign = ">" if self.open_low else ">="
            raise ParameterError(
                f"{self.name}: {value} is out of range, it must be {sign} {self.low}"
            )
        if self.high is not None and value > self.high:
            raise ParameterError(f"{self.name}: {value} is out of range, it must be <= {self.high}")
        return value


@dataclass(frozen=True)
class Schema:
    """The parameters of one node, with cross-parameter checks."""

    node: str
    params: tuple
    #: callables ``check(values) -> str | None`` returning a reason when inconsistent
    rules: tuple = field(default_factory=tuple)

    def __post_init__(self):
        names = [p.name for p in self.params]
        if len(names) != len(set(names)):
            raise ValueError(f"schema {self.node} declares a parameter twice")

    def __getitem__(self, name) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def defaults(self) -> dict:
        """Every parameter at its default."""
        return {
            p.name: (list(p.default) if isinstance(p.default, (list, tuple)) else p.default)
            for p in self.params
        }

    def validate(self, values: Mapping[str, Any], base: Mapping[str, Any] | None = None) -> dict:
        """Validate ``values`` on top of ``base`` (defaults if None); return the merged set.

        Unknown names are rejected, so a misspelt key in a scenario file is
        caught instead of silently ignored.
        """
        merged = dict(self.defaults() if base is None else base)
        known = {p.name: p for p in self.params}
        for name, value in values.items():
            if name not in known:
                raise ParameterError(f"{self.node}: unknown parameter '{name}'")
            merged[name] = known[name].check(value)
        for rule in self.rules:
            reason = rule(merged)
            if reason:
                raise ParameterError(f"{self.node}: {reason}")
        return merged
