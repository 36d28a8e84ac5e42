"""What the ALFA study reads of a flight: the command/response pairs and servo outputs on one
grid, the monitors' channels, and the flight kinds each monitor is judged on."""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

from swift_fdi.alfa.flights import AlfaError, AlfaFlight
from swift_fdi.core.residual import ResponseChannel
from swift_fdi.core.servo_output import ServoChannel

#: The grid the monitor works on (the autopilot's nav_info topics come at about 20 Hz, their
#: measured values change at about 5 Hz).
RATE_HZ = 10.0
#: Command/response pairs of the ALFA autopilot (ArduPlane's nav_info), ARX orders at 10 Hz.
CHANNELS = [
    ResponseChannel('roll', na=2, nb=2, delay=1, rate_limited=True),
    ResponseChannel('pitch', na=2, nb=2, delay=1),
    ResponseChannel('yaw', na=2, nb=2, delay=1),
]
#: The surface outputs in ``/mavros/rc/out`` (0-based): ArduPlane's default map puts the
#: elevator on 1 (throttle 2, rudder 3); this airframe drives its ailerons on 4 and 5 as one
#: function (0 unused). Which aileron is which is read off ALFA's single-aileron flights.
#: The rudder moves with the ailerons (ArduPlane mixes it from the aileron demand); the
#: elevator's drive is the pitch error (nav_info's commanded minus measured pitch).
SERVO_TOPIC = '/mavros/rc/out'
SERVO_CHANNELS = [
    ServoChannel('elevator', 1, demand='pitch_error_rad'),
    ServoChannel('rudder', 3, moves_with=('aileron_left', 'aileron_right')),
    ServoChannel('aileron_left', 4, moves_with=('aileron_right',)),
    ServoChannel('aileron_right', 5, moves_with=('aileron_left',)),
]
#: The throttle output, watched by the same held-output rule for engine failures (ALFA cuts
#: the throttle output to idle). Its healthy idle stretches are long (gliding), so it gets
#: its own threshold margin and its own monitor: shared with the surfaces it slowed them.
ENGINE_CHANNELS = [ServoChannel('throttle', 2)]
#: What the monitors read: the command/response pairs (what the anchor reads: the headline),
#: and two output-channel integrity checks, a surface's or the throttle's ``rc/out`` held
#: constant. Those see ALFA's emulation of a failure (it holds the failed channel's output),
#: not the aircraft: a jammed surface whose servo is still commanded, or a weakened one, shows
#: nothing there. They are reported beside the headline, never in it.
MONITORS = ('response', 'output_hold', 'throttle_hold')
SURFACE_KINDS = ('elevator', 'aileron', 'rudder')
#: The flights each monitor's headline totals are over (the engine monitor: engine failures
#: and fault-free flights; the others: surface failures and fault-free flights).
HEADLINE_KINDS = (*SURFACE_KINDS, 'none')
MONITOR_KINDS = {'throttle_hold': ('engines', 'none')}


def judged_right(first_alarm_s: float | None, onset_s: float | None) -> bool:
    """Keipour et al.'s verdict on one flight: a fault flight is right when its first alarm
    follows the onset, a fault-free flight (no onset) when it raises none."""
    if onset_s is None:
        return first_alarm_s is None
    return first_alarm_s is not None and first_alarm_s >= onset_s


#: ALFA's flight without ground truth: it has no failure topic, but that does not make it
#: fault-free. It is listed, never scored, never fitted on.
UNLABELLED = 'unlabelled'


def is_unlabelled(name: str) -> bool:
    """Whether a flight's name says it has no ground truth (ALFA's ``no_ground_truth``)."""
    return 'no_ground_truth' in name


def watched_kinds(monitor: str) -> tuple[str, ...]:
    """The flight kinds a monitor is judged on (its headline kinds; engine failures too,
    reported apart, for the surface monitors)."""
    return MONITOR_KINDS.get(monitor, (*HEADLINE_KINDS, 'engines'))


#: The first seconds only train the models; the error scale is a running RMS over this long.
WARMUP_S = 30.0
SCALE_WINDOW_S = 30.0
#: The servo-output monitor's warm-up: the response monitor's, fixed before it existed
#: (README: its sensitivity).
SERVO_WARMUP_S = WARMUP_S


