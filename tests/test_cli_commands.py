"""swift-fdi: every subcommand dispatched and listed; tune; errors in one line."""

import json
from pathlib import Path
import subprocess
import sys

import pytest

BIN = Path(sys.executable).parent


def _run(*args, timeout=300):
    return subprocess.run(
        [str(BIN / 'swift-fdi'), *args], capture_output=True, text=True, timeout=timeout
    )


def test_tune_one_flight(tmp_path):
    flight = tmp_path / 'f.npz'
    r = subprocess.run(
        [
            str(BIN / 'swift-fdi'),
            'simulate',
            '--out',
            str(flight),
            '--surface',
            'elevator',
            '--duration',
            '30',
            '--at',
            '20',
            '--no-maneuvers',
            '--output-rate',
            '10',
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    r = _run('tune', '--flight', str(flight), '--out', str(tmp_path / 't'), '--evaluations', '4')
    assert r.returncode == 0, r.stderr
    result = json.loads((tmp_path / 't' / 'tuning.json').read_text())
    assert len(result['history']) == 4
    assert (tmp_path / 't' / 'tuning.png').stat().st_size > 10_000


@pytest.mark.parametrize(
    ('args', 'msg'),
    [
        (('tune', '--flight', 'missing.npz', '--out', 'x'), 'missing.npz'),
        (('tune', '--flight', 'bad.npz', '--out', 'x'), 'bad.npz: not a swift_sim flight file'),
        # play: a missing bag and a damaged one end in one line, no traceback after it
        (('play', 'no_such_bag'), 'no such bag'),
        (('play', 'damaged'), 'not a readable bag'),
    ],
)
def test_cli_errors_are_one_line(tmp_path, args, msg):
    (tmp_path / 'bad.npz').write_bytes(b'not a flight')
    (tmp_path / 'damaged').mkdir()
    (tmp_path / 'damaged' / 'metadata.yaml').write_text(
        'rosbag2_bagfile_information:\n  version: 9\n'
    )
    (tmp_path / 'damaged' / 'damaged_0.mcap').write_bytes(bytes(range(256)) * 20)
    r = subprocess.run(
        [str(BIN / 'swift-fdi'), *args], capture_output=True, text=True, cwd=tmp_path
    )
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and 'error' in lines[0] and msg in lines[0]


def test_every_subcommand_is_dispatched_and_listed():
    import argparse

    from swift_fdi import cli

    sub = next(
        a for a in cli._build_parser()._actions if isinstance(a, argparse._SubParsersAction)
    )
    assert set(sub.choices) == set(cli.COMMANDS)
    for name in cli.COMMANDS:
        assert f'``{name}``' in cli.__doc__, f'the cli docstring does not list {name}'


def test_swift_fdi_keeps_discovery_on_this_machine_unless_the_user_says():
    """What record, inject, play and demo see: LOCALHOST by default, the user's value kept."""
    import os
    import subprocess
    import sys

    code = (
        'import os\n'
        'from swift_fdi import cli\n'
        "cli.main(['simulate', '--out', 'x.npz', '--duration', '-1'])\n"
        "print(os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != 'ROS_AUTOMATIC_DISCOVERY_RANGE'}
    for given, want in ((None, 'LOCALHOST'), ('SUBNET', 'SUBNET')):
        run_env = env if given is None else {**env, 'ROS_AUTOMATIC_DISCOVERY_RANGE': given}
        r = subprocess.run(
            [sys.executable, '-c', code], env=run_env, capture_output=True, text=True
        )
        assert r.stdout.strip().splitlines()[-1] == want, r.stderr


def test_diagnostics_without_an_aggregator_is_one_line(tmp_path):
    import os

    env = {**os.environ, 'ROS_DOMAIN_ID': str(60 + os.getpid() % 30)}
    r = subprocess.run(
        [str(BIN / 'swift-fdi'), 'diagnostics', '--timeout', '1'],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert 'no /diagnostics_agg in 1 s' in r.stderr
