"""The graph's pieces without DDS: the inject_fault schema, message conversion, the monitors'
decision logic, the stepped simulator, the launch-file runner's parsing."""

from __future__ import annotations

import math
from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from swift_fdi.core.monitor import PERSISTENCE, DetectorMonitor, IsolatorMonitor
from swift_msgs_py.faults import Fault
from swift_msgs_py.frames import (
    BODY_FRAME_FRD,
    euler_frd_ned_to_quaternion_flu_enu,
    quaternion_flu_enu_to_euler_frd_ned,
)
from swift_msgs_py.launch_xml import LaunchError, LaunchFile, package_share
from swift_msgs_py.levels import ERROR, OK, STALE, WARN

from swift_msgs_py import conversions as cv
from swift_msgs_py import inject_fault as inj

ROOT = Path(__file__).resolve().parents[1]


# --- inject_fault -------------------------------------------------------------------------
def test_a_valid_request_is_accepted_for_every_field():
    req, results = inj.validate(
        [('surface', 'elevator'), ('loss_of_effectiveness', 0.5), ('start_time', 120.0)], 10.0
    )
    assert req == Fault('elevator', 'loe', 120.0, 0.5)
    assert len(results) == 3 and all(ok for ok, _ in results)


def test_start_time_absent_means_now_and_an_integer_loe_is_a_number():
    req, _ = inj.validate([('surface', 'aileron'), ('loss_of_effectiveness', 1)], 42.5)
    assert req.start_s == 42.5 and req.value == 1.0


def test_loe_zero_clears():
    req, _ = inj.validate([('surface', 'rudder'), ('loss_of_effectiveness', 0.0)], 0.0)
    assert req.clears


@pytest.mark.parametrize(
    ('params', 'field'),
    [
        ([('surface', 'flap'), ('loss_of_effectiveness', 0.5)], 'surface'),
        ([('surface', 'elevator'), ('loss_of_effectiveness', 1.5)], 'loss_of_effectiveness'),
        ([('surface', 'elevator'), ('loss_of_effectiveness', math.nan)], 'loss_of_effectiveness'),
        ([('surface', 'elevator'), ('loss_of_effectiveness', 'half')], 'loss_of_effectiveness'),
        ([('loss_of_effectiveness', 0.5)], 'surface'),
        ([('surface', 'elevator')], 'loss_of_effectiveness'),
        (
            [('surface', 'elevator'), ('loss_of_effectiveness', 0.5), ('start_time', 3.0)],
            'start_time',
        ),
        ([('surface', 'elevator'), ('loss_of_effectiveness', 0.5), ('colour', 'red')], 'colour'),
        ([('surface', 'elevator'), ('kind', 'melted'), ('loss_of_effectiveness', 0.5)], 'kind'),
        ([('surface', 'elevator'), ('kind', 'hard_over'), ('value', 0.3)], 'value'),
        ([], 'surface'),
    ],
)
def test_a_bad_request_is_refused_everywhere_and_names_the_field(params, field):
    req, results = inj.validate(params, now_s=10.0)
    assert req is None
    assert results and not any(ok for ok, _ in results)
    assert len(results) == max(1, len(params))
    assert all(field in why for _, why in results), results


def test_other_kinds_take_a_value():
    req, _ = inj.validate([('surface', 'aileron'), ('kind', 'stuck'), ('value', math.nan)], 0)
    assert req.kind == 'stuck' and math.isnan(req.value)
    req, _ = inj.validate([('surface', 'aileron'), ('kind', 'hard_over'), ('value', -1)], 0)
    assert req.value == -1.0


def test_request_parameters_round_trip_through_messages():
    params = inj.to_parameters('elevator', 0.5, 120.0)
    got = [(p.name, inj.parameter_value(p.value)) for p in params]
    assert got == [('surface', 'elevator'), ('loss_of_effectiveness', 0.5), ('start_time', 120.0)]


