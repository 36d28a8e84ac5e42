"""IMU model: accelerometers read specific force (ax, ay, az, m/s^2, body FRD), gyros the body
rates (p, q, r, rad/s), with optional white Gaussian noise and constant bias.

Noise follows Simulink's AWGN block ("measured" signal power): for each of the six signals,
noise power = signal power / 10^(SNR / 10), the signal power being the mean square of that
signal over the flight. Alternatively an explicit standard deviation per channel.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from swift_msgs_py.names import IMU_CHANNELS  # noqa: F401 - the channel order, re-exported

#: Per-channel noise std of a small UAV's MEMS IMU in flight (m/s^2, rad/s): an assumption of
#: this project, set by airframe vibration rather than the sensor's datasheet noise density
#: (which is ten times lower). The monitors are trained and evaluated with it.
SMALL_UAV_NOISE_STD: tuple[float, ...] = (0.1, 0.1, 0.1, 0.01, 0.01, 0.01)


@dataclass(frozen=True)
class ImuModel:
    """Noise and bias of the six IMU channels. ``snr_db`` (one figure for all channels, as
    the paper's 20 dB) or ``noise_std`` (six figures, SI units); ``bias`` (six, SI).

    With ``snr_db``, a channel whose signal is zero in a flight (ay, p, r of a calm
    longitudinal flight) would get no noise at all; ``noise_floor_std`` (six figures, SI) is
    the least noise each channel gets whatever its power (a real sensor's own noise)."""

    snr_db: float | None = None
    noise_std: tuple[float, ...] | None = None
    bias: tuple[float, ...] = (0.0,) * 6
    noise_floor_std: tuple[float, ...] | None = None
    #: What the SNR refers to: each channel's own power (``'channel'``), or the mean power of
    #: all six together (``'all'``, as MATLAB's ``awgn(X, snr, 'measured')`` on a matrix
    #: measures it), which gives every channel the same noise.
    snr_reference: str = 'channel'

    def __post_init__(self) -> None:
        if self.snr_db is not None and not math.isfinite(self.snr_db):
            raise ValueError(f'imu snr_db must be finite, got {self.snr_db}')
        if self.snr_db is not None and self.noise_std is not None:
            raise ValueError('imu: give snr_db or noise_std, not both')
        if self.noise_floor_std is not None and self.snr_db is None:
            raise ValueError(
                'imu: noise_floor_std goes with snr_db (noise_std is already per channel)'
            )
        if self.snr_reference not in ('channel', 'all'):
            raise ValueError(
                f"imu snr_reference must be 'channel' or 'all', got {self.snr_reference!r}"
            )
        for name in ('noise_std', 'bias', 'noise_floor_std'):
            v = getattr(self, name)
            if v is None:
                continue
            arr = np.asarray(v, dtype=float)
            if arr.shape != (6,) or not np.isfinite(arr).all():
                raise ValueError(f'imu {name} must be six finite numbers, got {v}')
            if name != 'bias' and (arr < 0).any():
                raise ValueError(f'imu {name} must be >= 0')
            object.__setattr__(self, name, tuple(float(x) for x in arr))

    def noise_std_for(self, clean: np.ndarray) -> np.ndarray:
        """Per-channel noise standard deviation for this flight's clean signals (N, 6)."""
        if self.noise_std is not None:
            return np.asarray(self.noise_std)
        if self.snr_db is None or len(clean) == 0:
            return np.zeros(6)
        power = np.mean(clean**2, axis=0)
        if self.snr_reference == 'all':
            power = np.full(6, power.mean())
        std = np.sqrt(power / 10.0 ** (self.snr_db / 10.0))
        return std if self.noise_floor_std is None else np.maximum(std, self.noise_floor_std)

    def measure(self, clean: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Measured IMU signals from the clean ones (N, 6)."""
        std = self.noise_std_for(clean)
        noise = rng.standard_normal(clean.shape) * std
        return clean + noise + np.asarray(self.bias)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            'snr_db': self.snr_db,
            'noise_std': None if self.noise_std is None else list(self.noise_std),
            'bias': list(self.bias),
            'noise_floor_std': None
            if self.noise_floor_std is None
            else list(self.noise_floor_std),
        }
