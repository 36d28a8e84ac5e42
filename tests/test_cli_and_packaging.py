"""The swift-fdi command line, the pure cores, and the ROS 2 (colcon) path."""

import os
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np
import pytest
from swift_sim.flight import Flight

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
PACKAGES = ('swift_msgs_py', 'swift_sim', 'swift_control', 'swift_fdi')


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


def test_colcon_build_and_run_an_installed_executable(tmp_path):
    """The ROS 2 path: colcon build the four packages, source the install, run from it."""
    colcon = BIN / 'colcon'
    assert colcon.exists()
    ws = tmp_path / 'ws'
    (ws / 'src').mkdir(parents=True)
    for p in PACKAGES:
        shutil.copytree(
            ROOT / p, ws / 'src' / p, ignore=shutil.ignore_patterns('*.egg-info', '__pycache__')
        )
    env = {**os.environ, 'PATH': f'{BIN}:{os.environ["PATH"]}', 'VIRTUAL_ENV': str(BIN.parent)}
    build = subprocess.run(
        [str(colcon), 'build', '--event-handlers', 'console_direct-'],
        cwd=ws,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    for p in PACKAGES:
        assert (ws / 'install' / p / 'share' / p / 'package.xml').exists()
        marker = ws / 'install' / p / 'share' / 'ament_index' / 'resource_index' / 'packages' / p
        assert marker.exists()
    exe = ws / 'install' / 'swift_fdi' / 'lib' / 'swift_fdi' / 'swift-fdi'
    assert exe.exists()
    out = tmp_path / 'from_install.npz'
    script = (
        f'source {ws}/install/setup.bash && {exe} simulate --out {out} --duration 5 --no-maneuvers'
    )
    # run outside the source tree so the installed copy, not the editable one, is imported
    run = subprocess.run(
        ['bash', '-c', script],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert Flight.load(out).ok

    # swift-launch from the install finds the launch files in share/ (the ament index)
    launcher = ws / 'install' / 'swift_msgs_py' / 'lib' / 'swift_msgs_py' / 'swift-launch'
    script = f'source {ws}/install/setup.bash && {launcher} swift_sim sil.launch.xml --show-args'
    run = subprocess.run(
        ['bash', '-c', script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0 and 'real_time_factor' in run.stdout, run.stderr

    # an installed node runs and speaks over DDS, with the models installed beside it
    import rclpy
    from swift_fdi.live.graph import GraphObserver
    from swift_msgs_py.names import DIAG_ELEVATOR

    domain = 60 + os.getpid() % 30
    detector = ws / 'install' / 'swift_fdi' / 'lib' / 'swift_fdi' / 'svm_detector'
    script = f'source {ws}/install/setup.bash && exec {detector} --ros-args -p surface:=elevator'
    node = subprocess.Popen(
        ['bash', '-c', script],
        cwd=tmp_path,
        env={**env, 'ROS_DOMAIN_ID': str(domain)},
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    obs = GraphObserver(context=ctx, name='colcon_probe')
    try:
        up = obs.spin_until(
            lambda: obs.latest(DIAG_ELEVATOR) is not None or node.poll() is not None, 60
        )
        assert up and node.poll() is None, node.communicate(timeout=10)[0]
        status = obs.latest(DIAG_ELEVATOR)
        assert status.values['model'].startswith('elevator@')
        assert status.message == 'waiting for the first sample'
    finally:
        obs.destroy_node()
        rclpy.try_shutdown(context=ctx)
        node.send_signal(2)
        out_text = node.communicate(timeout=20)[0]
    assert node.returncode == 0, out_text


@pytest.mark.parametrize(
    ('exe', 'args', 'field'),
    [
        ('simulator', ['-p', 'real_time_factor:=-1'], 'real_time_factor'),
        ('simulator', ['-p', 'turbulence:=storm'], 'turbulence'),
        ('lqr_controller', ['-p', 'design:=pid'], 'design'),
        ('imu_filter', ['-p', 'window:=0'], 'window'),
        ('svm_detector', ['-p', 'surface:=rudder'], 'surface'),
        ('svm_detector', ['-p', 'model_dir:=/nonexistent'], 'manifest'),
        ('control_response', ['-p', 'model_dir:=/nonexistent'], 'control_response.json'),
    ],
)
def test_a_node_with_a_bad_parameter_exits_in_one_line(exe, args, field):
    r = subprocess.run(
        [str(BIN / exe), '--ros-args', *args],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, 'ROS_DOMAIN_ID': str(50 + os.getpid() % 40)},
    )
    assert r.returncode == 2, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith('error: ') and field in last, r.stderr
