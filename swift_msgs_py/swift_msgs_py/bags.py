"""rosbag2 files with rosbags: the typestore, the graph's topics and their types, the writer.

:class:`BagWriter` writes serialized CDR messages (as they come from a raw rclpy
subscription, or serialized with :data:`TYPESTORE`) with the message definitions and the
offered QoS profiles, so ``ros2 bag info`` and ``ros2 bag play`` read the bag.

rosbags finalises a storage file only at ``close()`` (the sqlite commit, the MCAP footer and
``metadata.yaml``), so a writer killed mid-file leaves nothing readable. :class:`BagWriter`
therefore splits, as rosbag2's ``--max-bag-duration`` / ``--max-bag-size`` do: it writes one
piece at a time in ``<bag>/.open/``, and when a piece is full it closes it, moves its file
into ``<bag>/`` and rewrites ``<bag>/metadata.yaml`` (atomically) to list every closed piece.
After a SIGKILL the bag holds every closed piece and only those; the open one is in its
journal (:mod:`swift_msgs_py.journal`, handed to the OS every 0.25 s), which
:func:`recover_bag` (``swift-fdi recover-bag``) turns into the piece it would have been.
"""

from __future__ import annotations

import importlib
from io import StringIO
import os
from pathlib import Path
import shutil
from typing import NamedTuple

from rclpy.qos import QoSProfile
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from swift_msgs_py.journal import SUFFIX, Journal, read_journal
from swift_msgs_py.names import (
    ACTUATOR_COMMAND_TOPIC,
    ACTUATOR_DEMAND_TOPIC,
    ACTUATOR_STATE_TOPIC,
    CLOCK_TOPIC,
    DIAGNOSTICS_TOPIC,
    IMU_FILTERED_TOPIC,
    IMU_TOPIC,
    ODOM_TOPIC,
    PITOT_TOPIC,
)
from swift_msgs_py.qos import CLOCK_QOS, COMMAND_QOS, DEFAULT_QOS, DIAGNOSTICS_QOS, SENSOR_QOS

#: The message definitions of ROS 2 Kilted, what the graph runs.
TYPESTORE = get_typestore(Stores.ROS2_KILTED)
#: The graph's topics: type and the QoS their publishers offer.
GRAPH_TOPICS: dict[str, tuple[str, QoSProfile]] = {
    IMU_TOPIC: ('sensor_msgs/msg/Imu', SENSOR_QOS),
    IMU_FILTERED_TOPIC: ('sensor_msgs/msg/Imu', SENSOR_QOS),
    ODOM_TOPIC: ('nav_msgs/msg/Odometry', SENSOR_QOS),
    PITOT_TOPIC: ('sensor_msgs/msg/FluidPressure', SENSOR_QOS),
    ACTUATOR_COMMAND_TOPIC: ('sensor_msgs/msg/JointState', COMMAND_QOS),
    ACTUATOR_STATE_TOPIC: ('sensor_msgs/msg/JointState', SENSOR_QOS),
    ACTUATOR_DEMAND_TOPIC: ('sensor_msgs/msg/JointState', SENSOR_QOS),
    DIAGNOSTICS_TOPIC: ('diagnostic_msgs/msg/DiagnosticArray', DIAGNOSTICS_QOS),
    CLOCK_TOPIC: ('rosgraph_msgs/msg/Clock', CLOCK_QOS),
}
STORAGE = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
#: Where the piece being written lives until it is closed.
OPEN_DIR = '.open'


def message_class(msgtype: str) -> type:
    """The rclpy class of ``pkg/msg/Name`` (what rosidl_runtime_py's get_message does; that
    package is not among the wheels)."""
    try:
        pkg, kind, name = msgtype.split('/')
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ValueError, ImportError, AttributeError):
        raise ValueError(f'unknown message type {msgtype!r}') from None


def bag_qos(profile: QoSProfile) -> Qos:
    """An rclpy QoS profile as rosbags' offered-QoS record (the enums share their numbers)."""
    never = QosTime(sec=0, nsec=0)
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=profile.depth,
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=never,
        lifespan=never,
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=never,
        avoid_ros_namespace_conventions=False,
    )


