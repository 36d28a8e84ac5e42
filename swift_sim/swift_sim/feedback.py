"""Linear state feedback, the interface between the simulator and a controller.

The law is ``u = sat(u_ref - K (x - x_ref))`` on the 12-state model of
:mod:`swift_sim.dynamics`, evaluated at ``rate_hz`` and held in between. Its forward speed
``u`` is one of two measurements (:data:`SPEED_FEEDBACK`): the inertial one (the state's body
velocity, what GPS and an INS give; the paper's law, whose model has no wind) or the airspeed
(the forward speed relative to the air, what a pitot tube along the body x axis reads). In a
gust they differ: a law on the inertial speed does not see a tailwind gust take its airspeed
away, and at 15 m/s in moderate turbulence 31 of 200 healthy flights stall that way
(docs/model.md). Its form lives here once, evaluated in compiled code by the flight kernel
(so that batches of closed-loop flights run at full speed) and in Python by
:meth:`StateFeedback.command`; ``swift_control`` designs the gain ``K`` (LQR) and the
reference.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from swift_sim.airframe import SURFACES
from swift_sim.dynamics import N_STATES, PHI, PSI, U
from swift_sim.jit import JIT

#: Rate of the control law's updates (Hz): the designs' default and the controller node's.
CONTROL_RATE_HZ = 50.0
#: What a law feeds back as its forward speed: the inertial body velocity (the default, the
#: paper's) or the airspeed along the body x axis (a pitot's).
SPEED_FEEDBACK: tuple[str, ...] = ('inertial', 'airspeed')


@numba.njit(**JIT)
def feedback_command(
    K: np.ndarray,
    x_ref: np.ndarray,
    u_ref: np.ndarray,
    x: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    out: np.ndarray,
) -> None:
    """Write ``sat(u_ref - K (x - x_ref))`` into ``out``; the heading error is wrapped. ``x``
    is what the law is fed: the state, its forward speed ``x[U]`` the airspeed for a law on
    the airspeed (:meth:`StateFeedback.command`, the flight kernel)."""
    for i in range(K.shape[0]):
        acc = u_ref[i]
        for j in range(K.shape[1]):
            dx = x[j] - x_ref[j]
            if j == PSI:
                dx = (dx + np.pi) % (2.0 * np.pi) - np.pi
            acc -= K[i, j] * dx
        out[i] = min(max(acc, lo[i]), hi[i])


@dataclass(frozen=True)
class StateFeedback:
    """A designed state-feedback law: gain ``K`` (4 x 12), references, update rate, name,
    and the forward speed it feeds back (``speed``, one of :data:`SPEED_FEEDBACK`)."""

    K: np.ndarray
    x_ref: np.ndarray
    u_ref: np.ndarray
    rate_hz: float = CONTROL_RATE_HZ
    name: str = 'state feedback'
    info: dict = field(default_factory=dict)
    speed: str = 'inertial'

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=float)
        x_ref = np.asarray(self.x_ref, dtype=float)
        u_ref = np.asarray(self.u_ref, dtype=float)
        if K.shape != (len(SURFACES), N_STATES):
            raise ValueError(f'K must have shape (4, 12), got {K.shape}')
        if x_ref.shape != (N_STATES,) or u_ref.shape != (len(SURFACES),):
            raise ValueError('x_ref must have shape (12,) and u_ref shape (4,)')
        if not (np.isfinite(K).all() and np.isfinite(x_ref).all() and np.isfinite(u_ref).all()):
            raise ValueError('K, x_ref and u_ref must be finite')
        if not np.isfinite(self.rate_hz) or self.rate_hz <= 0:
            raise ValueError(f'rate_hz must be > 0, got {self.rate_hz}')
        if self.speed not in SPEED_FEEDBACK:
            raise ValueError(
                f'speed feedback must be one of {list(SPEED_FEEDBACK)}, got {self.speed!r}'
            )
        object.__setattr__(self, 'K', K)
        object.__setattr__(self, 'x_ref', x_ref)
        object.__setattr__(self, 'u_ref', u_ref)

    @property
    def closes_lateral_loop(self) -> bool:
        """True when the aileron or rudder row feeds back the roll angle (wings leveller)."""
        return bool(np.any(self.K[1:3, PHI] != 0.0))

    @property
    def feeds_back_airspeed(self) -> bool:
        """True when the law's forward speed is the airspeed (a pitot's), not the inertial."""
        return self.speed == 'airspeed'

    def command(
        self, x: np.ndarray, lo: np.ndarray, hi: np.ndarray, airspeed_mps: float | None = None
    ) -> np.ndarray:
        """The saturated command (elevator, aileron, rudder rad, throttle 0..1) for state x;
        ``airspeed_mps``: the forward airspeed, which a law on the airspeed needs."""
        x = np.asarray(x, float)
        if self.feeds_back_airspeed:
            if airspeed_mps is None or not np.isfinite(airspeed_mps):
                raise ValueError(f'{self.name}: feeds back the airspeed, got {airspeed_mps}')
            x = x.copy()
            x[U] = airspeed_mps
        out = np.empty(len(SURFACES))
        feedback_command(self.K, self.x_ref, self.u_ref, x, lo, hi, out)
        return out

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            'K': self.K.tolist(),
            'x_ref': self.x_ref.tolist(),
            'u_ref': self.u_ref.tolist(),
            'rate_hz': self.rate_hz,
            'name': self.name,
            'info': self.info,
            'speed': self.speed,
        }

    @classmethod
    def from_dict(cls, d: dict) -> StateFeedback:
        """Inverse of :meth:`to_dict`."""
        return cls(
            K=np.array(d['K']),
            x_ref=np.array(d['x_ref']),
            u_ref=np.array(d['u_ref']),
            rate_hz=float(d['rate_hz']),
            name=d.get('name', 'state feedback'),
            info=d.get('info', {}),
            speed=d.get('speed', 'inertial'),
        )
