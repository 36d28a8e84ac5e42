"""ALFA flights (real flight data) from their CSV folders or from converted rosbag2 files.

The AirLab Failure and Anomaly dataset: Keipour, Mousaei, Scherer, "ALFA: A Dataset for UAV
Fault and Anomaly Detection", International Journal of Robotics Research, 2021
(arXiv:1907.06268). A Carbon Z T-28 with surfaces locked in place (elevator, aileron, rudder)
and engine failures. One folder per flight, one CSV per ROS 1 topic as ``rostopic echo -p``
writes it: ``%time`` (receipt time, ns since the epoch), then ``field.*`` columns.

:func:`load_flight` reads a flight (CSV folder or converted bag) into an :class:`AlfaFlight`:
per topic the receipt times, header stamps and named columns in SI units (the CSVs' degrees
become radians). :func:`write_bag` writes it as rosbag2 with ROS 2 standard messages only,
so a stock ROS 2 install plays it (no custom interfaces; ALFA's own mavros types have no
ROS 2 counterpart); the mapping is :data:`TOPICS`. A malformed or incomplete CSV is refused
with the file and line named. Reading CSVs needs no ROS (the bag functions import rosbags'
side when called).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
import math
from pathlib import Path

import numpy as np
from swift_msgs_py.frames import BODY_FRAME_FLU, imu_flu_to_frd

CITATION = (
    'Keipour, Mousaei, Scherer, "ALFA: A Dataset for UAV Fault and Anomaly Detection", '
    'The International Journal of Robotics Research, 2021 (arXiv:1907.06268)'
)
IMU_RAW_TOPIC = '/mavros/imu/data_raw'
FAILURE_PREFIX = '/failure_status/'
#: Failure kinds (the ground-truth topics' last name part).
FAILURE_KINDS = ('elevator', 'aileron', 'rudder', 'engines')

_IMU_FIELDS = (
    [f'orientation.{a}' for a in 'xyzw']
    + [f'orientation_covariance{i}' for i in range(9)]
    + [f'angular_velocity.{a}' for a in 'xyz']
    + [f'angular_velocity_covariance{i}' for i in range(9)]
    + [f'linear_acceleration.{a}' for a in 'xyz']
    + [f'linear_acceleration_covariance{i}' for i in range(9)]
)


@dataclass(frozen=True)
class TopicFormat:
    """How one ALFA topic is read and written: the message type in the bag, the CSV columns
    (``field.`` left off) -> the names they get (with their SI unit), a scale to SI, and
    whether the CSV has a ROS header."""

    msgtype: str
    columns: dict[str, str]
    scale: float = 1.0
    header: bool = True


def _attitude() -> TopicFormat:
    return TopicFormat(
        'sensor_msgs/msg/JointState',
        {'commanded': 'commanded_rad', 'measured': 'measured_rad'},
        math.pi / 180.0,
    )


#: The topics converted (the others in a folder are listed and left out).
TOPICS: dict[str, TopicFormat] = {
    IMU_RAW_TOPIC: TopicFormat('sensor_msgs/msg/Imu', {c: c for c in _IMU_FIELDS}),
    '/mavros/imu/data': TopicFormat('sensor_msgs/msg/Imu', {c: c for c in _IMU_FIELDS}),
    '/mavros/nav_info/roll': _attitude(),
    '/mavros/nav_info/pitch': _attitude(),
    '/mavros/nav_info/yaw': _attitude(),
    '/mavros/nav_info/airspeed': TopicFormat(
        'sensor_msgs/msg/JointState', {'commanded': 'commanded_mps', 'measured': 'measured_mps'}
    ),
    '/mavros/nav_info/velocity': TopicFormat(
        'sensor_msgs/msg/JointState',
        {f'{k}_{a}': f'{k}_{a}_mps' for k in ('des', 'meas') for a in 'xyz'},
    ),
    '/mavros/rc/out': TopicFormat(
        'sensor_msgs/msg/JointState', {f'channels{i}': f'channel{i}_us' for i in range(8)}
    ),
    '/mavros/vfr_hud': TopicFormat(
        'sensor_msgs/msg/JointState',
        {
            'airspeed': 'airspeed_mps',
            'groundspeed': 'groundspeed_mps',
            'heading': 'heading_deg',
            'throttle': 'throttle',
            'altitude': 'altitude_m',
            'climb': 'climb_mps',
        },
    ),
    '/mavctrl/rpy': TopicFormat(
        'geometry_msgs/msg/Vector3Stamped',
        {'x': 'roll_rad', 'y': 'pitch_rad', 'z': 'yaw_rad'},
        header=False,
    ),
    **{
        f'{FAILURE_PREFIX}{k}': TopicFormat('std_msgs/msg/Int8', {'data': 'code'}, header=False)
        for k in FAILURE_KINDS
    },
}


class AlfaError(ValueError):
    """An ALFA flight that cannot be read; the message names the file (and line)."""


@dataclass
class AlfaTopic:
    """One topic of a flight: receipt times (ns), header stamps (ns) and frame, columns."""

    name: str
    t_ns: np.ndarray
    stamp_ns: np.ndarray
    frame_id: str
    columns: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.t_ns)


@dataclass
class AlfaFlight:
    """One ALFA flight; ``topics`` by ROS topic name."""

    name: str
    source: Path
    topics: dict[str, AlfaTopic]
    skipped: list[str] = field(default_factory=list)  # CSVs of topics not converted

    @property
    def failures(self) -> dict[str, float]:
        """Failure kind -> onset (s since the epoch): the ground-truth topic's first message."""
        return {
            name.removeprefix(FAILURE_PREFIX): topic.t_ns[0] * 1e-9
            for name, topic in self.topics.items()
            if name.startswith(FAILURE_PREFIX) and len(topic)
        }

    @property
    def start_s(self) -> float:
        """The first message of the flight, s since the epoch."""
        return min(t.t_ns[0] for t in self.topics.values() if len(t)) * 1e-9

    def imu(self) -> tuple[np.ndarray, np.ndarray]:
        """(header stamps s, (n, 6) ax, ay, az, p, q, r in body FRD) of the raw IMU."""
        imu = self.topics[IMU_RAW_TOPIC]
        c = imu.columns
        flu = np.column_stack(
            [c[f'linear_acceleration.{a}'] for a in 'xyz']
            + [c[f'angular_velocity.{a}'] for a in 'xyz']
        )
        return imu.stamp_ns * 1e-9, imu_flu_to_frd(flu)


