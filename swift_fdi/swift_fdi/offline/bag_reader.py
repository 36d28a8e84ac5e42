"""An IMU stream from any bag: rosbag2 (MCAP or sqlite3, split or not) or ROS 1 ``.bag``.

:func:`read_imu` finds the sensor_msgs/Imu topic (or takes the one named), converts every
message to the detectors' features (ax, ay, az, p, q, r in body FRD) by its frame_id, and
checks the stream: stamps must increase. Whatever is wrong with the bag (a missing path, a
truncated or corrupt file, no messages, no Imu topic, a topic of another type, an unknown
frame, stamps going back) is a :class:`BagError` with one line that names it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from swift_msgs_py.bags import TYPESTORE
from swift_msgs_py.frames import BODY_FRAME_FLU, BODY_FRAME_FRD, IMU_FRAMES, imu_flu_to_frd
from swift_msgs_py.names import IMU_TOPIC

IMU_TYPE = 'sensor_msgs/msg/Imu'
#: What ``frame`` may force for an Imu frame_id not in :data:`IMU_FRAMES` (e.g. ``imu_link``).
FRAME_CHOICES = {'flu': True, 'frd': False}


class BagError(ValueError):
    """A bag that cannot be replayed; the message names the bag and what is wrong."""


@dataclass
class ImuStream:
    """The Imu messages of one topic: stamps (s), features (n, 6) FRD, and where from."""

    bag: Path
    topic: str
    t_s: np.ndarray
    imu_frd: np.ndarray
    frame_id: str
    stamp_source: str  # 'header' or 'log time' (when the headers are not stamped)
    demand: tuple[np.ndarray, np.ndarray] | None = None  # (stamps s, (n, 4)) if read
    notes: tuple[str, ...] = ()  # what the recording says of itself (bag_notes)

    @property
    def rate_hz(self) -> float:
        """The median sample rate."""
        dt = np.diff(self.t_s)
        return float(1.0 / np.median(dt)) if len(dt) else float('nan')

    def __len__(self) -> int:
        return len(self.t_s)


def open_bag(path: str | Path) -> AnyReader:
    """An opened AnyReader for ``path`` (a rosbag2 folder or a ROS 1 ``.bag`` file)."""
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag (a rosbag2 folder or a ROS 1 .bag file)')
    if path.is_file() and path.suffix in ('.mcap', '.db3'):
        path = path.parent
    if path.is_dir() and not (path / 'metadata.yaml').exists():
        raise BagError(
            f'{path}: not a rosbag2 folder (no metadata.yaml); an unfinished recording has none'
        )
    reader = AnyReader([path], default_typestore=TYPESTORE)
    try:
        reader.open()
    except Exception as exc:  # rosbags raises several kinds for a damaged file
        raise BagError(f'{path}: not a readable bag: {_one_line(exc)}') from None
    return reader


def bag_notes(path: Path) -> tuple[str, ...]:
    """What a recording made by ``swift-fdi record`` says of itself: a piece left open by a
    killed recorder (not in the bag until ``swift-fdi recover-bag``), and the gaps the
    recorder counted in its best-effort streams (``custom_data`` ``swift.gaps``)."""
    import json

    from swift_msgs_py.bags import OPEN_DIR, read_metadata

    path = Path(path)
    if not path.is_dir():
        return ()
    notes = []
    if (path / OPEN_DIR).is_dir():
        notes.append(
            f'a killed recorder left its last piece out of the bag: swift-fdi recover-bag {path} '
            'adds it'
        )
    try:
        custom = read_metadata(path).get('custom_data') or {}
        gaps = json.loads(custom.get('swift.gaps', '{}'))
    except (OSError, ValueError, KeyError, AttributeError):
        return tuple(notes)
    for topic, (n, missing, longest_s) in sorted(gaps.items()):
        if n:
            notes.append(
                f'the recorder missed {missing} samples of {topic} in {n} gaps (longest '
                f'{longest_s:g} s): the monitors restart after each, as the live ones do'
            )
    return tuple(notes)


def _one_line(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def imu_topic(reader: AnyReader, path: Path, topic: str | None) -> str:
    """The Imu topic to read: ``topic`` if given (it must be an Imu topic), else the only one,
    else ``/swift/imu`` among several."""
    types = {c.topic: c.msgtype for c in reader.connections}
    listing = ', '.join(f'{t} ({m})' for t, m in sorted(types.items())) or 'none'
    if topic is not None:
        if topic not in types:
            raise BagError(f'{path}: no topic {topic}; topics: {listing}')
        if types[topic] != IMU_TYPE:
            raise BagError(f'{path}: {topic} is a {types[topic]}, not a {IMU_TYPE}')
        return topic
    imus = sorted(t for t, m in types.items() if m == IMU_TYPE)
    if not imus:
        raise BagError(f'{path}: no {IMU_TYPE} topic; topics: {listing}')
    if len(imus) == 1:
        return imus[0]
    if IMU_TOPIC in imus:
        return IMU_TOPIC
    raise BagError(f'{path}: several Imu topics ({", ".join(imus)}): choose one with --topic')


def read_imu(
    path: str | Path,
    topic: str | None = None,
    frame: str | None = None,
    demand_topic: str | None = None,
) -> ImuStream:
    """The Imu stream of ``topic`` in the bag at ``path``; see the module docstring.

    ``frame`` ('flu' or 'frd') says how to read messages whose frame_id is neither
    ``base_link`` nor ``base_link_frd`` (an ``imu_link``, say); without it they are refused.
    With ``demand_topic`` (a JointState of the four actuators), the same pass reads it into
    :attr:`ImuStream.demand` when the bag has it.
    """
    path = Path(path)
    if frame is not None and frame not in FRAME_CHOICES:
        raise BagError(f'frame must be one of {list(FRAME_CHOICES)}, got {frame!r}')
    reader = open_bag(path)
    try:
        topic = imu_topic(reader, path, topic)
        conns = [c for c in reader.connections if c.topic in (topic, demand_topic)]
        stamps, log_ns, rows, frame_ids = [], [], [], []
        demand = (
            _Demands(path, demand_topic) if any(c.topic == demand_topic for c in conns) else None
        )
        try:
            for conn, t_ns, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                if conn.topic != topic:
                    demand.add(msg)
                    continue
                h, a, w = msg.header, msg.linear_acceleration, msg.angular_velocity
                stamps.append(h.stamp.sec * 1_000_000_000 + h.stamp.nanosec)
                log_ns.append(t_ns)
                rows.append((a.x, a.y, a.z, w.x, w.y, w.z))
                frame_ids.append(h.frame_id)
        except BagError:
            raise
        except Exception as exc:
            raise BagError(
                f'{path}: {topic}: the bag is damaged after {len(rows)} messages: {_one_line(exc)}'
            ) from None
    finally:
        reader.close()
    if not rows:
        raise BagError(f'{path}: {topic} has no messages')
    frame_id = frame_ids[0]
    if len(set(frame_ids)) > 1:
        k = next(i for i, f in enumerate(frame_ids) if f != frame_id)
        raise BagError(
            f'{path}: {topic}: the frame_id changes at message {k} '
            f'({frame_id!r} to {frame_ids[k]!r}); one stream has one frame'
        )
    if frame_id in IMU_FRAMES:
        is_flu = IMU_FRAMES[frame_id]
    elif frame is not None:
        is_flu = FRAME_CHOICES[frame]
    else:
        raise BagError(
            f'{path}: {topic}: frame_id {frame_id!r} is neither {BODY_FRAME_FLU} (FLU) nor '
            f'{BODY_FRAME_FRD} (FRD): say which with --frame flu|frd'
        )
    stamps_ns = np.asarray(stamps, dtype=np.int64)
    source = 'header'
    if not stamps_ns.any():  # a driver that does not stamp: the recorder's clock
        stamps_ns, source = np.asarray(log_ns, dtype=np.int64), 'log time'
    back = np.flatnonzero(np.diff(stamps_ns) <= 0)
    if len(back):
        k = int(back[0]) + 1
        raise BagError(
            f'{path}: {topic}: stamps do not increase at message {k} '
            f'({stamps_ns[k] * 1e-9:.9f} s after {stamps_ns[k - 1] * 1e-9:.9f} s)'
        )
    X = np.asarray(rows, dtype=float)
    if is_flu:
        X = imu_flu_to_frd(X)
    return ImuStream(
        path,
        topic,
        stamps_ns * 1e-9,
        X,
        frame_id,
        source,
        demand.arrays() if demand else None,
        bag_notes(path),
    )


class _Demands:
    """JointState demands of the four actuators as they are read."""

    def __init__(self, path: Path, topic: str) -> None:
        from swift_msgs_py.names import ACTUATOR_NAMES

        self.path, self.topic, self.names = path, topic, ACTUATOR_NAMES
        self.t: list[float] = []
        self.rows: list[list[float]] = []

    def add(self, msg) -> None:
        names = list(msg.name)
        try:
            self.rows.append([msg.position[names.index(n)] for n in self.names])
        except (ValueError, IndexError):
            raise BagError(
                f'{self.path}: {self.topic}: message {len(self.t)} lacks one of {self.names}'
            ) from None
        self.t.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.t), np.asarray(self.rows, dtype=float).reshape(-1, len(self.names))
