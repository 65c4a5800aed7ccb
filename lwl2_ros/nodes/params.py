"""Typed, validated node parameters (`Param`, `Params`): declared with type, range, choices and read-only
flag; bad values (start-up overrides included) are refused with a reason naming the value."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from lwl2_ros.core.errors import Lwl2Error

from .errors import NodeConfigError

_TYPES = {"bool": ParameterType.PARAMETER_BOOL, "int": ParameterType.PARAMETER_INTEGER,
          "double": ParameterType.PARAMETER_DOUBLE, "string": ParameterType.PARAMETER_STRING,
          "string_array": ParameterType.PARAMETER_STRING_ARRAY,
          "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY}
_UNSET = {"string_array": Parameter.Type.STRING_ARRAY, "double_array": Parameter.Type.DOUBLE_ARRAY}


@dataclass(frozen=True)
class Param:
    """One declared parameter: type (inferred from the default unless given), bounds, choices, a check."""

    name: str
    default: Any
    description: str
    kind: str = ""  # bool, int, double, string, string_array, double_array ("" = from the default)
    low: float | None = None  # inclusive bounds of int/double parameters (and of double_array items)
    high: float | None = None
    choices: tuple[str, ...] = ()
    check: Callable[[Any], str | None] | None = None  # returns why a value is bad, or None
    read_only: bool = False

    @property
    def type(self) -> str:
        if self.kind:
            return self.kind
        d = self.default
        if isinstance(d, bool):
            return "bool"
        if isinstance(d, int):
            return "int"
        if isinstance(d, float):
            return "double"
        if isinstance(d, str):
            return "string"
        if isinstance(d, list | tuple) and d and all(isinstance(x, str) for x in d):
            return "string_array"
        if isinstance(d, list | tuple) and d:
            return "double_array"
        raise NodeConfigError(f"parameter {self.name}: give kind= for the empty default {d!r}")

    def descriptor(self) -> ParameterDescriptor:
        desc = ParameterDescriptor(name=self.name, type=_TYPES[self.type], description=self.description,
                                   read_only=self.read_only)
        if self.choices:
            desc.additional_constraints = f"one of: {', '.join(self.choices)}"
        if self.type == "int" and (self.low is not None or self.high is not None):
            desc.integer_range = [IntegerRange(from_value=int(self.low if self.low is not None else -2**62),
                                               to_value=int(self.high if self.high is not None else 2**62), step=1)]
        elif self.type == "double" and (self.low is not None or self.high is not None):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(self.low if self.low is not None else -1e300),
                to_value=float(self.high if self.high is not None else 1e300), step=0.0)]
        return desc

    def validate(self, value: Any) -> str | None:
        """Why `value` is not acceptable for this parameter, or None."""
        kind = self.type
        if kind in ("int", "double"):
            if not np.isfinite(value):
                return f"{self.name} must be finite, got {value}"
            if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
                return f"{self.name}={value} is outside [{self.low}, {self.high}]"
        if kind == "double_array":
            arr = np.asarray(list(value), dtype=float)
            if not np.all(np.isfinite(arr)):
                return f"{self.name} has non-finite values: {list(value)}"
            if (self.low is not None and np.any(arr < self.low)) or (self.high is not None and np.any(arr > self.high)):
                return f"{self.name} values must be in [{self.low}, {self.high}], got {list(value)}"
        if self.choices:
            items = list(value) if kind == "string_array" else [value]
            bad = [v for v in items if v not in self.choices]
            if bad:
                return f"{self.name}: {bad[0]!r} is not one of {list(self.choices)}"
        return self.check(value) if self.check is not None else None


class Params:
    """The validated values of a node's parameters, kept current by a post-set callback.

    Every parameter is declared with its type, range and description; an on-set callback rejects bad
    values (start-up overrides from `--params-file`/`-p` included) with a reason naming the value.
    `cross_check(values) -> reason | None` sees all values at once (e.g. names that must agree).
    """

    def __init__(self, node: Node, specs: Sequence[Param],
                 cross_check: Callable[[dict[str, Any]], str | None] | None = None,
                 on_change: Callable[[set[str]], None] | None = None):
        self.node, self.cross_check, self.on_change = node, cross_check, None
        self.specs = {s.name: s for s in specs}
        self.values: dict[str, Any] = {s.name: _plain(s.default) for s in specs}
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)
        self._declaring = True  # the cross-check waits for every value (overrides of later ones included)
        for spec in specs:
            self._declare(spec)
        self._declaring = False
        reason = cross_check(dict(self.values)) if cross_check else None
        if reason:
            raise NodeConfigError(f"node {node.get_name()}: {reason}")
        self.on_change = on_change  # from now on (declaration itself is not a change)

    def _declare(self, spec: Param) -> None:
        empty = isinstance(spec.default, list | tuple) and not spec.default
        value = _UNSET[spec.type] if empty else spec.default
        try:
            param = self.node.declare_parameter(spec.name, value, spec.descriptor())
        except (InvalidParameterValueException, ParameterException) as err:
            raise NodeConfigError(f"node {self.node.get_name()}: parameter {spec.name}: {err}") from None
        if param.type_ != Parameter.Type.NOT_SET:
            self.values[spec.name] = _plain(param.value)

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        proposed = dict(self.values)
        for p in params:
            spec = self.specs.get(p.name)
            if spec is None or p.type_ == Parameter.Type.NOT_SET:
                continue
            reason = spec.validate(_plain(p.value))
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            proposed[p.name] = _plain(p.value)
        if self.cross_check is not None and not self._declaring and all(p.name in self.values for p in params):
            reason = self.cross_check(proposed)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _post_set(self, params: list[Parameter]) -> None:
        changed = set()
        for p in params:
            if p.name in self.specs and p.type_ != Parameter.Type.NOT_SET:
                self.values[p.name] = _plain(p.value)
                changed.add(p.name)
        if changed and self.on_change is not None:
            self.on_change(changed)

    def __getitem__(self, name: str) -> Any:
        return self.values[name]


def _plain(value: Any) -> Any:
    """Parameter values as plain Python (arrays become lists)."""
    if isinstance(value, list | tuple) or hasattr(value, "tolist"):
        return list(value.tolist() if hasattr(value, "tolist") else value)
    return value


def robot_param(default: str = "theo") -> Param:
    from lwl2_ros.core.robot.robot_spec import load_robot

    def known(name: str) -> str | None:
        try:
            load_robot(name)
        except Lwl2Error as err:
            return str(err)
        return None

    return Param("robot", default, "robot name (a folder in models/) or path to a robot folder", check=known,
                 read_only=True)


def period_param(what: str = "control") -> Param:
    return Param("control_period_s", 0.0, f"{what} period [s]; 0 = the robot's control period (robot.yaml)",
                 low=0.0, high=0.1, read_only=True)


def velocity_scale_param(what: str = "a command") -> Param:
    return Param("velocity_scale", 1.0, f"fraction of the URDF velocity limits {what} may use", low=0.01, high=1.0,
                 read_only=True)


def diagnostics_period_param() -> Param:
    return Param("diagnostics_period_s", 1.0, "period of the status on /diagnostics [s]", low=0.1, high=60.0)