# --- CSV ---------------------------------------------------------------------------------
def topic_of_csv(folder: Path, csv_path: Path) -> str:
    """``<flight>-mavros-nav_info-roll.csv`` -> ``/mavros/nav_info/roll``."""
    stem = csv_path.stem.removeprefix(folder.name + '-')
    return '/' + stem.replace('-', '/')


def read_csv_topic(path: Path, topic: str) -> AlfaTopic:
    """One CSV as an :class:`AlfaTopic`; AlfaError naming the file and line on bad input
    (bytes that are not text, a NaN or infinite value: none of ALFA's flights has one)."""
    try:
        return _read_csv_topic(path, topic)
    except UnicodeDecodeError as exc:
        raise AlfaError(
            f'{path}: not a text CSV (byte {exc.start} cannot be read as {exc.encoding})'
        ) from None


def _read_csv_topic(path: Path, topic: str) -> AlfaTopic:
    fmt = TOPICS[topic]
    with path.open(newline='', encoding='utf-8') as f:
        rows = csv.reader(f)
        header = next(rows, None)
        if not header or header[0] != '%time':
            raise AlfaError(f'{path}:1: not a rostopic CSV (the first column must be %time)')
        times = ['%time'] + (['field.header.stamp'] if fmt.header else [])
        want = times + (['field.header.frame_id'] if fmt.header else [])
        want += [f'field.{c}' for c in fmt.columns]
        missing = [c for c in want if c not in header]
        if missing:
            raise AlfaError(f'{path}:1: missing columns {missing}')
        t_idx = [header.index(c) for c in times]
        v_idx = [header.index(f'field.{c}') for c in fmt.columns]
        frame_col = header.index('field.header.frame_id') if fmt.header else None
        stamps, values, frame_id = [], [], ''
        for lineno, row in enumerate(rows, start=2):
            if len(row) != len(header):
                raise AlfaError(
                    f'{path}:{lineno}: {len(row)} fields, the header has {len(header)} '
                    '(a truncated or malformed line)'
                )
            for i in t_idx:
                if not row[i].isdigit():
                    raise AlfaError(
                        f'{path}:{lineno}: {header[i]} = {row[i]!r} is not whole nanoseconds'
                    )
            try:
                values.append([float(row[i]) for i in v_idx])
            except ValueError:
                bad = next(i for i in v_idx if not _is_float(row[i]))
                raise AlfaError(
                    f'{path}:{lineno}: {header[bad]} = {row[bad]!r} is not a number'
                ) from None
            if not all(math.isfinite(v) for v in values[-1]):
                bad = next(i for i in v_idx if not math.isfinite(float(row[i])))
                raise AlfaError(f'{path}:{lineno}: {header[bad]} = {row[bad]!r} is not finite')
            stamps.append([int(row[i]) for i in t_idx])  # exact: float64 cannot hold epoch ns
            if frame_col is not None:
                frame_id = row[frame_col]
    if not values:
        raise AlfaError(f'{path}: no data rows')
    times_ns = np.asarray(stamps, dtype=np.int64)
    t_ns, stamp_ns = times_ns[:, 0], times_ns[:, -1]
    back = np.flatnonzero(np.diff(t_ns) < 0)
    if len(back):
        raise AlfaError(f'{path}:{int(back[0]) + 3}: %time goes back')
    data = np.asarray(values) * fmt.scale
    cols = {name: data[:, j] for j, name in enumerate(fmt.columns.values())}
    if fmt.msgtype == 'sensor_msgs/msg/Imu' and frame_id != BODY_FRAME_FLU:
        raise AlfaError(f'{path}: IMU frame {frame_id!r}, expected {BODY_FRAME_FLU} (FLU)')
    return AlfaTopic(topic, t_ns, stamp_ns, frame_id, cols)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_csv_flight(folder: str | Path) -> AlfaFlight:
    """A flight folder of CSVs; AlfaError when it is not one or a CSV is bad."""
    folder = Path(folder)
    if not folder.is_dir():
        raise AlfaError(f'{folder}: no such flight folder')
    topics, skipped = {}, []
    for path in sorted(folder.glob('*.csv')):
        topic = topic_of_csv(folder, path)
        if topic in TOPICS:
            topics[topic] = read_csv_topic(path, topic)
        else:
            skipped.append(path.name)
    if IMU_RAW_TOPIC not in topics:
        raise AlfaError(
            f'{folder}: no {folder.name}-mavros-imu-data_raw.csv: not an ALFA flight folder'
        )
    return AlfaFlight(folder.name, folder, topics, skipped)


