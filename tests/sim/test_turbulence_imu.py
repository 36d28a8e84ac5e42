"""Dryden intensities against MIL-F-8785C, and the IMU's SNR noise."""

import numpy as np
import pytest
from swift_sim.imu import ImuModel
from swift_sim.turbulence import DRYDEN, dryden_gusts


@pytest.mark.parametrize('level', ['light', 'moderate'])
def test_dryden_gust_intensity_matches_sigma(level):
    dt = 0.005
    # 4000 s at 200 Hz: many correlation times (L_u / V = 13 s) for a stable estimate
    gusts = dryden_gusts(int(4000 / dt), dt, 15.0, level, np.random.default_rng(3))
    p = DRYDEN[level]
    std = gusts.std(axis=0)
    assert std[0] == pytest.approx(p.sigma_u_mps, rel=0.12)
    assert std[1] == pytest.approx(p.sigma_v_mps, rel=0.12)
    assert std[2] == pytest.approx(p.sigma_w_mps, rel=0.12)
    assert np.abs(gusts.mean(axis=0)).max() < 0.3


def test_dryden_correlation_time_follows_the_scale_length():
    dt = 0.005
    g = dryden_gusts(int(2000 / dt), dt, 15.0, 'light', np.random.default_rng(4))[:, 0]
    g = g - g.mean()
    lag = int(200.0 / 15.0 / dt)  # one L_u / V: H_u is first order, so rho = exp(-1)
    rho = np.dot(g[:-lag], g[lag:]) / np.dot(g, g)
    assert rho == pytest.approx(np.exp(-1), abs=0.12)


def test_no_turbulence_is_calm_and_unknown_level_is_refused():
    assert not dryden_gusts(100, 0.005, 15.0, 'none', np.random.default_rng(0)).any()
    with pytest.raises(ValueError, match='turbulence'):
        dryden_gusts(100, 0.005, 15.0, 'severe', np.random.default_rng(0))


def test_snr_sets_the_noise_power_per_signal():
    t = np.linspace(0, 100, 20000)
    clean = np.column_stack([np.sin(t * (i + 1)) * (i + 1) + i for i in range(6)])
    noisy = ImuModel(snr_db=20.0).measure(clean, np.random.default_rng(0))
    noise = noisy - clean
    snr = 10 * np.log10(np.mean(clean**2, axis=0) / np.mean(noise**2, axis=0))
    assert snr == pytest.approx(np.full(6, 20.0), abs=0.2)


def test_a_noise_floor_keeps_a_silent_channel_noisy_and_all_channels_share_one_power():
    t = np.linspace(0, 100, 20000)
    clean = np.column_stack(
        [np.sin(t) * 5.0, np.zeros_like(t), np.full_like(t, 9.8)] + [np.zeros_like(t)] * 3
    )
    floor = (0.1, 0.1, 0.1, 0.01, 0.01, 0.01)
    per_channel = ImuModel(snr_db=20.0).noise_std_for(clean)
    assert per_channel[1] == 0.0 and per_channel[3] == 0.0  # the SNR rule alone: noiseless
    floored = ImuModel(snr_db=20.0, noise_floor_std=floor).noise_std_for(clean)
    assert np.allclose(floored[[1, 3, 4, 5]], [0.1, 0.01, 0.01, 0.01])
    assert floored[2] == pytest.approx(per_channel[2])  # above the floor: the SNR rule
    shared = ImuModel(snr_db=20.0, snr_reference='all').noise_std_for(clean)
    assert np.allclose(shared, shared[0]) and shared[0] == pytest.approx(
        np.sqrt(np.mean(clean**2) / 100.0)
    )
    with pytest.raises(ValueError, match='snr_reference'):
        ImuModel(snr_db=20.0, snr_reference='frame')
    with pytest.raises(ValueError, match='noise_floor_std'):
        ImuModel(noise_floor_std=floor)


def test_imu_is_seeded_and_biased():
    clean = np.zeros((1000, 6))
    model = ImuModel(noise_std=(0.1,) * 6, bias=(0.5, 0, 0, 0, 0, 0.01))
    a = model.measure(clean, np.random.default_rng(7))
    b = model.measure(clean, np.random.default_rng(7))
    assert np.array_equal(a, b)
    assert a[:, 0].mean() == pytest.approx(0.5, abs=0.02)
    assert ImuModel().measure(clean, np.random.default_rng(0)).any() == np.False_


@pytest.mark.parametrize(
    ('kwargs', 'field'),
    [
        ({'snr_db': float('nan')}, 'snr_db'),
        ({'noise_std': (0.1, 0.1)}, 'noise_std'),
        ({'noise_std': (-1.0,) * 6}, 'noise_std'),
        ({'bias': (float('inf'),) * 6}, 'bias'),
    ],
)
def test_bad_imu_settings_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ImuModel(**kwargs)