# --- conversions ----------------------------------------------------------------------------
def test_imu_message_is_flu_with_unknown_orientation_and_converts_back():
    frd = np.array([0.1, 0.2, -9.8, 0.01, 0.02, 0.03])
    msg = cv.imu_msg(12.34, frd)
    assert msg.header.frame_id == 'base_link' and msg.orientation_covariance[0] == -1.0
    assert msg.linear_acceleration.z == pytest.approx(9.8)  # REP-145: +g up at rest
    assert msg.angular_velocity.y == pytest.approx(-0.02)
    t, back = cv.imu_to_array(msg)
    assert t == pytest.approx(12.34) and np.allclose(back, frd)
    t, back = cv.imu_to_array(cv.imu_msg(1.0, frd, BODY_FRAME_FRD))
    assert np.allclose(back, frd)


def test_imu_in_an_unknown_frame_is_refused_by_name():
    msg = cv.imu_msg(0.0, np.zeros(6))
    msg.header.frame_id = 'imu_link'
    with pytest.raises(ValueError, match='imu_link'):
        cv.imu_to_array(msg)


def test_orientation_matches_scipy_and_round_trips():
    rng = np.random.default_rng(1)
    T = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
    F = np.diag([1.0, -1, -1])
    for _ in range(200):
        phi, theta, psi = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        q = np.array(euler_frd_ned_to_quaternion_flu_enu(phi, theta, psi))
        r = Rotation.from_euler('ZYX', [psi, theta, phi]).as_matrix()
        ref = Rotation.from_matrix(T @ r @ F).as_quat()
        assert min(abs(q - ref).max(), abs(q + ref).max()) < 1e-12
        back = np.array(quaternion_flu_enu_to_euler_frd_ned(q))
        assert np.allclose(np.angle(np.exp(1j * (back - [phi, theta, psi]))), 0, atol=1e-9)
    with pytest.raises(ValueError, match='quaternion'):
        quaternion_flu_enu_to_euler_frd_ned([0, 0, 0, 0])


def test_odometry_round_trips_the_simulator_state():
    pos, eul = np.array([10.0, -20.0, -300.0]), np.array([0.1, -0.05, 2.0])
    vel, rates = np.array([15.0, 0.4, 1.1]), np.array([0.01, -0.02, 0.03])
    msg = cv.odometry(3.0, pos, eul, vel, rates)
    assert msg.pose.pose.position.z == pytest.approx(300.0)  # ENU: up is +z
    t, p2, e2, v2, r2 = cv.odometry_to_arrays(msg)
    for a, b in ((pos, p2), (eul, e2), (vel, v2), (rates, r2)):
        assert np.allclose(a, b)


def test_joint_state_needs_all_four_actuators_finite():
    msg = cv.joint_state(1.0, [0.1, 0.0, 0.0, 0.5])
    msg.name = list(reversed(msg.name))
    msg.position = list(reversed(msg.position))
    assert np.allclose(cv.joint_state_to_array(msg)[1], [0.1, 0.0, 0.0, 0.5])
    msg.position[0] = math.nan
    with pytest.raises(ValueError, match='throttle'):
        cv.joint_state_to_array(msg)
    msg.name = ['elevator']
    with pytest.raises(ValueError):
        cv.joint_state_to_array(msg)


# --- monitors -------------------------------------------------------------------------------
def _detector(**kw) -> DetectorMonitor:
    return DetectorMonitor(lambda x: x[0], 'test@0', 50.0, **kw)  # p_fault = first feature


def _feed(m: DetectorMonitor, t0: float, values: list[float]) -> list[int]:
    levels = []
    for i, v in enumerate(values):
        m.update(t0 + i * 0.02, np.array([v, 0, 0, 0, 0, 0.0]))
        levels.append(m.level)
    return levels


def test_one_outlier_raises_nothing_and_persistence_confirms():
    m = _detector(threshold=0.7, persistence=5)
    assert _feed(m, 0.0, [0.1] * 10 + [0.99] + [0.1] * 10)[-1] == OK
    assert m.fault_detected_at_s is None
    levels = _feed(m, 1.0, [0.9] * 6)
    assert levels[3] == OK and levels[4] == ERROR  # the fifth sample above confirms
    assert m.fault_detected_at_s == pytest.approx(1.08)
    # back to nominal after as many samples below; the first detection stays on record
    levels = _feed(m, 2.0, [0.1] * 5)
    assert levels[-1] == OK and m.fault_detected_at_s == pytest.approx(1.08)
    assert m.alarms == 1


