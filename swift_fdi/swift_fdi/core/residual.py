"""Control-response monitor: how the aircraft answers its commands, modelled online.

For each command/response pair (commanded vs measured roll, pitch, yaw on a real autopilot;
surface command vs body rate in the simulator) an ARX model

    y_k = a_1 y_{k-1} + ... + a_na y_{k-na} + b_1 u_{k-d} + ... + b_nb u_{k-d-nb+1} + c

is adapted online by recursive least squares with forgetting (:mod:`swift_fdi.core.rls`), so it
follows this flight and this aircraft rather than one model fitted once. A stuck or weakened
surface changes how the aircraft answers; what shows it is the *simulation error over a
horizon*: the model as it was ``horizon`` samples ago, driven by the commands since and its
own predictions, against what the aircraft did. (The one-step innovation mostly measures the
autoregressive part, ``y_k`` close to ``y_{k-1}``, and hides a lost control gain.) Each
error is normalised by the flight's own running RMS of it (flights differ too much for one
fixed scale) and feeds a one-sided CUSUM ``S_k = max(0, S_{k-1} + |z_k| - drift)``; the
monitor raises a fault when some channel's ``S`` stays above its threshold for
``persistence`` samples (one outlier raises nothing) and clears it after as many below. The
first ``warmup`` samples only train the models.

The models assume one sample spacing. Where it breaks (a gap, or a sustained change of the
spacing: samples refused upstream, another rate; :class:`SpacingRule`), the monitor restarts:
fresh models, a new warm-up, no alarm from what was learnt at another spacing; the node and
the offline replay apply the same rule.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, replace
import math

import numpy as np
from swift_msgs_py.levels import OK, STALE, WARN
from swift_msgs_py.names import KEY_FAULT_DETECTED_AT, KEY_LATCHED_SINCE, KEY_SAMPLES

from swift_fdi.core.hysteresis import LATCH, Hysteresis, Latch, first_set
from swift_fdi.core.rls import RecursiveLeastSquares
from swift_fdi.core.status import StaleWatch, Status, StreamMonitor, fmt_number


@dataclass(frozen=True)
class ResponseChannel:
    """One command/response pair and its ARX orders (``delay`` in samples, >= 1).

    ``rate_limited``: the model is driven by the command through a rate limit at the largest
    change of the response per sample seen so far (relearned after a gap), not by the raw
    command. A response that cannot move faster than some rate (a bank angle, which an
    autopilot commands in steps up to its limit and the aircraft rolls into at its roll
    rate) answers a large step with a ramp a linear model cannot follow, and its simulation
    error then grows with the step, healthy or not."""

    name: str
    na: int = 2
    nb: int = 2
    delay: int = 1
    rate_limited: bool = False

    def __post_init__(self) -> None:
        if self.na < 1 or self.nb < 1 or self.delay < 1:
            raise ValueError(f'channel {self.name}: need na >= 1, nb >= 1, delay >= 1')

    @property
    def n_params(self) -> int:
        return self.na + self.nb + 1

    @property
    def history(self) -> int:
        """Samples of the past a regressor needs."""
        return max(self.na, self.delay + self.nb - 1)


class ChannelModel:
    """One channel: the RLS ARX model, its ``horizon``-step simulation error and that
    error's running RMS over about ``scale_window`` samples; one grid sample at a time."""

    def __init__(
        self,
        channel: ResponseChannel,
        forgetting: float,
        horizon: int,
        scale_window: int,
        statistic: str = 'both',
    ) -> None:
        if int(horizon) != horizon or horizon < 1:
            raise ValueError(f'horizon must be a whole number >= 1, got {horizon}')
        if not scale_window >= 1:
            raise ValueError(f'scale_window must be >= 1 sample, got {scale_window}')
        if statistic not in STATISTICS:
            raise ValueError(f'statistic must be one of {STATISTICS}, got {statistic!r}')
        self.channel = channel
        self.statistic = statistic
        self.horizon = int(horizon)
        self.rls = RecursiveLeastSquares(channel.n_params, forgetting)
        self._alpha = 1.0 / scale_window
        keep = channel.history + self.horizon + 1
        self._y: deque[float] = deque(maxlen=keep)
        self._u: deque[float] = deque(maxlen=keep)
        self._theta: deque[np.ndarray] = deque(maxlen=self.horizon + 1)
        self._ms = math.nan  # running mean square of the error
        self._gain_ref = math.nan  # slow running mean of the control gain
        self._gain_ms = math.nan  # running mean square of its deviation
        self.z_error = math.nan  # the two statistics of the last sample
        self.z_gain = math.nan
        self._rate = 0.0  # rate_limited: the largest response change per sample seen

    def reset(self) -> None:
        """Start again (after a gap: NaN input)."""
        self.rls.reset()
        self._y.clear()
        self._u.clear()
        self._theta.clear()
        self._ms = self._gain_ref = self._gain_ms = math.nan
        self._rate = 0.0

    def _phi(self, y: list[float], u: list[float], k: int) -> np.ndarray:
        ch = self.channel
        return np.array(
            [
                *(y[k - i] for i in range(1, ch.na + 1)),
                *(u[k - ch.delay - j] for j in range(ch.nb)),
                1.0,
            ]
        )

    @property
    def gain(self) -> float:
        """The model's control gain now: the sum of its input coefficients."""
        ch = self.channel
        return float(self.rls.theta[ch.na : ch.na + ch.nb].sum())

    def update(self, u: float, y: float) -> float:
        """This sample's statistic (:func:`combined`) of the normalised simulation error
        (:attr:`z_error`) and the normalised change of the control gain (:attr:`z_gain`:
        the gain against its slow running mean); NaN until the history is full, and for a
        non-finite ``u`` or ``y``, which restarts the model."""
        self.z_error = self.z_gain = math.nan
        if not (math.isfinite(u) and math.isfinite(y)):
            self.reset()
            return math.nan
        if self.channel.rate_limited:
            u = self._rate_limit(u, y)
        self._u.append(u)
        self._y.append(y)
        ys, us = list(self._y), list(self._u)
        k = len(ys) - 1
        a = self._alpha
        if self.statistic != 'gain' and len(self._theta) > self.horizon:
            # the model of `horizon` samples ago, simulated forward (skipped when unused: it
            # is most of the cost at kHz rates), in plain floats: the regressor of _phi
            # dotted with theta, without an array per step (3x faster)
            ch = self.channel
            theta = self._theta[0].tolist()
            ay, bu, c = theta[: ch.na], theta[ch.na : ch.na + ch.nb], theta[-1]
            start = k - self.horizon
            sim = ys[: start + 1]
            for j in range(start + 1, k + 1):
                acc = 0.0
                for i, a_i in enumerate(ay, 1):
                    acc += a_i * sim[j - i]
                for i, b_i in enumerate(bu):
                    acc += b_i * us[j - ch.delay - i]
                sim.append(acc + c)
            err = y - sim[-1]
            self.z_error, self._ms = _normalised(err, self._ms, a)
        if k >= self.channel.history:
            self.rls.update(self._phi(ys, us, k), y)
            self._theta.append(self.rls.theta.copy())
            g = self.gain
            if self._gain_ref == self._gain_ref:
                self.z_gain, self._gain_ms = _normalised(g - self._gain_ref, self._gain_ms, a)
                self._gain_ref += a * (g - self._gain_ref)
            else:
                self._gain_ref = g
        return combined(self.z_error, self.z_gain, self.statistic)

    def _rate_limit(self, u: float, y: float) -> float:
        """The command ``u`` through the rate limit (see :class:`ResponseChannel`), from the
        last sample's response and limited command (the histories, empty after a reset)."""
        if not self._y:
            return u
        self._rate = max(self._rate, abs(y - self._y[-1]))
        return self._u[-1] + max(-self._rate, min(self._rate, u - self._u[-1]))


