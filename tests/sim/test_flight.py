"""Scenarios are validated; flights are deterministic, saved and loaded, and end cleanly."""

import math

import numpy as np
import pytest
from swift_sim.actuators import Fault
from swift_sim.batch import load_batch, simulate_batch
from swift_sim.excitation import Maneuver
from swift_sim.flight import Flight, simulate
from swift_sim.imu import ImuModel
from swift_sim.scenario import Scenario


@pytest.mark.parametrize(
    ('make', 'field'),
    [
        (lambda: Scenario(duration_s=-1.0), 'duration_s'),
        (lambda: Scenario(duration_s=float('nan')), 'duration_s'),
        (lambda: Scenario(output_rate_hz=30.0), 'output_rate_hz'),
        (lambda: Scenario(turbulence='stormy'), 'turbulence'),
        (lambda: Scenario(seed=-4), 'seed'),
        (lambda: Fault('elevator', 'loe', 120.0, 1.5), 'loss of effectiveness'),
        (lambda: Fault('elevator', 'loe', 120.0, float('nan')), 'loss of effectiveness'),
        (lambda: Fault('flap', 'loe', 120.0, 0.5), 'surface'),
        (lambda: Fault('elevator', 'melt', 120.0, 0.5), 'kind'),
        (lambda: Fault('elevator', 'loe', float('nan'), 0.5), 'start_s'),
        (lambda: Fault('elevator', 'hard_over', 10.0, 0.3), 'hard-over'),
        (
            lambda: Scenario(duration_s=100.0, faults=(Fault('elevator', 'loe', 120.0, 0.5),)),
            'outside the flight',
        ),
        (
            lambda: Scenario(
                faults=(Fault('elevator', 'loe', 10.0, 0.5), Fault('elevator', 'bias', 20.0, 0.1))
            ),
            'more than one fault',
        ),
        (lambda: Maneuver('elevator', 'wiggle'), 'shape'),
        (lambda: Maneuver('elevator', 'doublet', amplitude=float('inf')), 'amplitude'),
    ],
)
def test_bad_scenarios_name_the_field(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def test_scenario_round_trips_through_json(lqr):
    sc = Scenario(
        airspeed_mps=14.0,
        controller=lqr,
        faults=(Fault('aileron', 'stuck', 50.0, float('nan')),),
        imu=ImuModel(snr_db=20.0),
        turbulence='light',
        seed=3,
    )
    back = Scenario.from_dict(sc.to_dict())
    assert back.to_dict() == sc.to_dict()
    assert math.isnan(back.faults[0].value)


def test_flights_are_deterministic_and_seeds_matter(lqr):
    sc = Scenario(
        duration_s=30.0,
        airspeed_mps=14.0,
        controller=lqr,
        turbulence='light',
        imu=ImuModel(snr_db=20.0),
        seed=5,
    )
    a, b, c = simulate(sc), simulate(sc), simulate(sc.with_(seed=6))
    assert np.array_equal(a.imu, b.imu) and np.array_equal(a.state, b.state)
    assert not np.array_equal(a.imu, c.imu)


def test_flight_arrays_are_time_stamped_at_the_output_rate():
    f = simulate(Scenario(duration_s=10.0, output_rate_hz=20.0, maneuvers=()))
    assert len(f) == 200
    assert np.allclose(np.diff(f.t_s), 0.05)
    assert f.imu.shape == (200, 6) and f.state.shape == (200, 12)
    assert f.command.shape == f.actual.shape == (200, 4)


def test_save_and_load_round_trip(tmp_path, lqr):
    sc = Scenario(duration_s=20.0, airspeed_mps=14.0, controller=lqr, turbulence='light')
    f = simulate(sc.with_(faults=(Fault('elevator', 'loe', 10.0, 0.5),)))
    path = f.save(tmp_path / 'one.npz')
    g = Flight.load(path)
    for name in ('t_s', 'state', 'imu', 'imu_clean', 'command', 'actual', 'wind', 'fault_active'):
        assert np.array_equal(getattr(f, name), getattr(g, name)), name
    assert g.scenario.to_dict() == f.scenario.to_dict()
    assert g.status == 'ok' and not list(tmp_path.glob('*.part'))


def test_corrupt_flight_file_is_refused(tmp_path):
    bad = tmp_path / 'bad.npz'
    bad.write_bytes(b'not a zip at all')
    with pytest.raises(ValueError, match='not a swift_sim flight file'):
        Flight.load(bad)


def test_a_turbulent_flight_starts_in_trim_relative_to_the_air(lqr):
    """The gust field is stationary from t = 0, so the aircraft starts trimmed in it: the
    airspeed and angle of attack of trim at t = 0, not still-air trim meeting the gust as a
    step. This seed's first gust is a 3.5 m/s tailwind: from still-air trim the aircraft
    started at 10.9 m/s airspeed, below the stall, and flew into the ground at 15.6 s."""
    from swift_sim.aerodynamics import air_data
    from swift_sim.dynamics import U, W
    from swift_sim.trim import trim

    sc = Scenario(
        duration_s=180.0,
        physics_rate_hz=200.0,
        airspeed_mps=14.0,
        controller=lqr,
        turbulence='light',
        seed=161,
    )
    f = simulate(sc)
    gust = f.wind[0]
    assert gust[0] > 3.0  # the case: a large tailwind gust at t = 0
    tp = trim(sc.airspeed_mps, sc.altitude_m)
    va, alpha, _ = air_data(*(f.state[0, U : W + 1] - gust))
    assert va == pytest.approx(tp.airspeed_mps, abs=1e-9)
    assert alpha == pytest.approx(tp.alpha_rad, abs=1e-9)
    assert f.ok, (f.status, f.end_time_s)


def test_a_crash_ends_the_flight_with_status_and_time_and_no_nan():
    sc = Scenario(
        duration_s=120.0, maneuvers=(), faults=(Fault('elevator', 'hard_over', 5.0, 1.0),)
    )
    f = simulate(sc)
    assert f.status in ('ground_contact', 'loss_of_control')
    assert 5.0 < f.end_time_s < 120.0
    assert len(f) < 120.0 * sc.output_rate_hz
    assert np.isfinite(f.state).all() and np.isfinite(f.imu).all()
    assert f.t_s[-1] <= f.end_time_s
    with pytest.raises(RuntimeError, match='ended at t ='):
        f.raise_for_status()


@pytest.mark.parametrize('prefer', ['threads', 'processes'])
def test_batch_runs_in_parallel_and_reloads_identically(tmp_path, lqr, prefer):
    scenarios = [
        Scenario(
            duration_s=20.0,
            airspeed_mps=14.0,
            controller=lqr,
            turbulence='light',
            seed=s,
            name=f's{s}',
        )
        for s in range(4)
    ]
    index = simulate_batch(scenarios, out_dir=tmp_path, n_jobs=2, progress=False, prefer=prefer)
    assert [e['status'] for e in index] == ['ok'] * 4
    flights = load_batch(tmp_path)
    for sc, f in zip(scenarios, flights, strict=True):
        assert np.array_equal(f.imu, simulate(sc).imu)
    with pytest.raises(ValueError, match='not a flight batch'):
        load_batch(tmp_path / 'nowhere')
    with pytest.raises(ValueError, match='threads or processes'):
        simulate_batch(scenarios, n_jobs=2, progress=False, prefer='gpu')


def test_a_law_on_the_airspeed_feeds_back_the_pitot_and_is_the_inertial_law_in_still_air():
    """``speed='airspeed'``: each command the kernel flies is the law's on the state and the
    forward airspeed of that moment (u less the gust's u), not the inertial speed; in still
    air the two speeds are one, and so are the flights. The law round-trips through JSON."""
    from swift_control.lqr import design_controller
    from swift_sim.airframe import SWIFT
    from swift_sim.dynamics import U
    from swift_sim.feedback import StateFeedback

    laws = {s: design_controller('lqr', 15.0, speed=s) for s in ('inertial', 'airspeed')}
    assert StateFeedback.from_dict(laws['airspeed'].to_dict()).speed == 'airspeed'

    def fly(speed: str, turbulence: str):
        sc = Scenario(
            duration_s=30.0, airspeed_mps=15.0, controller=laws[speed], turbulence=turbulence,
            maneuvers=(), seed=7,
        )  # fmt: skip
        assert Scenario.from_dict(sc.to_dict()).controller.speed == speed
        return simulate(sc)

    calm = [fly(s, 'none') for s in laws]
    assert np.array_equal(calm[0].state, calm[1].state)
    lo, hi = SWIFT.limits()
    gusty = {s: fly(s, 'moderate') for s in laws}
    for s, f in gusty.items():
        airspeed = f.state[:, U] - f.wind[:, 0]
        assert np.abs(airspeed - f.state[:, U]).max() > 0.5  # the gusts are there
        for law, fed in (('inertial', f.state[:, U]), ('airspeed', airspeed)):
            # every sample is a control tick here (50 Hz commands, 50 Hz record)
            want = np.array(
                [laws[law].command(x, lo, hi, v) for x, v in zip(f.state, fed, strict=True)]
            )
            close = np.allclose(f.command, want, rtol=0.0, atol=1e-12)
            assert close == (law == s), (s, law, np.abs(f.command - want).max())