def test_nan_is_rejected_counted_and_warned_then_recovers():
    m = _detector()
    _feed(m, 0.0, [0.1] * 3)
    assert m.update(0.06, np.array([math.nan] * 6)) and m.level == WARN
    assert m.rejected == 1 and m.samples == 3
    assert m.update(0.08, np.zeros(6)) and m.level == OK
    m.update(0.10, np.zeros(5))
    assert m.level == WARN and 'shape' in m.message
    assert m.update(0.12, np.zeros(6)) and m.level == OK
    assert m.reject("imu frame_id 'imu_link'") and m.level == WARN and 'imu_link' in m.message
    assert m.rejected == 3 and m.samples == 5


def test_gap_warns_and_stale_after_silence():
    m = _detector(stale_after_s=1.0)
    assert m.level == STALE  # nothing received yet
    _feed(m, 0.0, [0.1] * 3)
    assert m.level == OK
    m.update(0.5, np.zeros(6))  # 0.46 s after the last: more than 5 periods
    assert m.level == WARN and m.gaps == 1
    assert not m.check_stale(1.2)
    assert m.check_stale(1.6) and m.level == STALE
    _feed(m, 2.0, [0.1, 0.1])
    assert m.level == OK


def test_detector_refuses_bad_settings():
    for kw in ({'threshold': 1.5}, {'persistence': 0}, {'stale_after_s': 0.0}):
        with pytest.raises(ValueError):
            _detector(**kw)


def test_isolator_decides_on_the_episode_mean():
    iso = IsolatorMonitor(lambda x: x[0], 'iso@0')
    assert iso.update(0.0, np.full(6, 0.9)) is False  # no fault reported: nothing to do
    iso.set_detectors(('elevator',))
    assert iso.level == WARN
    for v in (0.9, 0.2, 0.1, 0.1):
        iso.update(1.0, np.array([v, 0, 0, 0, 0, 0]))
    assert iso.surface == 'elevator' and iso.level == ERROR
    assert float(iso.status().values['p_elevator']) == pytest.approx(1 - 0.325)
    iso.set_detectors(())
    assert iso.level == OK and 'elevator' in iso.message


def test_evaluation_uses_the_monitor_settings():
    from swift_fdi.learn import evaluation

    assert evaluation.PERSISTENCE == PERSISTENCE


# --- stepped simulator ----------------------------------------------------------------------
def test_stepped_flight_equals_the_batch_simulation(lqr):
    from swift_sim.actuators import Fault
    from swift_sim.airframe import SWIFT
    from swift_sim.flight import simulate
    from swift_sim.imu import SMALL_UAV_NOISE_STD, ImuModel
    from swift_sim.scenario import Scenario
    from swift_sim.stepper import FlightStepper

    sc = Scenario(
        duration_s=20.0,
        airspeed_mps=14.0,
        faults=(Fault('elevator', 'loe', 10.0, 0.5),),
        turbulence='light',
        imu=ImuModel(noise_std=SMALL_UAV_NOISE_STD),
        seed=3,
        controller=lqr,
    )
    ref = simulate(sc)
    st = FlightStepper(sc)
    lo, hi = SWIFT.limits()
    rows, clean = [], []
    while not st.finished:
        s = st.step(lqr.command(st.x, lo, hi))
        rows.append(s.imu)
        clean.append(s.imu_clean)
    assert len(rows) == len(ref)
    assert np.abs(np.array(clean) - ref.imu_clean).max() < 1e-9
    assert np.abs(np.array(rows) - ref.imu).max() < 1e-9
    with pytest.raises(RuntimeError, match='over'):
        st.step(None)


