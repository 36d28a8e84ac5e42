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
    the paper's 20 dB) or ``noise_std`` (six figures, SI units); ``bias`` (six, SI)."""

    snr_db: float | None = None
    noise_std: tuple[float, ...] | None = None
    bias: tuple[float, ...] = (0.0,) * 6

    def __post_init__(self) -> None:
        if self.snr_db is not None and not math.isfinite(self.snr_db):
            raise ValueError(f'imu snr_db must be finite, got {self.snr_db}')
        if self.snr_db is not None and self.noise_std is not None:
            raise ValueError('imu: give snr_db or noise_std, not both')
        for name in ('noise_std', 'bias'):
            v = getattr(self, name)
            if v is None:
                continue
            arr = np.asarray(v, dtype=float)
            if arr.shape != (6,) or not np.isfinite(arr).all():
                raise ValueError(f'imu {name} must be six finite numbers, got {v}')
            if name == 'noise_std' and (arr < 0).any():
                raise ValueError('imu noise_std must be >= 0')
            object.__setattr__(self, name, tuple(float(x) for x in arr))

    def noise_std_for(self, clean: np.ndarray) -> np.ndarray:
        """Per-channel noise standard deviation for this flight's clean signals (N, 6)."""
        if self.noise_std is not None:
            return np.asarray(self.noise_std)
        if self.snr_db is None or len(clean) == 0:
            return np.zeros(6)
        power = np.mean(clean**2, axis=0)
        return np.sqrt(power / 10.0 ** (self.snr_db / 10.0))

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
        }
