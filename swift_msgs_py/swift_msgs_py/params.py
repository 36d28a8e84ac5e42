"""Node parameters, declared from one table per node: name, default, description, range or
choices, and whether it may change at run time.

:func:`declare_params` declares each with a ``ParameterDescriptor`` (description, range,
``read_only``) so ``ros2 param describe`` and rqt show them, and refuses a start-up value out
of range with a ValueError naming the parameter (the node then exits in one line).
:func:`on_set_params` validates every later ``set_parameters`` against the same table: a
wrong type, a value out of range or a read-only parameter is refused with the reason, and a
valid change is handed to the node's ``apply`` function (the ros2/demos pattern of an
``add_on_set_parameters_callback`` that validates, then applies).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
import math

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

Value = bool | int | float | str | list


@dataclass(frozen=True)
class Param:
    """One node parameter. ``minimum``/``maximum`` are inclusive unless ``exclusive_minimum``;
    ``choices`` lists the values a string may take; ``read_only`` parameters are set at
    start-up only, unless ``at_configure``: a managed node reads those when it is
    configured, so they may change while it is not active and apply at the next
    configuration."""

    name: str
    default: Value
    description: str
    read_only: bool = True
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    choices: tuple[str, ...] | None = None
    at_configure: bool = False

    @property
    def when(self) -> str:
        """When a change applies: 'run time', 'next configure' or 'start-up'."""
        if not self.read_only:
            return 'run time'
        return 'next configure' if self.at_configure else 'start-up'

    def constraints(self) -> str:
        """The range or choices in words (the descriptor's ``additional_constraints``)."""
        parts = []
        if self.minimum is not None:
            parts.append(f'{">" if self.exclusive_minimum else ">="} {self.minimum:g}')
        if self.maximum is not None:
            parts.append(f'<= {self.maximum:g}')
        if self.choices is not None:
            parts.append('one of ' + ', '.join(self.choices))
        return ', '.join(parts)

    def error(self, value: object) -> str:
        """Why ``value`` is not valid for this parameter ('' when it is)."""
        d = self.default
        if isinstance(d, bool):
            ok = isinstance(value, bool)
            kind = 'true or false'
        elif isinstance(d, int):
            ok = isinstance(value, int) and not isinstance(value, bool)
            kind = 'an integer'
        elif isinstance(d, float):
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            kind = 'a number'
        elif isinstance(d, str):
            ok = isinstance(value, str)
            kind = 'a string'
        else:
            ok = isinstance(value, list | tuple)
            kind = 'a list'
        if not ok:
            return f'must be {kind}, got {value!r}'
        if isinstance(value, int | float) and not isinstance(value, bool):
            x = float(value)
            if not math.isfinite(x):
                return f'must be finite, got {value}'
            lo, hi = self.minimum, self.maximum
            if lo is not None and (x <= lo if self.exclusive_minimum else x < lo):
                return f'must be {self.constraints()}, got {value}'
            if hi is not None and x > hi:
                return f'must be {self.constraints()}, got {value}'
        if self.choices is not None and value not in self.choices:
            return f'must be {self.constraints()}, got {value!r}'
        return ''

    def descriptor(self) -> ParameterDescriptor:
        """The descriptor tools show; a float parameter also takes an integer (``:=10``)."""
        d = ParameterDescriptor(
            description=self.description,
            read_only=self.read_only and not self.at_configure,
            additional_constraints=self.constraints(),
            dynamic_typing=isinstance(self.default, float),
        )
        if self.minimum is not None and self.maximum is not None:
            if isinstance(self.default, float):
                d.floating_point_range = [
                    FloatingPointRange(from_value=self.minimum, to_value=self.maximum)
                ]
            elif isinstance(self.default, int) and not isinstance(self.default, bool):
                d.integer_range = [
                    IntegerRange(from_value=int(self.minimum), to_value=int(self.maximum), step=1)
                ]
        return d


def declare_params(node: Node, params: Sequence[Param]) -> dict[str, Value]:
    """Declare ``params`` on ``node``; their start-up values (a float one as float). A value
    that fails its parameter's rule is a ValueError naming it."""
    values: dict[str, Value] = {}
    for p in params:
        try:
            value = node.declare_parameter(p.name, p.default, p.descriptor()).value
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            raise ValueError(f'parameter {p.name} must be {p.constraints()}: {exc}') from None
        why = p.error(value)
        if why:
            raise ValueError(f'parameter {p.name} {why}')
        values[p.name] = float(value) if isinstance(p.default, float) else value
    return values


def on_set_params(
    node: Node,
    params: Sequence[Param],
    apply: Mapping[str, Callable[[Value], None]] | None = None,
    configurable: Callable[[], bool] | None = None,
) -> None:
    """Validate every change of ``params`` on ``node`` (all or none of a request) and hand
    each valid one to ``apply[name]``; a read-only parameter, a wrong value or an ``apply``
    that raises ValueError refuses the request with the reason. An ``at_configure``
    parameter is accepted while ``configurable()`` says the node is not active."""
    table = {p.name: p for p in params}
    apply = dict(apply or {})

    def callback(changes: list[Parameter]) -> SetParametersResult:
        accepted = []
        for change in changes:
            spec = table.get(change.name)
            if spec is None:
                continue  # use_sim_time and the like: rclpy's own
            if spec.read_only and not (spec.at_configure and configurable and configurable()):
                when = 'while the node is not active' if spec.at_configure else 'at start-up'
                return SetParametersResult(
                    successful=False, reason=f'{change.name} is read-only: set it {when}'
                )
            why = spec.error(change.value)
            if why:
                return SetParametersResult(successful=False, reason=f'{change.name} {why}')
            value = float(change.value) if isinstance(spec.default, float) else change.value
            accepted.append((change.name, value))
        for name, value in accepted:
            if name in apply:
                try:
                    apply[name](value)
                except ValueError as exc:
                    return SetParametersResult(successful=False, reason=f'{name}: {exc}')
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
