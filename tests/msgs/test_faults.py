"""One fault schema: the type the simulator runs and the service's request refuse the same
values for the same reasons."""

from __future__ import annotations

import math

import pytest
from swift_msgs_py.faults import FAULT_KINDS, Fault
from swift_sim.actuators import FAULT_KINDS as KERNEL_CODES

from swift_msgs_py import inject_fault as inj


@pytest.mark.parametrize(
    'kind, value',
    [
        ('loe', 1.5),
        ('loe', -0.1),
        ('loe', math.nan),
        ('stuck', math.inf),
        ('bias', math.nan),
        ('hard_over', 0.3),
    ],
)
def test_a_value_the_type_refuses_the_service_refuses_for_the_same_reason(kind, value):
    with pytest.raises(ValueError) as exc:
        Fault('elevator', kind, 10.0, value)
    field = inj.LOSS_OF_EFFECTIVENESS if kind == 'loe' else inj.VALUE
    params = [('surface', 'elevator'), (field, value)] + (
        [('kind', kind)] if kind != 'loe' else []
    )
    req, results = inj.validate(params, 0.0)
    assert req is None and not any(ok for ok, _ in results)
    why = inj.refusal_reason([r for _, r in results])
    reason = str(exc.value).removeprefix('fault value ')
    assert why.startswith(field) and reason in why


def test_a_valid_request_is_the_fault_the_simulator_runs():
    req, _ = inj.validate([('surface', 'aileron'), ('kind', 'stuck'), ('value', math.nan)], 3.0)
    assert isinstance(req, Fault) and req.kind == 'stuck' and math.isnan(req.value)
    assert req.start_s == 3.0 and not req.clears
    assert Fault.from_dict(req.to_dict()).kind == 'stuck'


def test_the_kernel_codes_follow_the_schema_kinds():
    assert list(KERNEL_CODES) == ['none', *FAULT_KINDS]
    assert sorted(KERNEL_CODES.values()) == list(range(len(FAULT_KINDS) + 1))