#: What a channel's CUSUM integrates: the simulation error, the gain change, or the larger.
STATISTICS = ('error', 'gain', 'both')


def combined(z_error: float, z_gain: float, statistic: str) -> float:
    """The channel statistic from its two normalised residuals (NaN when it has none)."""
    picks = {'error': (z_error,), 'gain': (z_gain,), 'both': (z_error, z_gain)}[statistic]
    zs = [abs(z) for z in picks if z == z]
    return max(zs) if zs else math.nan


def _normalised(x: float, ms: float, alpha: float) -> tuple[float, float]:
    """(x over the running RMS before it, the running mean square with x)."""
    z = x / math.sqrt(ms) if ms == ms and ms > 0.0 else math.nan
    return z, x * x if ms != ms else (1.0 - alpha) * ms + alpha * x * x


def residual_series(
    channel: ResponseChannel,
    u: np.ndarray,
    y: np.ndarray,
    forgetting: float,
    horizon: int,
    scale_window: int,
) -> tuple[np.ndarray, np.ndarray]:
    """(z_error, z_gain) of :class:`ChannelModel` over a whole record (what
    :class:`ResponseMonitor` computes sample by sample), for tuning and evaluation."""
    model = ChannelModel(channel, forgetting, horizon, scale_window)
    ze, zg = np.full(len(y), np.nan), np.full(len(y), np.nan)
    for k, (a, b) in enumerate(zip(u.tolist(), y.tolist(), strict=True)):
        model.update(a, b)
        ze[k], zg[k] = model.z_error, model.z_gain
    return ze, zg


