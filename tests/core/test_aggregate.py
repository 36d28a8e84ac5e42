"""The diagnostics tree: statuses filed by vehicle and subsystem, each group at its worst
child's level, a status that stops coming STALE, two vehicles apart."""

from __future__ import annotations

import pytest
from swift_fdi.core.aggregate import Aggregator
from swift_msgs_py.levels import ERROR, OK, STALE, WARN
from swift_msgs_py.names import DIAG_ELEVATOR, DIAG_IMU_FILTER, DIAG_ISOLATION


def _levels(tree) -> dict[str, int]:
    return {n.path: n.level for n in tree}


def test_groups_take_their_worst_childs_level():
    agg = Aggregator(stale_after_s=2.0)
    agg.heard(DIAG_ELEVATOR, 'swift/elevator', ERROR, 'fault detected', {'p_fault': '0.9'}, 0.0)
    agg.heard(DIAG_ISOLATION, 'swift', OK, 'no fault to isolate', {}, 0.0)
    agg.heard(DIAG_IMU_FILTER, 'swift/imu', WARN, 'sample dropped: NaN', {}, 0.0)
    tree = agg.tree(1.0)
    assert [n.path for n in tree] == [
        '/swift',
        '/swift/actuators',
        '/swift/actuators/elevator',
        '/swift/actuators/isolation',
        '/swift/sensors',
        '/swift/sensors/imu filter',
    ]
    assert _levels(tree) == {
        '/swift': ERROR,
        '/swift/actuators': ERROR,
        '/swift/actuators/elevator': ERROR,
        '/swift/actuators/isolation': OK,
        '/swift/sensors': WARN,
        '/swift/sensors/imu filter': WARN,
    }
    assert tree[0].message == 'Error: actuators'
    assert tree[2].values == {'p_fault': '0.9'} and tree[2].hardware_id == 'swift/elevator'


def test_a_status_that_stops_coming_is_stale_up_to_the_vehicle():
    agg = Aggregator(stale_after_s=2.0)
    agg.heard(DIAG_ELEVATOR, 'swift/elevator', OK, 'nominal', {}, 0.0)
    agg.heard(DIAG_ISOLATION, 'swift', OK, 'no fault to isolate', {}, 2.5)
    tree = {n.path: n for n in agg.tree(3.0)}
    assert tree['/swift/actuators/elevator'].level == STALE
    assert 'no status for 3.0 s (last: OK nominal)' in tree['/swift/actuators/elevator'].message
    assert tree['/swift'].level == STALE and tree['/swift/actuators/isolation'].level == OK
    agg.heard(DIAG_ELEVATOR, 'swift/elevator', OK, 'nominal', {}, 3.5)
    assert {n.level for n in agg.tree(4.0)} == {OK}


def test_two_vehicles_with_the_same_names_stay_apart():
    agg = Aggregator()
    agg.heard(DIAG_ELEVATOR, 'uav1/elevator', ERROR, 'fault detected', {}, 0.0)
    agg.heard(DIAG_ELEVATOR, 'uav2/elevator', OK, 'nominal', {}, 0.0)
    agg.heard('some other node', 'uav2', OK, 'fine', {}, 0.0)
    levels = _levels(agg.tree(0.5))
    assert levels['/uav1'] == ERROR and levels['/uav2'] == OK
    assert levels['/uav2/other/some other node'] == OK


def test_stale_after_must_be_positive():
    with pytest.raises(ValueError, match='stale_after'):
        Aggregator(0.0)
