"""The ``/swift/inject_fault`` request: its schema, its validation, and its parameters.

The service is the standard ``rcl_interfaces/srv/SetParameters`` (so ``ros2 service call``
needs no custom interface). Request parameters:

* ``surface`` (string): elevator, aileron or rudder. Required.
* ``loss_of_effectiveness`` (double, 0..1): the surface gets (1 - LOE) x its command; 0
  clears the fault. Required for ``kind`` loe.
* ``start_time`` (double, sim s): when the fault starts; absent = now; not in the past.
* ``kind`` (string, default ``loe``): also ``stuck``, ``bias``, ``hard_over`` (the
  simulator's other fault kinds), which take ``value`` instead of an LOE.
* ``value`` (double): stuck position (rad; NaN = where the surface is), bias (rad),
  hard-over direction (+1 or -1).

:func:`validate` answers one result per request parameter: a rejected request has
``successful=False`` everywhere, each wrong field says what is wrong, the others say which
fields made the request fail. Nothing is applied unless every field is valid. A valid
request is a :class:`swift_msgs_py.faults.Fault`: the value rules are that type's, written
once in :mod:`swift_msgs_py.faults`.
"""

from __future__ import annotations

import math

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue, SetParametersResult

from swift_msgs_py.faults import (
    FAULT_KINDS,
    Fault,
    clip_text,
    kind_error,
    travel_error,
    value_error,
)
from swift_msgs_py.names import FAULTABLE_SURFACES

SURFACE = 'surface'
LOSS_OF_EFFECTIVENESS = 'loss_of_effectiveness'
START_TIME = 'start_time'
KIND = 'kind'
VALUE = 'value'
FIELDS = (SURFACE, LOSS_OF_EFFECTIVENESS, START_TIME, KIND, VALUE)
#: Fault kinds the request may name.
KINDS = FAULT_KINDS
#: How the reason of a valid field in a refused request begins.
NOT_APPLIED = 'not applied'
#: A start time this much before now is still "now" (the request travelled).
PAST_TOLERANCE_S = 0.05


def parameter_value(pv: ParameterValue) -> object:
    """The Python value of an rcl_interfaces/ParameterValue (None when NOT_SET)."""
    t = pv.type
    if t == ParameterType.PARAMETER_BOOL:
        return pv.bool_value
    if t == ParameterType.PARAMETER_INTEGER:
        return pv.integer_value
    if t == ParameterType.PARAMETER_DOUBLE:
        return pv.double_value
    if t == ParameterType.PARAMETER_STRING:
        return pv.string_value
    if t == ParameterType.PARAMETER_NOT_SET:
        return None
    return f'<parameter type {t}>'


def to_parameters(
    surface: str,
    loss_of_effectiveness: float | None = None,
    start_time_s: float | None = None,
    kind: str | None = None,
    value: float | None = None,
) -> list[Parameter]:
    """The request's parameters (for a client); fields left None are not sent."""
    out = [
        Parameter(
            name=SURFACE,
            value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=surface),
        )
    ]
    for name, x in (
        (LOSS_OF_EFFECTIVENESS, loss_of_effectiveness),
        (START_TIME, start_time_s),
        (VALUE, value),
    ):
        if x is not None:
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(x))
            out.append(Parameter(name=name, value=pv))
    if kind is not None:
        pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=kind)
        out.append(Parameter(name=KIND, value=pv))
    return out


def _number(name: str, x: object) -> tuple[float | None, str]:
    if isinstance(x, bool) or not isinstance(x, int | float):
        return None, f'{name} must be a number, got {clip_text(x)}'
    x = float(x)
    if not math.isfinite(x):
        return None, f'{name} must be finite, got {x}'
    return x, ''


def _fault_value(
    name: str, kind: str, x: object, travel: tuple[float, float] | None
) -> tuple[float | None, str]:
    """The request field ``name`` as the fault's value, or why not (the fault type's rule,
    and the surface's travel when the server knows it)."""
    why = value_error(kind, x)
    if not why and travel is not None:
        why = travel_error(kind, float(x), travel)
    return (None, f'{name} {why}') if why else (float(x), '')