def statistic(z_error: np.ndarray, z_gain: np.ndarray, statistic: str) -> np.ndarray:
    """:func:`combined` over whole records."""
    if statistic == 'error':
        return np.abs(z_error)
    if statistic == 'gain':
        return np.abs(z_gain)
    return np.fmax(np.abs(z_error), np.abs(z_gain))


def lindley(x: np.ndarray) -> np.ndarray:
    """``S_k = max(0, S_{k-1} + x_k)`` from ``S = 0``; a NaN sample leaves ``S`` as it was.
    Whole-record form of the recursion (Lindley's): with ``C`` the running sum of ``x`` (NaN
    samples adding 0), ``S_k = C_k - min(0, min_{j <= k} C_j)``; equal to the sample-by-sample
    loop to rounding (tests/core/test_residual.py), 50x faster."""
    x = np.array(x, dtype=float)
    x[np.isnan(x)] = 0.0
    c = np.cumsum(x)
    return c - np.minimum(np.minimum.accumulate(c), 0.0)


def cusum(z: np.ndarray, drift: float) -> np.ndarray:
    """The monitors' two-sided CUSUM: ``S_k = max(0, S_{k-1} + |z_k| - drift)`` from 0, a NaN
    sample leaving ``S`` as it was (:func:`lindley` of ``|z| - drift``)."""
    return lindley(np.abs(np.asarray(z, dtype=float)) - drift)


#: The sample spacing breaks when :data:`SPACING_SAMPLES` steps in a row differ from the
#: spacing the models learnt by more than this factor (a rate change, every other sample
#: refused upstream), or at once for a step longer than :data:`GAP_S` (a gap). One lost
#: sample does not break it.
SPACING_RATIO = 1.5
SPACING_SAMPLES = 5
GAP_S = 0.5


class SpacingRule:
    """Whether each sample breaks the stream's spacing (see :data:`SPACING_RATIO`)."""

    def __init__(self) -> None:
        self._last: float | None = None
        self._spacing: float | None = None  # the spacing the models learnt
        self._odd = 0  # steps in a row away from it

    def check(self, t_s: float) -> bool:
        """True when the sample at ``t_s`` breaks the spacing."""
        t, last = float(t_s), self._last
        self._last = t
        if last is None:
            return False
        step = t - last
        if step > GAP_S:
            self._spacing, self._odd = None, 0
            return True
        if self._spacing is None:
            self._spacing = step
            return False
        ratio = step / self._spacing if self._spacing > 0 else math.inf
        if 1.0 / SPACING_RATIO <= ratio <= SPACING_RATIO:
            self._odd = 0
            return False
        self._odd += 1
        if self._odd < SPACING_SAMPLES:
            return False
        self._spacing, self._odd = step, 0
        return True