def rclpy_qos(qos: Qos) -> QoSProfile:
    """A bag's offered-QoS record as an rclpy profile (for playing it back)."""
    return QoSProfile(
        history=qos.history.value,
        depth=max(int(qos.depth), 1),
        reliability=qos.reliability.value,
        durability=qos.durability.value,
        liveliness=qos.liveliness.value,
    )


class TopicSpec(NamedTuple):
    """A topic to record: its type (``pkg/msg/Name``) and the QoS its publishers offer."""

    msgtype: str
    qos: QoSProfile = DEFAULT_QOS


def graph_topics(topics: list[str]) -> dict[str, TopicSpec]:
    """:class:`TopicSpec` of some of :data:`GRAPH_TOPICS`; ValueError naming the others."""
    unknown = [t for t in topics if t not in GRAPH_TOPICS]
    if unknown:
        raise ValueError(f'not graph topics: {unknown} (known: {list(GRAPH_TOPICS)})')
    return {t: TopicSpec(*GRAPH_TOPICS[t]) for t in topics}


def _yaml():
    from ruamel.yaml import YAML

    yaml = YAML(typ='safe')
    yaml.default_flow_style = False
    return yaml


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + '.tmp')
    with tmp.open('w', encoding='utf8') as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    tmp.replace(path)


def merge_metadata(pieces: list[dict]) -> dict:
    """One bag's ``rosbag2_bagfile_information`` from its pieces' (each a one-file bag with the
    same topics): files, counts, start and duration over all of them."""
    first = pieces[0]
    start = min(p['starting_time']['nanoseconds_since_epoch'] for p in pieces)
    end = max(
        p['starting_time']['nanoseconds_since_epoch'] + p['duration']['nanoseconds']
        for p in pieces
    )
    counts: dict[str, int] = {}
    for p in pieces:
        for t in p['topics_with_message_count']:
            name = t['topic_metadata']['name']
            counts[name] = counts.get(name, 0) + t['message_count']
    topics = [
        {
            'topic_metadata': t['topic_metadata'],
            'message_count': counts[t['topic_metadata']['name']],
        }
        for t in first['topics_with_message_count']
    ]
    return {
        **first,
        'relative_file_paths': [f for p in pieces for f in p['relative_file_paths']],
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(p['message_count'] for p in pieces),
        'topics_with_message_count': topics,
        'files': [f for p in pieces for f in p['files']],
    }


def _qos_fields(profile: QoSProfile) -> dict:
    """A QoS profile as the journal's JSON (the fields a bag's offered QoS records)."""
    return {
        'history': int(profile.history),
        'depth': int(profile.depth),
        'reliability': int(profile.reliability),
        'durability': int(profile.durability),
        'liveliness': int(profile.liveliness),
    }


class _Piece:
    """One storage file being written in ``<bag>/.open/<name>``, with its journal unless
    ``journal`` is False (a piece rebuilt from one)."""

    def __init__(
        self,
        bag: Path,
        name: str,
        storage: str,
        compress: bool,
        specs: dict[str, TopicSpec],
        journal: bool = True,
    ) -> None:
        self.dir = bag / OPEN_DIR / name
        writer = Writer(self.dir, version=9, storage_plugin=STORAGE[storage])
        if compress:
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        writer.open()
        self.connections = {
            topic: writer.add_connection(
                topic, spec.msgtype, typestore=TYPESTORE, offered_qos_profiles=[bag_qos(spec.qos)]
            )
            for topic, spec in specs.items()
        }
        self.index = {topic: i for i, topic in enumerate(specs)}
        self.writer = writer
        self.journal: Journal | None = None
        if journal:
            header = {
                'piece': name,
                'storage': storage,
                'compress': compress,
                'topics': [
                    {'name': t, 'msgtype': s.msgtype, 'qos': _qos_fields(s.qos)}
                    for t, s in specs.items()
                ],
            }
            self.journal = Journal(bag / OPEN_DIR / f'{name}{SUFFIX}', header)
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.bytes = 0

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        self.writer.write(self.connections[topic], t_ns, data)
        if self.journal is not None:
            self.journal.append(self.index[topic], t_ns, data)
        if self.start_ns is None:
            self.start_ns = t_ns
        self.end_ns = t_ns
        self.bytes += len(data)

    def close_into(self, bag: Path) -> tuple[Path, dict]:
        """Close the file, move it into ``bag`` (synced), drop the work folder: (the file,
        its one-piece metadata). The journal stays until the bag lists the piece."""
        self.writer.close()
        info = _yaml().load((self.dir / 'metadata.yaml').read_text())
        info = info['rosbag2_bagfile_information']
        (name,) = info['relative_file_paths']
        dst = bag / name
        (self.dir / name).replace(dst)
        with dst.open('rb') as f:
            os.fsync(f.fileno())
        shutil.rmtree(self.dir)
        return dst, info

    def discard(self) -> None:
        """Close and drop an empty piece."""
        self.writer.close()
        shutil.rmtree(self.dir)
        if self.journal is not None:
            self.journal.close(remove=True)