@dataclass
class FlightSignals:
    """One flight on the uniform grid: time since the first message (s), (command, response)
    per channel (NaN where a stream is missing or its sensor dead), the failure."""

    name: str
    t_s: np.ndarray
    pairs: dict[str, tuple[np.ndarray, np.ndarray]]
    kind: str  # 'none' or the failure kind
    onset_s: float | None
    servo_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    servo: dict[str, np.ndarray] = field(default_factory=dict)  # output (us) per channel
    servo_demand: dict[str, np.ndarray] = field(default_factory=dict)  # at each servo message
    missing: tuple[str, ...] = ()  # the monitors' topics this flight did not record

    def servo_healthy(self) -> np.ndarray:
        """Servo messages after the warm-up and before any onset."""
        onset = math.inf if self.onset_s is None else self.onset_s
        return (self.servo_t_s >= SERVO_WARMUP_S) & (self.servo_t_s < onset)


def zoh(t_src: np.ndarray, v: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The latest value at or before each grid time (causal), NaN before the first (and
    everywhere when there is no source sample: a topic the flight did not record)."""
    if len(t_src) == 0:
        return np.full(len(grid), np.nan)
    i = np.searchsorted(t_src, grid, side='right') - 1
    out = np.where(i >= 0, v[np.clip(i, 0, None)], np.nan)
    return out


def flight_signals(flight: AlfaFlight) -> FlightSignals:
    """The command/response pairs of ``flight`` on the :data:`RATE_HZ` grid."""
    t0 = flight.start_s
    ref = flight.topics.get('/mavros/nav_info/roll') or flight.topics['/mavros/imu/data_raw']
    end = ref.t_ns[-1] * 1e-9 - t0
    grid = np.arange(0.0, end, 1.0 / RATE_HZ)
    pairs, errors, missing = {}, {}, []
    for ch in CHANNELS:
        topic = flight.topics.get(f'/mavros/nav_info/{ch.name}')
        if topic is None or not len(topic):
            pairs[ch.name] = (np.full(len(grid), np.nan),) * 2
            missing.append(f'/mavros/nav_info/{ch.name}')
            continue
        unit = 'mps' if ch.name == 'airspeed' else 'rad'
        t = topic.t_ns * 1e-9 - t0
        u, y = topic.columns[f'commanded_{unit}'], topic.columns[f'measured_{unit}']
        if ch.name == 'yaw':  # continuous heading: the command relative to the measurement
            y = np.unwrap(y)
            u = y + (u - y + np.pi) % (2 * np.pi) - np.pi
        if np.ptp(y) < 1e-6:  # a dead sensor (ALFA's airspeed reads 0 in most flights)
            y = np.full(len(y), np.nan)
        pairs[ch.name] = (zoh(t, u, grid), zoh(t, y, grid))
        errors[f'{ch.name}_error_rad'] = (t, u - y)
    if not any(np.isfinite(y).any() for _, y in pairs.values()):
        # the headline monitor would have nothing to judge: refused, never scored as quiet
        topics = ', '.join(f'/mavros/nav_info/{ch.name}' for ch in CHANNELS)
        raise AlfaError(
            f'{flight.name}: no command/response pair (none of {topics} with a live '
            'measurement); the response monitor cannot judge this flight'
        )
    failures = flight.failures
    kind = next(iter(failures), UNLABELLED if is_unlabelled(flight.name) else 'none')
    onset = failures[kind] - t0 if failures else None
    servo_t, servo, demand = np.zeros(0), {}, {}
    rc = flight.topics.get(SERVO_TOPIC)
    if rc is not None and len(rc):
        servo_t = rc.t_ns * 1e-9 - t0
        servo = {
            c.name: rc.columns[f'channel{c.index}_us'] for c in SERVO_CHANNELS + ENGINE_CHANNELS
        }
        wanted = {c.demand for c in SERVO_CHANNELS if c.demand in errors}
        demand = {d: zoh(*errors[d], servo_t) for d in wanted}
    else:
        missing.append(SERVO_TOPIC)
    return FlightSignals(
        flight.name, grid, pairs, kind, onset, servo_t, servo, demand, tuple(missing)
    )
