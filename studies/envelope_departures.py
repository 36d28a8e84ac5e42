"""How many healthy closed-loop flights leave the envelope, per airspeed and turbulence level?

Flies ``--flights`` nominal 180 s flights (seeds 0 ... n-1, development seeds; the LQR of each
airspeed, 200 Hz physics, the default pilot inputs) per condition through ``simulate_batch``
and counts those whose status is not ``ok``, with the time each ended. A flight that ends
within 20 s from 300 m (the time a stalled fall takes) left the envelope in its first seconds.

It measured the initial-condition fix of 2026-12-21 (a turbulent flight starts trimmed in its
gust field, ``TrimPoint.state_in_gust``): run at the commit before it and after it. With
``--speed inertial airspeed`` it flies the same flights under each forward-speed feedback of
the LQR (``swift_sim.feedback.SPEED_FEEDBACK``: the inertial speed, the default, or a pitot's
airspeed), side by side in one run.

Prints one line per condition and feedback, then, as its last line, one JSON object: per
condition (and, with more than one ``--speed``, per feedback) ``flights``, ``left_envelope``
and ``within_20_s``, and ``cost``: over the flights that flew their whole duration, the
median of the scorecard's cost of a flight (``swift_fdi.scorecard.campaign.flight_cost``:
pitch, roll, altitude and cross-track RMS, elevator and aileron servo activity) and of the
flight's lowest airspeed over the stall speed (``lowest_airspeed_over_stall``).

Run: ``.venv/bin/python studies/envelope_departures.py [--flights 200] [--speed ...]`` (154 s for
both feedbacks on 2 cores, 2026-12-22, a slow day).
"""

from __future__ import annotations

import argparse
import json
import tempfile

import numpy as np

#: (airspeed m/s, turbulence): the paper's closed-loop speed in light turbulence (the speed
#: benchmark's flights) and the scorecard's two speeds in moderate turbulence.
CONDITIONS = ((14.0, 'light'), (15.0, 'moderate'), (17.0, 'moderate'))
DURATION_S = 180.0
EARLY_S = 20.0


def _cost(flight) -> dict[str, float]:
    """The scorecard's cost of a flight, and its lowest airspeed over the stall speed."""
    from swift_fdi.scorecard.campaign import flight_cost
    from swift_sim.aerodynamics import air_data
    from swift_sim.airframe import SWIFT
    from swift_sim.dynamics import U, W

    rel = flight.state[:, U : W + 1] - flight.wind
    va = np.array([air_data(*v)[0] for v in rel])
    return {
        **flight_cost(flight),
        'lowest_airspeed_over_stall': va.min() / SWIFT.stall_speed_mps(),
    }


def count(airspeed_mps: float, turbulence: str, n_flights: int, speed: str = 'inertial') -> dict:
    """The flights of one condition that did not fly their whole duration, under the LQR
    feeding back the forward speed ``speed``."""
    from swift_control.lqr import design_controller
    from swift_sim.batch import load_batch, simulate_batch
    from swift_sim.scenario import Scenario

    ctl = design_controller('lqr', airspeed_mps, speed=speed)
    scenarios = [
        Scenario(
            duration_s=DURATION_S,
            physics_rate_hz=200.0,
            airspeed_mps=airspeed_mps,
            controller=ctl,
            turbulence=turbulence,
            seed=seed,
            name=f'{turbulence}_{airspeed_mps:g}_{seed}',
        )
        for seed in range(n_flights)
    ]
    with tempfile.TemporaryDirectory() as tmp:
        index = simulate_batch(scenarios, out_dir=tmp, n_jobs=-1, progress=False)
        costs = [_cost(f) for f in load_batch(tmp) if f.ok]
    ended = [e for e in index if e['status'] != 'ok']
    return {
        'cost': {k: float(np.median([c[k] for c in costs])) for k in costs[0]} if costs else {},
        'flights': n_flights,
        'left_envelope': len(ended),
        'within_20_s': sum(e['end_time_s'] < EARLY_S for e in ended),
        'ended': {e['name']: (e['status'], round(e['end_time_s'], 1)) for e in ended},
    }


def main() -> None:
    from swift_sim.feedback import SPEED_FEEDBACK

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--flights', type=int, default=200, help='flights per condition')
    parser.add_argument(
        '--speed',
        nargs='+',
        choices=SPEED_FEEDBACK,
        default=['inertial'],
        help="the LQR's forward-speed feedback(s) to fly (default: inertial)",
    )
    args = parser.parse_args()
    if args.flights < 1:
        parser.error('--flights must be at least 1')
    out = {}
    for airspeed, turbulence in CONDITIONS:
        key = f'{turbulence}_{airspeed:g}mps'
        for speed in args.speed:
            got = count(airspeed, turbulence, args.flights, speed)
            print(
                f'{key}, {speed} speed feedback: {got["left_envelope"]} of {got["flights"]} '
                f'left the envelope ({got["within_20_s"]} within {EARLY_S:g} s)',
                flush=True,
            )
            row = {k: got[k] for k in ('flights', 'left_envelope', 'within_20_s', 'cost')}
            print('  median cost: ' + ', '.join(f'{k} {v:.4g}' for k, v in got['cost'].items()))
            if len(args.speed) == 1:
                out[key] = row
            else:
                out.setdefault(key, {})[speed] = row
    print(json.dumps(out))


if __name__ == '__main__':
    main()