def _list_pieces(bag: Path, infos: list[dict], custom: dict[str, str] | None = None) -> None:
    """``<bag>/metadata.yaml`` listing the pieces of ``infos`` (atomically replaced), with
    ``custom`` in its ``custom_data`` (rosbag2's free-form key/value strings)."""
    merged = merge_metadata(infos)
    if custom:
        merged['custom_data'] = {**(merged.get('custom_data') or {}), **custom}
    text = StringIO()
    _yaml().dump({'rosbag2_bagfile_information': merged}, text)
    _atomic_write(bag / 'metadata.yaml', text.getvalue())


class BagWriter:
    """A rosbag2 (version 9) written in closed pieces; see the module docstring.

    ``topics`` are names of :data:`GRAPH_TOPICS` or a mapping topic -> :class:`TopicSpec`.
    A piece closes after ``split_duration_s`` of log time or ``split_size_bytes`` of messages
    (None: never, so one piece at :meth:`close`). MCAP pieces are zstd-compressed per chunk
    unless ``compress`` is False (rosbag2's MCAP plugin reads them as they are). The pieces
    are named ``<name>_<i>`` (``name`` defaults to the folder's). ``custom_data`` (strings)
    goes into the bag's metadata with every listing.
    """

    def __init__(
        self,
        path: str | Path,
        topics: list[str] | dict[str, TopicSpec],
        storage: str = 'mcap',
        split_duration_s: float | None = None,
        split_size_bytes: int | None = None,
        compress: bool = True,
        name: str | None = None,
    ) -> None:
        if storage not in STORAGE:
            raise ValueError(f'storage must be one of {list(STORAGE)}, got {storage!r}')
        if split_duration_s is not None and not split_duration_s > 0:
            raise ValueError(f'split duration must be > 0 s, got {split_duration_s}')
        if split_size_bytes is not None and not split_size_bytes > 0:
            raise ValueError(f'split size must be > 0 bytes, got {split_size_bytes}')
        self.specs = graph_topics(topics) if isinstance(topics, list) else dict(topics)
        for topic, spec in self.specs.items():
            if spec.msgtype not in TYPESTORE.fielddefs:
                raise ValueError(f'{topic}: message type {spec.msgtype!r} is not in ROS 2 Kilted')
        self.path = Path(path)
        if self.path.exists():
            raise ValueError(f'{self.path} exists; rosbag2 writes a new folder')
        self.storage = storage
        self.name = name or self.path.name  # the pieces are <name>_<i>.<ext>, as in rosbag2
        self.split_duration_ns = None if split_duration_s is None else int(split_duration_s * 1e9)
        self.split_size_bytes = split_size_bytes
        self.compress = compress and storage == 'mcap'
        self.topics = list(self.specs)
        self.count = 0
        self.pieces: list[Path] = []  # closed storage files
        self._metadata: list[dict] = []
        self.custom_data: dict[str, str] = {}
        self.path.mkdir(parents=True)
        (self.path / OPEN_DIR).mkdir()
        self._piece: _Piece | None = None
        self._open_piece()

    def _open_piece(self) -> None:
        name = f'{self.name}_{len(self.pieces)}'
        self._piece = _Piece(self.path, name, self.storage, self.compress, self.specs)

    def _close_piece(self) -> None:
        piece, self._piece = self._piece, None
        dst, info = piece.close_into(self.path)
        self.pieces.append(dst)
        self._metadata.append(info)
        _list_pieces(self.path, self._metadata, self.custom_data)
        piece.journal.close(remove=True)  # the bag lists the piece now

    def flush(self) -> None:
        """Hand the open piece's journal to the OS now (a recorder's idle timer)."""
        if self._piece is not None:
            self._piece.journal.flush()

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        """One serialized message received at ``t_ns`` (the bag's log time, ns)."""
        if self._piece is None:
            raise ValueError(f'{self.path} is closed')
        piece = self._piece
        if piece.start_ns is not None and (
            (
                self.split_duration_ns is not None
                and t_ns - piece.start_ns >= self.split_duration_ns
            )
            or (self.split_size_bytes is not None and piece.bytes >= self.split_size_bytes)
        ):
            self._close_piece()
            self._open_piece()
        self._piece.write(topic, t_ns, data)
        self.count += 1

    def close(self) -> None:
        """Close the open piece (it joins the bag) and remove the work folder."""
        if self._piece is None:
            return
        if self._piece.start_ns is None and self.pieces:
            self._piece.discard()  # an empty piece after a split adds nothing
            self._piece = None
        else:
            self._close_piece()
        shutil.rmtree(self.path / OPEN_DIR, ignore_errors=True)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_metadata(bag: str | Path) -> dict:
    """A bag folder's ``rosbag2_bagfile_information`` (OSError, KeyError when it has none)."""
    info = _yaml().load((Path(bag) / 'metadata.yaml').read_text())
    return info['rosbag2_bagfile_information']