def test_stepper_faults_can_change_in_flight():
    from swift_sim.actuators import Fault
    from swift_sim.imu import ImuModel
    from swift_sim.scenario import Scenario
    from swift_sim.stepper import FlightStepper

    st = FlightStepper(Scenario(duration_s=2.0, maneuvers=(), imu=ImuModel(noise_std=(0,) * 6)))
    st.set_fault(Fault('elevator', 'loe', 0.5, 0.5))
    assert [f.surface for f in st.faults()] == ['elevator']
    s = None
    while st.t_s < 1.0:
        s = st.step(None)
    assert s.fault_active[0] and s.actual[0] == pytest.approx(0.5 * st.u_trim[0], rel=0.05)
    st.set_fault(Fault('elevator', 'loe', 1.0, 0.0))  # LOE 0 clears
    assert st.faults() == []
    with pytest.raises(ValueError, match='command'):
        st.step(np.array([0.0, math.nan, 0, 0]))


# --- launch files ---------------------------------------------------------------------------
def test_sil_launch_file_starts_the_graph_with_its_arguments():
    lf = LaunchFile(
        ROOT / 'swift_sim/launch/sil.launch.xml', {'real_time_factor': '5', 'namespace': 'uav1'}
    )
    names = [n.name for n in lf.nodes]
    assert names == [
        'simulator',
        'lqr_controller',
        'imu_filter',
        'elevator_detector',
        'aileron_detector',
        'control_response',
        'fault_isolator',
    ]
    sim = lf.nodes[0]
    assert sim.params['real_time_factor'] == '5'
    assert '__ns:=/uav1' in sim.cmd
    surfaces = [n.params.get('surface') for n in lf.nodes[3:5]]
    assert surfaces == ['elevator', 'aileron']
    assert all(n.params.get('use_sim_time') == 'true' for n in lf.nodes[1:])
    no_fdi = LaunchFile(ROOT / 'swift_sim/launch/sil.launch.xml', {'fdi': 'false'})
    assert [n.name for n in no_fdi.nodes] == ['simulator', 'lqr_controller']
    open_loop = LaunchFile(ROOT / 'swift_sim/launch/sil.launch.xml', {'open_loop': 'true'})
    assert 'lqr_controller' not in [n.name for n in open_loop.nodes]
    assert open_loop.nodes[0].params['open_loop'] == 'true'


def test_launch_defaults_are_the_code_defaults():
    """The XML argument defaults repeat three numbers of the code; they must not drift."""
    from swift_sim.feedback import CONTROL_RATE_HZ
    from swift_sim.scenario import OUTPUT_RATE_HZ, PHYSICS_RATE_HZ

    root = ET.parse(ROOT / 'swift_sim/launch/sil.launch.xml').getroot()
    defaults = {a.get('name'): a.get('default') for a in root.iter('arg')}
    assert float(defaults['imu_rate_hz']) == OUTPUT_RATE_HZ
    assert float(defaults['physics_rate_hz']) == PHYSICS_RATE_HZ
    assert float(defaults['control_rate_hz']) == CONTROL_RATE_HZ


@pytest.mark.parametrize(
    ('xml', 'args', 'message'),
    [
        ('<launch><timer period="1"/></launch>', {}, '<timer>'),
        ('<launch><arg name="x"/></launch>', {}, "'x' is required"),
        ('<launch><let name="a" value="$(var nope)"/></launch>', {}, 'nope'),
        ('<launch><arg name="x" default="1"/></launch>', {'y': '2'}, "'y'"),
        ('<launch><node pkg="swift_fdi" exec="nothing"/></launch>', {}, "'nothing'"),
        ('<launch><node pkg="no_such_pkg" exec="x"/></launch>', {}, 'no_such_pkg'),
        ('<launch><let name="a" value="$(eval 1+1)"/></launch>', {}, 'eval'),
        ('<launch', {}, 'not valid XML'),
    ],
)
def test_launch_file_errors_name_the_problem(tmp_path, xml, args, message):
    f = tmp_path / 'bad.launch.xml'
    f.write_text(xml)
    with pytest.raises(LaunchError, match=message.replace('(', r'\(').replace('+', r'\+')):
        LaunchFile(f, args)


def test_find_pkg_share_finds_the_source_tree_of_an_editable_install():
    assert (package_share('swift_fdi') / 'launch' / 'fdi.launch.xml').is_file()