def flight_folders(path: str | Path, alfa_only: bool = False) -> list[Path]:
    """``path`` if it is a flight folder (CSV or bag), else the flight folders in it;
    ``alfa_only`` leaves out bags that are not converted ALFA flights (a SIL recording)."""
    path = Path(path)
    if not path.is_dir():
        raise AlfaError(f'{path}: no such folder')
    if _is_flight(path):
        return [path]
    found = sorted(p for p in path.iterdir() if p.is_dir() and _is_flight(p))
    if alfa_only:
        found = [p for p in found if _is_alfa(p)]
    if not found:
        raise AlfaError(f'{path}: neither an ALFA flight folder nor a folder of them')
    return found


def _is_flight(p: Path) -> bool:
    return (p / 'metadata.yaml').exists() or any(p.glob(f'{p.name}-*.csv'))


def _is_alfa(p: Path) -> bool:
    meta = p / 'metadata.yaml'
    return not meta.exists() or IMU_RAW_TOPIC in meta.read_text()


def load_flight(path: str | Path) -> AlfaFlight:
    """A flight from its CSV folder or from a bag :func:`write_bag` wrote."""
    path = Path(path)
    return read_bag_flight(path) if (path / 'metadata.yaml').exists() else read_csv_flight(path)


# --- rosbag2 -----------------------------------------------------------------------------
def _messages(topic: AlfaTopic):
    """(t_ns, message) of one topic, built with the rosbags Kilted types."""
    from swift_msgs_py.bags import TYPESTORE

    T = TYPESTORE.types
    fmt = TOPICS[topic.name]
    Time, Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']
    names = list(fmt.columns.values())
    cols = np.column_stack([topic.columns[n] for n in names])
    empty = np.zeros(0)
    for k in range(len(topic)):
        st = int(topic.stamp_ns[k])
        header = Header(Time(st // 1_000_000_000, st % 1_000_000_000), topic.frame_id)
        row = cols[k]
        if fmt.msgtype == 'sensor_msgs/msg/Imu':
            v = dict(zip(names, row, strict=True))
            V3, Q = T['geometry_msgs/msg/Vector3'], T['geometry_msgs/msg/Quaternion']

            def cov(prefix: str, v=v) -> np.ndarray:
                return np.array([v[f'{prefix}_covariance{i}'] for i in range(9)])

            msg = T[fmt.msgtype](
                header,
                Q(*(v[f'orientation.{a}'] for a in 'xyzw')),
                cov('orientation'),
                V3(*(v[f'angular_velocity.{a}'] for a in 'xyz')),
                cov('angular_velocity'),
                V3(*(v[f'linear_acceleration.{a}'] for a in 'xyz')),
                cov('linear_acceleration'),
            )
        elif fmt.msgtype == 'sensor_msgs/msg/JointState':
            msg = T[fmt.msgtype](header, list(names), row.copy(), empty, empty)
        elif fmt.msgtype == 'geometry_msgs/msg/Vector3Stamped':
            msg = T[fmt.msgtype](header, T['geometry_msgs/msg/Vector3'](*row))
        else:  # std_msgs/Int8
            msg = T[fmt.msgtype](int(row[0]))
        yield int(topic.t_ns[k]), msg


def write_bag(
    flight: AlfaFlight, out: str | Path, storage: str = 'mcap', name: str | None = None
) -> Path:
    """The flight as a rosbag2 folder ``out`` (log time = the CSVs' receipt times; files
    named after ``name``, default the folder)."""
    from swift_msgs_py.bags import TYPESTORE, BagWriter, TopicSpec

    out = Path(out)
    specs = {name: TopicSpec(TOPICS[name].msgtype) for name in flight.topics}
    stream = sorted(
        ((t, name, msg) for name, topic in flight.topics.items() for t, msg in _messages(topic)),
        key=lambda x: x[0],
    )
    with BagWriter(out, specs, storage, name=name) as writer:
        for t_ns, name, msg in stream:
            writer.write(name, t_ns, TYPESTORE.serialize_cdr(msg, TOPICS[name].msgtype))
    return out


def read_bag_flight(path: str | Path) -> AlfaFlight:
    """A flight from the bag :func:`write_bag` wrote (the same columns, SI units)."""
    from swift_fdi.offline.bag_reader import open_bag

    path = Path(path)
    reader = open_bag(path)
    raw: dict[str, list] = {}
    try:
        conns = [c for c in reader.connections if c.topic in TOPICS]
        for conn, t_ns, data in reader.messages(connections=conns):
            raw.setdefault(conn.topic, []).append((t_ns, reader.deserialize(data, conn.msgtype)))
    except Exception as exc:
        raise AlfaError(f'{path}: damaged bag: {exc}') from None
    finally:
        reader.close()
    if IMU_RAW_TOPIC not in raw:
        raise AlfaError(f'{path}: no {IMU_RAW_TOPIC}: not a converted ALFA flight')
    topics = {}
    for name, msgs in raw.items():
        fmt = TOPICS[name]
        t_ns = np.array([t for t, _ in msgs], dtype=np.int64)
        if fmt.header:
            stamp_ns = np.array(
                [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for _, m in msgs],
                dtype=np.int64,
            )
            frame_id = msgs[0][1].header.frame_id
        else:
            stamp_ns, frame_id = t_ns, ''
        cols = {n: np.array([_value(m, fmt, n) for _, m in msgs]) for n in fmt.columns.values()}
        topics[name] = AlfaTopic(name, t_ns, stamp_ns, frame_id, cols)
    return AlfaFlight(path.name, path, topics)


def _value(msg, fmt: TopicFormat, name: str) -> float:
    if fmt.msgtype == 'sensor_msgs/msg/Imu':
        if '_covariance' in name:
            part, i = name.split('_covariance')
            return float(getattr(msg, f'{part}_covariance')[int(i)])
        part, axis = name.split('.')
        return float(getattr(getattr(msg, part), axis))
    if fmt.msgtype == 'sensor_msgs/msg/JointState':
        return float(msg.position[list(msg.name).index(name)])
    if fmt.msgtype == 'geometry_msgs/msg/Vector3Stamped':
        return float(getattr(msg.vector, 'xyz'[list(fmt.columns.values()).index(name)]))
    return float(msg.data)


def import_flights(
    path: str | Path, out: str | Path, storage: str = 'mcap', log=print
) -> list[Path]:
    """Convert the flight(s) at ``path`` into ``out/<flight name>/`` rosbag2 folders. Every
    flight is read before anything is written; a bag is written under a temporary name and
    renamed when complete, so a failure leaves nothing that looks like a bag."""
    import shutil

    folders = flight_folders(path)
    out = Path(out)
    targets = [out / f.name for f in folders]
    exists = [str(t) for t in targets if t.exists()]
    if exists:
        raise AlfaError(f'{exists[0]} exists: remove it or choose another --out')
    flights = [read_csv_flight(f) for f in folders]
    out.mkdir(parents=True, exist_ok=True)
    for flight, target in zip(flights, targets, strict=True):
        tmp = out / f'.{flight.name}.partial'
        shutil.rmtree(tmp, ignore_errors=True)
        try:
            write_bag(flight, tmp, storage, name=flight.name)
            tmp.rename(target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        n = sum(len(t) for t in flight.topics.values())
        fails = ', '.join(f'{k} at {v - flight.start_s:.2f} s' for k, v in flight.failures.items())
        log(f'{target}: {len(flight.topics)} topics, {n} messages; {fails or "no failure"}')
    return targets