class Recovered(NamedTuple):
    """A piece :func:`recover_bag` rebuilt from its journal."""

    file: str
    messages: int
    span_s: float  # log time from its first to its last message
    cut_short: bool  # the journal's last record was cut by the kill (not recovered)


def recover_bag(path: str | Path) -> list[Recovered]:
    """Rebuild the pieces a killed writer left open from their journals, list them in
    ``metadata.yaml`` and remove the work folder; [] when there is nothing to recover (a bag
    closed cleanly). A piece the bag already lists (killed after closing it) is not added
    twice. ValueError naming the path when it is not a bag folder or a journal is unreadable;
    then nothing is changed."""
    bag = Path(path)
    if not bag.is_dir():
        raise ValueError(f'{bag}: not a bag folder')
    work = bag / OPEN_DIR
    meta = bag / 'metadata.yaml'
    if not work.is_dir():
        if not meta.exists():
            raise ValueError(f'{bag}: not a bag folder (no metadata.yaml, no {OPEN_DIR}/)')
        return []
    journals = [(j, *read_journal(j)) for j in sorted(work.glob(f'*{SUFFIX}'))]
    infos = (
        [_yaml().load(meta.read_text())['rosbag2_bagfile_information']] if meta.exists() else []
    )
    listed = {Path(f).stem for info in infos for f in info['relative_file_paths']}
    out = []
    for _, header, records, cut in journals:
        name = header['piece']
        if name in listed or not records:
            continue
        specs = {
            t['name']: TopicSpec(t['msgtype'], QoSProfile(**t['qos'])) for t in header['topics']
        }
        shutil.rmtree(work / name, ignore_errors=True)  # the storage file the kill cut short
        piece = _Piece(bag, name, header['storage'], header['compress'], specs, journal=False)
        topics = list(specs)
        for index, t_ns, data in records:
            piece.write(topics[index], t_ns, data)
        dst, info = piece.close_into(bag)
        infos.append(info)
        _list_pieces(bag, infos)
        span = (piece.end_ns - piece.start_ns) * 1e-9
        out.append(Recovered(dst.name, len(records), span, cut))
    shutil.rmtree(work)
    return out
