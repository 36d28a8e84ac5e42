"""swift-fdi simulate and figures; bad input refused in one line."""

from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from swift_sim.flight import Flight

BIN = Path(sys.executable).parent


def _run(*args, cwd=None, timeout=300, **kw):
    return subprocess.run(
        [str(BIN / 'swift-fdi'), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        **kw,
    )


def test_simulate_writes_a_flight_and_plots(tmp_path):
    out = tmp_path / 'el50.npz'
    r = _run(
        'simulate',
        '--out',
        str(out),
        '--surface',
        'elevator',
        '--value',
        '0.5',
        '--at',
        '20',
        '--duration',
        '40',
        '--controller',
        'lqr',
        '--turbulence',
        'light',
        '--plot',
    )
    assert r.returncode == 0, r.stderr
    f = Flight.load(out)
    assert f.ok and len(f) == 40 * 50
    assert f.label.sum() == 20 * 50
    assert np.isfinite(f.imu).all()
    for suffix in ('imu', 'dynamics', 'elevator'):
        assert (tmp_path / f'el50_{suffix}.png').stat().st_size > 10_000


@pytest.mark.parametrize(
    ('args', 'field'),
    [
        (['--surface', 'elevator', '--value', '1.5'], 'loss of effectiveness'),
        (['--surface', 'elevator', '--value', 'nan'], 'loss of effectiveness'),
        (['--duration', '-5'], 'duration_s'),
        (['--surface', 'elevator', '--at', '500'], 'outside the flight'),
    ],
)
def test_simulate_refuses_bad_input_in_one_line(tmp_path, args, field):
    out = tmp_path / 'x.npz'
    r = _run('simulate', '--out', str(out), '--duration', '180', *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], r.stderr
    assert not out.exists()


def test_unknown_surface_is_refused_by_the_parser(tmp_path):
    r = _run('simulate', '--out', str(tmp_path / 'x.npz'), '--surface', 'flap')
    assert r.returncode == 2 and 'flap' in r.stderr


def test_figures_simulates_the_paper_flights(tmp_path):
    r = _run('figures', '--out', str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert '+1.476' in r.stdout and '-10.824' in r.stdout
    for name in (
        'fig06_elevator_actual_open_loop.png',
        'fig07_08_imu_elevator50_open_loop.png',
        'fig09_dynamics_elevator50_open_loop.png',
        'fig18_elevator_actual_closed_loop.png',
    ):
        assert (tmp_path / name).stat().st_size > 10_000
        assert name in r.stdout
    assert Flight.load(tmp_path / 'closed_loop_loe50.npz').ok


def test_inject_refuses_a_namespace_ros_cannot_name():
    r = _run('inject', '--surface', 'elevator', '--loe', '0.5', '--namespace', 'uav 1')
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--namespace 'uav 1'" in lines[0], r.stderr
