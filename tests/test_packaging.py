"""The ROS 2 path: colcon build, source, run an installed executable and swift-launch."""

import os
from pathlib import Path
import re
import shutil
import subprocess
import sys

from swift_sim.flight import Flight

ROOT = Path(__file__).resolve().parents[1]


BIN = Path(sys.executable).parent


PACKAGES = ('swift_msgs_py', 'swift_sim', 'swift_control', 'swift_fdi')


def test_colcon_build_and_run_an_installed_executable(tmp_path):
    """The ROS 2 path: colcon build the four packages, source the install, run from it."""
    colcon = BIN / 'colcon'
    assert colcon.exists()
    ws = tmp_path / 'ws'
    (ws / 'src').mkdir(parents=True)
    # the repository as a user clones it into src/: the four packages and their tests/
    for p in (*PACKAGES, 'tests'):
        shutil.copytree(
            ROOT / p, ws / 'src' / p, ignore=shutil.ignore_patterns('*.egg-info', '__pycache__')
        )
    env = {**os.environ, 'PATH': f'{BIN}:{os.environ["PATH"]}', 'VIRTUAL_ENV': str(BIN.parent)}

    def call(cmd: list[str], cwd: Path, timeout_s: float) -> subprocess.CompletedProcess:
        return subprocess.run(
            cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout_s
        )

    build = call([str(colcon), 'build', '--event-handlers', 'console_direct-'], ws, 600)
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
    run = call(['bash', '-c', script], tmp_path, 300)
    assert run.returncode == 0, run.stdout + run.stderr
    assert Flight.load(out).ok

    # swift-launch from the install finds the launch files in share/ (the ament index)
    launcher = ws / 'install' / 'swift_msgs_py' / 'lib' / 'swift_msgs_py' / 'swift-launch'
    script = f'source {ws}/install/setup.bash && {launcher} swift_sim sil.launch.xml --show-args'
    run = call(['bash', '-c', script], tmp_path, 120)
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

    # colcon test finds each package's tests (setup.cfg points pytest at tests/<part>) and runs
    # them: swift_control's here, the others' count is what pytest collects in their folders
    select = ['--packages-select', 'swift_control', '--event-handlers', 'console_direct-']
    test = call([str(colcon), 'test', *select], ws, 600)
    assert test.returncode == 0, test.stdout[-3000:] + test.stderr[-3000:]
    results = ['--all', '--test-result-base', str(ws / 'build')]
    result = call([str(colcon), 'test-result', *results], ws, 60)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = re.search(r'Summary: (\d+) tests, (\d+) errors, (\d+) failures', result.stdout)
    assert summary is not None, result.stdout
    assert int(summary[1]) >= 6 and summary[2] == summary[3] == '0', result.stdout
    for p in ('swift_msgs_py', 'swift_sim', 'swift_fdi'):
        collect = call(
            [sys.executable, '-m', 'pytest', '--collect-only', '-q', '-p', 'no:cacheprovider'],
            ws / 'src' / p,
            120,
        )
        count = re.search(r'(\d+) tests? collected', collect.stdout)
        assert collect.returncode == 0 and count and int(count[1]) >= 20, (
            p,
            collect.stdout[-2000:],
        )
