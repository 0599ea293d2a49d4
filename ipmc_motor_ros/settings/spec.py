"""A parameter's spec: type, range or choices, unit, description; ROS-free.

Made from a settings field (:mod:`.schema`): the nodes declare their parameters from
these (``ros/params.py`` turns one into the ParameterDescriptor rclpy enforces), the live
view (:mod:`ipmc_motor_ros.live`) checks a client's change with the same objects, without
a ROS install.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..model.errors import excerpt

#: The kinds of parameter, by rcl_interfaces ParameterType constant name.
KINDS = {
    'double': 'PARAMETER_DOUBLE',
    'integer': 'PARAMETER_INTEGER',
    'string': 'PARAMETER_STRING',
    'bool': 'PARAMETER_BOOL',
    'double_array': 'PARAMETER_DOUBLE_ARRAY',
    'string_array': 'PARAMETER_STRING_ARRAY',
}


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: type, range or choices, read-only flag, unit and description."""

    name: str
    kind: str                      # a key of KINDS
    description: str
    unit: str = ''
    low: float | None = None       # inclusive range of a double or an integer
    high: float | None = None
    step: int = 0                  # integer range step (0: any)
    choices: tuple[str, ...] = ()  # allowed values of a string parameter
    read_only: bool = False
    length: int = 0                # required length of an array (0: any, not empty)
    elem_low: float | None = None  # element range of a double array
    elem_high: float | None = None
    model_default: str = ''        # dotted MotorConfig attribute giving the default
    blank_entries: bool = False    # a string array whose '' entries mean nothing (ROS
    #                                parameter files cannot hold an empty list)

    def descriptor(self) -> Any:
        """Return the ParameterDescriptor rclpy enforces (type, range, read-only)."""
        from rcl_interfaces.msg import (
            FloatingPointRange,
            IntegerRange,
            ParameterDescriptor,
            ParameterType,
        )
        text = self.description + (f' [{self.unit}]' if self.unit else '')
        extra = []
        if self.choices:
            extra.append('one of: ' + ', '.join(self.choices))
        if self.length:
            extra.append(f'exactly {self.length} values')
        if self.elem_low is not None or self.elem_high is not None:
            extra.append(f'each value in [{self.elem_low}, {self.elem_high}]')
        d = ParameterDescriptor(name=self.name, type=getattr(ParameterType, KINDS[self.kind]),
                                description=text, additional_constraints='; '.join(extra),
                                read_only=self.read_only)
        if self.kind == 'double' and (self.low is not None or self.high is not None):
            d.floating_point_range = [FloatingPointRange(
                from_value=float(-math.inf if self.low is None else self.low),
                to_value=float(math.inf if self.high is None else self.high), step=0.0)]
        if self.kind == 'integer' and (self.low is not None or self.high is not None):
            d.integer_range = [IntegerRange(
                from_value=int(-2**62 if self.low is None else self.low),
                to_value=int(2**62 if self.high is None else self.high), step=self.step)]
        return d

    def check(self, value: Any) -> str:
        """Return '' when ``value`` is allowed, else the reason it is not."""
        return getattr(self, f'_check_{self.kind}')(value)  # type: ignore[no-any-return]

    def _check_double(self, value: Any) -> str:
        if isinstance(value, bool) or not isinstance(value, float):
            hint = ' (write it with a dot, e.g. 1.0)' if isinstance(value, int) else ''
            return f'{self.name}: expected a double, got {excerpt(value)}{hint}'
        if not math.isfinite(value):
            return f'{self.name}: {excerpt(value)} is not finite'
        return self._range(value)

    def _check_integer(self, value: Any) -> str:
        if isinstance(value, bool) or not isinstance(value, int):
            return f'{self.name}: expected an integer, got {excerpt(value)}'
        msg = self._range(value)
        if not msg and self.step and self.low is not None and (value - self.low) % self.step:
            msg = f'{self.name}: {value} not in steps of {self.step} from {self.low}'
        return msg

    def _check_string(self, value: Any) -> str:
        if not isinstance(value, str):
            return f'{self.name}: expected a string, got {excerpt(value)}'
        if self.choices and value not in self.choices:
            return f'{self.name}: {excerpt(value)} is not one of {list(self.choices)}'
        return ''

    def _check_bool(self, value: Any) -> str:
        return '' if isinstance(value, bool) else f'{self.name}: expected true/false'

    def _items(self, value: Any) -> tuple[list[Any], str]:
        """Return an array's entries, or why it is not an array of the allowed length."""
        try:
            items = list(value)
        except TypeError:
            return [], f'{self.name}: expected a list, got {excerpt(value)}'
        if not items:
            return [], f'{self.name}: the list is empty'
        if self.length and len(items) != self.length:
            return [], f'{self.name}: {len(items)} values, expected {self.length}'
        return items, ''

    def _check_string_array(self, value: Any) -> str:
        items, why = self._items(value)
        if why:
            return why
        if self.blank_entries:
            items = [s for s in items if s != '']
            if not all(isinstance(s, str) for s in items):
                return f'{self.name}: every entry must be a string'
        if not all(isinstance(s, str) and s for s in items):
            return f'{self.name}: every entry must be a non-empty string'
        if len(set(items)) != len(items):
            return f'{self.name}: entries must be unique, got {excerpt(items)}'
        return ''

    def _check_double_array(self, value: Any) -> str:
        items, why = self._items(value)
        if why:
            return why
        for v in items:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                return f'{self.name}: every entry must be a finite number, got {excerpt(items)}'
            if ((self.elem_low is not None and v < self.elem_low)
                    or (self.elem_high is not None and v > self.elem_high)):
                return (f'{self.name}: entry {v} outside [{self.elem_low}, '
                        f'{self.elem_high}]')
        return ''

    def _range(self, v: float) -> str:
        if (self.low is not None and v < self.low) or (self.high is not None and v > self.high):
            return (f'{self.name}: {v!r} out of range [{self.low}, {self.high}]'
                    + (f' {self.unit}' if self.unit else ''))
        return ''