def spacing_breaks(t_s: np.ndarray) -> np.ndarray:
    """bool (n,): the samples of a record at which :class:`SpacingRule` breaks."""
    rule = SpacingRule()
    return np.array([rule.check(t) for t in np.asarray(t_s, dtype=float).tolist()], dtype=bool)


@dataclass
class ResponseParams:
    """What the monitor is tuned with (on training flights): the CUSUM threshold per
    channel and drift, persistence and warm-up (samples), RLS forgetting, the simulation
    horizon and the error-scale window (samples), the statistic (:data:`STATISTICS`)."""

    threshold: dict[str, float]
    drift: float = 3.0
    persistence: int = 1
    warmup: int = 300
    forgetting: float = 0.99
    horizon: int = 10
    scale_window: int = 300
    statistic: str = 'both'
    #: thresholds per turbulence level the flight expects (the false-alarm budget's, set on
    #: calibration flights of each level); None: ``threshold`` everywhere
    threshold_by_turbulence: dict[str, dict[str, float]] | None = None

    def to_dict(self) -> dict:
        return dict(self.__dict__)

    def for_turbulence(self, level: str) -> ResponseParams:
        """These parameters with the thresholds of turbulence ``level`` (ValueError for a
        level they have none for); unchanged without per-level thresholds."""
        by = self.threshold_by_turbulence
        if by is None:
            return self
        if level not in by:
            raise ValueError(
                f'no control-response thresholds for turbulence {level!r}: {list(by)}'
            )
        return replace(self, threshold=dict(by[level]))