def validate(
    params: list[tuple[str, object]],
    now_s: float,
    travel: dict[str, tuple[float, float]] | None = None,
    end_s: float = math.inf,
) -> tuple[Fault | None, list[tuple[bool, str]]]:
    """Check a request given as (name, Python value) pairs at sim time ``now_s``; the
    server's surface ``travel`` (lo, hi rad by surface) and the flight's ``end_s`` refuse a
    stuck position past a stop, a bias beyond the travel and a start after the flight.

    Returns the request (None when refused) and one (successful, reason) per parameter.
    """
    errors: dict[int, str] = {}
    seen: dict[str, int] = {}
    for i, (name, _) in enumerate(params):
        if name not in FIELDS:
            errors[i] = f'unknown parameter {clip_text(name)}; expected some of {list(FIELDS)}'
        elif name in seen:
            errors[i] = f'{name} is given twice'
        else:
            seen[name] = i
    values = {name: params[i][1] for name, i in seen.items()}
    missing = []

    surface = values.get(SURFACE)
    if SURFACE not in values:
        missing.append(f'{SURFACE} is required (one of {list(FAULTABLE_SURFACES)})')
    elif surface not in FAULTABLE_SURFACES:
        errors[seen[SURFACE]] = (
            f'{SURFACE} {clip_text(surface)} is not one of {list(FAULTABLE_SURFACES)}'
        )

    kind = values.get(KIND, 'loe')
    if kind_error(kind):
        errors[seen[KIND]] = f'{KIND} {kind_error(kind)}'

    value = None
    if kind == 'loe':
        if VALUE in values:
            errors[seen[VALUE]] = (
                f'{VALUE} is for the kinds {list(KINDS[1:])}; an LOE fault '
                f'takes {LOSS_OF_EFFECTIVENESS}'
            )
        if LOSS_OF_EFFECTIVENESS not in values:
            missing.append(f'{LOSS_OF_EFFECTIVENESS} is required (0..1; 0 clears the fault)')
        else:
            value, why = _fault_value(
                LOSS_OF_EFFECTIVENESS, kind, values[LOSS_OF_EFFECTIVENESS], None
            )
            if why:
                errors[seen[LOSS_OF_EFFECTIVENESS]] = why
    elif kind in KINDS:
        if LOSS_OF_EFFECTIVENESS in values:
            errors[seen[LOSS_OF_EFFECTIVENESS]] = (
                f'{LOSS_OF_EFFECTIVENESS} is for kind loe; kind {kind} takes {VALUE}'
            )
        if VALUE not in values:
            missing.append(f'{VALUE} is required for kind {kind}')
        else:
            limits = (travel or {}).get(surface) if surface in FAULTABLE_SURFACES else None
            value, why = _fault_value(VALUE, kind, values[VALUE], limits)
            if why:
                errors[seen[VALUE]] = why

    start = now_s
    if START_TIME in values:
        t, why = _number(START_TIME, values[START_TIME])
        if t is not None and t < now_s - PAST_TOLERANCE_S:
            why = f'{START_TIME} {t:g} s is in the past (sim time is {now_s:.3f} s)'
        elif t is not None and t >= end_s:
            why = f'{START_TIME} {t:g} s is after the flight ends at {end_s:g} s'
        if why:
            errors[seen[START_TIME]] = why
        else:
            start = max(t, now_s)

    if errors or missing:
        failed = sorted({params[i][0] for i in errors}) + [m.split()[0] for m in missing]
        note = '; '.join(missing)
        results = []
        for i in range(len(params)):
            if i in errors:
                why = errors[i] + (f'; {note}' if note else '')
            else:
                why = f'{NOT_APPLIED}: the request is refused ({", ".join(failed)})'
                why += f'; {note}' if note else ''
            results.append((False, why))
        if not params:  # nothing to answer per parameter: one result says why
            results = [(False, note)]
        return None, results
    req = Fault(surface, kind, start, float(value))
    what = 'cleared' if req.clears else f'{kind} {value:g} from t = {start:.3f} s'
    return req, [(True, f'{surface}: {what}') for _ in params]


def refusal_reason(reasons: list[str]) -> str:
    """The reason that names what is wrong (not a valid field's "not applied")."""
    return next((r for r in reasons if not r.startswith(NOT_APPLIED)), reasons[0])


def results_to_msgs(results: list[tuple[bool, str]]) -> list[SetParametersResult]:
    """SetParametersResult messages from :func:`validate`'s results."""
    return [SetParametersResult(successful=ok, reason=why) for ok, why in results]
