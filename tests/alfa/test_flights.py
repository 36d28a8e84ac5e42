"""ALFA flights: CSV -> rosbag2 -> arrays exactly, damaged CSVs refused by file and line."""

from __future__ import annotations

import json
from pathlib import Path
import re
import subprocess
import sys

import numpy as np
import pytest
from swift_fdi.alfa import flights as alfa
from swift_fdi.offline.bag_reader import read_imu

BAGS = Path(__file__).resolve().parents[2] / 'bags'


ALFA_ELEVATOR = BAGS / 'carbonZ_2018-09-11-14-41-51_elevator_failure'


BIN = Path(sys.executable).parent


def swift_fdi(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / 'swift-fdi'), *map(str, args)], capture_output=True, text=True, timeout=120
    )


def _alfa_folder(tmp: Path, name: str = 'carbonZ_test_elevator_failure') -> Path:
    """A three-topic ALFA flight in the dataset's CSV format (values from a real flight)."""
    d = tmp / name
    d.mkdir()
    imu_cols = ['%time', 'field.header.seq', 'field.header.stamp', 'field.header.frame_id']
    imu_cols += [f'field.{c}' for c in alfa._IMU_FIELDS]
    rows = []
    for i in range(30):
        t = 1536691595309188248 + i * 100_000_000
        vals = {c: 0.0 for c in alfa._IMU_FIELDS}
        vals.update(
            {
                'orientation_covariance0': -1.0,
                'angular_velocity.x': 0.49,
                'angular_velocity.y': 0.02,
                'linear_acceleration.z': 9.59,
            }
        )
        rows.append(
            [str(t + 2_000_000), str(3396 + i), str(t), 'base_link']
            + [repr(vals[c]) for c in alfa._IMU_FIELDS]
        )
    (d / f'{name}-mavros-imu-data_raw.csv').write_text(
        '\n'.join(','.join(r) for r in [imu_cols, *rows]) + '\n'
    )
    roll = [
        '%time,field.header.seq,field.header.stamp,field.header.frame_id,field.commanded,'
        'field.measured'
    ]
    for i in range(60):
        t = 1536691595360097048 + i * 50_000_000
        roll.append(f'{t + 700_000},{5170 + i},{t},NED,35.27,{6.19 + 0.1 * i:.2f}')
    (d / f'{name}-mavros-nav_info-roll.csv').write_text('\n'.join(roll) + '\n')
    (d / f'{name}-failure_status-elevator.csv').write_text(
        '%time,field.data\n1536691597309188248,1\n1536691597809188248,1\n'
    )
    (d / f'{name}-mavros-wind_estimation.csv').write_text('%time,field.x\n1,2\n')
    return d


def test_alfa_csv_to_bag_and_back(tmp_path):
    folder = _alfa_folder(tmp_path)
    flight = alfa.read_csv_flight(folder)
    assert flight.failures == {'elevator': pytest.approx(1536691597.309188248)}
    assert flight.skipped == [f'{folder.name}-mavros-wind_estimation.csv']
    roll = flight.topics['/mavros/nav_info/roll']
    assert roll.columns['commanded_rad'][0] == pytest.approx(np.radians(35.27))
    res = swift_fdi('import-alfa', folder, '--out', tmp_path / 'bags')
    assert res.returncode == 0, res.stderr
    assert 'Keipour' in res.stdout
    bag = tmp_path / 'bags' / folder.name
    back = alfa.load_flight(bag)
    for name, topic in flight.topics.items():
        other = back.topics[name]
        assert np.array_equal(topic.t_ns, other.t_ns) and np.array_equal(
            topic.stamp_ns, other.stamp_ns
        )
        for col, values in topic.columns.items():
            assert np.array_equal(values, other.columns[col]), (name, col)
    t, X = back.imu()
    assert np.allclose(X[0], [0, 0, -9.59, 0.49, -0.02, 0])  # FLU -> FRD
    stream = read_imu(bag, '/mavros/imu/data_raw')
    assert stream.rate_hz == pytest.approx(10.0) and stream.t_s[0] == pytest.approx(t[0])
    again = swift_fdi('import-alfa', folder, '--out', tmp_path / 'bags')
    assert again.returncode == 2 and 'exists' in again.stderr


@pytest.mark.parametrize(
    'damage, pattern',
    [
        (lambda p: p.write_text(p.read_text()[:-40]), r'imu-data_raw.csv:31: \d+ fields'),
        (
            lambda p: p.write_text(p.read_text().replace(',0.49,', ',abc,', 1)),
            r"imu-data_raw.csv:2: field.angular_velocity.x = 'abc' is not a number",
        ),
        (
            lambda p: p.write_text(p.read_text().replace('field.angular_velocity.x', 'w', 1)),
            r'imu-data_raw.csv:1: missing columns',
        ),
        (lambda p: p.unlink(), 'no .*mavros-imu-data_raw.csv'),
        (lambda p: p.write_text(p.read_text().splitlines()[0] + '\n'), 'no data rows'),
        (
            lambda p: p.write_text(p.read_text().replace(',0.49,', ',nan,', 1)),
            r"imu-data_raw.csv:2: field.angular_velocity.x = 'nan' is not finite",
        ),
        (
            lambda p: p.write_bytes(bytes(range(128, 256)) * 40),
            r'imu-data_raw.csv: not a text CSV \(byte 0 cannot be read as utf-8\)',
        ),
    ],
)
def test_alfa_bad_csv_is_refused_naming_file_and_line(tmp_path, damage, pattern):
    folder = _alfa_folder(tmp_path)
    damage(folder / f'{folder.name}-mavros-imu-data_raw.csv')
    res = swift_fdi('import-alfa', folder, '--out', tmp_path / 'bags')
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(pattern, lines[0]), lines
    assert not (tmp_path / 'bags' / folder.name).exists()


def test_shipped_alfa_flight():
    """The converted real flight in bags/: the elevator locks 117.88 s into the log."""
    flight = alfa.load_flight(ALFA_ELEVATOR)
    assert flight.failures['elevator'] - flight.start_s == pytest.approx(117.88, abs=0.01)
    assert len(flight.topics[alfa.IMU_RAW_TOPIC]) > 1200
    index = json.loads((BAGS / 'sample_bags.json').read_text())
    assert 'Keipour' in index[ALFA_ELEVATOR.name]['citation']