class ResponseMonitor(StreamMonitor):
    """The decision over every channel; see the module docstring."""

    def __init__(
        self,
        channels: list[ResponseChannel],
        params: ResponseParams,
        model_id: str = 'rls-arx',
        stale_after_s: float = 1.0,
        latch: bool = LATCH,
    ) -> None:
        names = [c.name for c in channels]
        missing = [n for n in names if n not in params.threshold]
        if missing:
            raise ValueError(f'no threshold for channels {missing}')
        bad = [n for n in names if not params.threshold[n] > 0]
        if bad:
            raise ValueError(f'thresholds must be > 0 (channels {bad})')
        self.channels = channels
        self.params = params
        self.model_id = model_id
        self._alarm = Hysteresis(params.persistence)
        self._latch = Latch(latch)
        self._watch = StaleWatch(stale_after_s)
        self.models = {
            c.name: ChannelModel(
                c, params.forgetting, params.horizon, params.scale_window, params.statistic
            )
            for c in channels
        }
        self.score = dict.fromkeys(names, 0.0)  # CUSUM S per channel
        self.samples = 0
        self.alarms = 0
        self.fault_detected_at_s: float | None = None
        self.worst = ''
        self._degraded = ''
        self._rejected_why = ''
        self.rejected = 0
        self.restarts = 0
        self._restart_why = ''
        self._spacing = SpacingRule()
        self.level = STALE
        self.message = 'waiting for the first sample'

    def restart(self, t_s: float, why: str = 'the sample spacing changed') -> None:
        """Start again at ``t_s``: fresh models, a new warm-up, the alarm cleared (the
        models learnt at another spacing say nothing about this one)."""
        for model in self.models.values():
            model.reset()
        self.score = dict.fromkeys(self.score, 0.0)
        self.samples = 0
        self._alarm.reset(False)
        self.restarts += 1
        self._restart_why = f'restarted at {t_s:.2f} s: {why}'

    def update(self, t_s: float, pairs: Mapping[str, tuple[float, float]]) -> bool:
        """One grid sample: (command, response) per channel; True when the level changed.
        A channel missing or not finite this sample is skipped and says so in WARN; one
        whose statistic is not defined yet (history filling, a surface that never moved)
        adds nothing. A sample that breaks the spacing restarts the monitor first."""
        if self._spacing.check(t_s):
            self.restart(t_s)
        stats, skipped = {}, []
        for name, model in self.models.items():
            u, y = (float(v) for v in pairs.get(name, (math.nan, math.nan)))
            stats[name] = model.update(u, y)
            if not (math.isfinite(u) and math.isfinite(y)):
                skipped.append(name)
        return self.update_statistics(t_s, stats, skipped)

    def update_statistics(
        self, t_s: float, stats: Mapping[str, float], skipped: list[str] | tuple = ()
    ) -> bool:
        """:meth:`update` with each channel's statistic already computed (the offline replay
        computes a whole bag's at once); the decision is the same."""
        self._watch.seen(t_s)
        self._rejected_why = ''
        self.samples += 1
        p = self.params
        above = False
        for name, e in stats.items():
            if not math.isfinite(e) or self.samples <= p.warmup:
                continue
            s = max(0.0, self.score[name] + abs(e) - p.drift)
            self.score[name] = s
            if s > p.threshold[name]:
                above = True
        self._degraded = (
            f'no usable {", ".join(skipped)} this sample'
            if skipped and self.samples > p.warmup
            else ''
        )
        if self._alarm.update(above) and self._alarm.state:
            self.alarms += self._confirm(t_s)
            if self.fault_detected_at_s is None:
                self.fault_detected_at_s = t_s
        self.worst = max(self.score, key=lambda n: self.score[n] / p.threshold[n])
        return self._set_level()

    def reject(self, t_s: float, why: str) -> bool:
        """A sample that cannot be used (no command to pair it with, say): WARN, the models
        untouched; True when the level changed."""
        self._watch.seen(t_s)
        self.rejected += 1
        self._rejected_why = why
        return self._set_level()

    def _set_level(self) -> bool:
        rejected = ''
        if self._rejected_why:
            rejected = f'sample rejected: {self._rejected_why} ({self.rejected} so far)'
        error = f'response to commands changed ({self.worst}{self.latch_note()})'
        ranked = self._ranked(error if self.alarm else None, rejected)
        if ranked is not None:
            level, msg = ranked
        elif self.samples <= self.params.warmup:
            level = OK
            msg = f'learning the response ({self.samples}/{self.params.warmup})'
            if self._restart_why:
                level, msg = WARN, f'{self._restart_why}; {msg}'
        elif self._degraded:
            level, msg = WARN, self._degraded
        else:
            level, msg = OK, 'nominal'
        return self._change_level(level, msg)

    def status(self) -> Status:
        """Level, message and the figures: each channel's score / threshold."""
        values = {
            f'score_{n}': fmt_number(s / self.params.threshold[n]) for n, s in self.score.items()
        }
        values.update(
            {
                KEY_FAULT_DETECTED_AT: fmt_number(self.fault_detected_at_s),
                KEY_LATCHED_SINCE: fmt_number(self.latched_since_s),
                KEY_SAMPLES: str(self.samples),
                'model': self.model_id,
                'alarms': str(self.alarms),
                'rejected_samples': str(self.rejected),
                'restarts': str(self.restarts),
                'worst_channel': self.worst,
            }
        )
        return Status(self.level, self.message, values)


def cusum_scores(
    stats: Mapping[str, np.ndarray], restarts: np.ndarray, params: ResponseParams
) -> dict[str, np.ndarray]:
    """Each channel's CUSUM ``S`` after every sample, from whole-record statistics: a
    :class:`ResponseMonitor` fed them (restarted at ``restarts``), its scores recorded; what
    a threshold sweep compares with each threshold."""
    mon = ResponseMonitor([ResponseChannel(name) for name in stats], params)
    cols = {name: np.asarray(v, dtype=float).tolist() for name, v in stats.items()}
    out = {name: np.zeros(len(restarts)) for name in stats}
    for k, restart in enumerate(np.asarray(restarts, dtype=bool).tolist()):
        if restart:
            mon.restart(float(k))
        mon.update_statistics(float(k), {name: c[k] for name, c in cols.items()})
        for name, s in mon.score.items():
            out[name][k] = s
    return out


def first_alarm(
    scores: dict[str, np.ndarray], threshold: Mapping[str, float], persistence: int
) -> int | None:
    """Index of the first sample at which :class:`ResponseMonitor` raises its alarm, from
    whole-record CUSUM scores (the same rule, vectorised for the evaluation)."""
    above = np.zeros(len(next(iter(scores.values()))), dtype=bool)
    for name, s in scores.items():
        above |= s > threshold[name]
    return first_set(above, persistence)
