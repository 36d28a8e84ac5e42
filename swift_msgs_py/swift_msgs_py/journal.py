"""A write-ahead journal of the messages of a bag's open piece.

rosbags makes a storage file readable only when it is closed (the MCAP footer, the sqlite
commit), so a recorder killed with SIGKILL loses the piece it was writing. Beside that piece
:class:`swift_msgs_py.bags.BagWriter` appends every message to a journal, handed to the
operating system at least every :data:`FLUSH_S` wall seconds: a killed process loses at most
that much (what the kernel was handed survives the process; a power cut is another matter,
and fsync at that rate would cost more than the recording). ``swift-fdi recover-bag`` turns
the journal into the piece the recorder did not close (:func:`swift_msgs_py.bags.recover_bag`).

Format: :data:`MAGIC`, one line of JSON (the piece's name, storage and topics with their
types and QoS, in connection order), then records ``<connection u16><log time ns i64><size
u32><CDR bytes>``. A record cut short by the kill is not part of the journal.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import struct
import time

#: Wall seconds between two hand-overs of the buffered records to the OS (the bound on what
#: a killed recorder loses).
FLUSH_S = 0.25
MAGIC = b'swift journal 1\n'
SUFFIX = '.journal'
_RECORD = struct.Struct('<HqI')


class Journal:
    """Appends one piece's messages to ``path`` (created; ``header`` is its JSON line)."""

    def __init__(self, path: Path, header: dict, flush_s: float = FLUSH_S) -> None:
        self.path = Path(path)
        self.flush_s = float(flush_s)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._buf = bytearray(MAGIC + json.dumps(header).encode() + b'\n')
        self._last = -1e18
        self.flush()

    def append(self, index: int, t_ns: int, data: bytes) -> None:
        """One message of connection ``index`` logged at ``t_ns``; flushed when due."""
        self._buf += _RECORD.pack(index, t_ns, len(data))
        self._buf += data
        if time.monotonic() - self._last >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        """Hand every buffered record to the OS now."""
        with memoryview(self._buf) as whole:
            view = whole
            while view:
                view = view[os.write(self._fd, view) :]
            view.release()
        self._buf.clear()
        self._last = time.monotonic()

    def close(self, remove: bool = True) -> None:
        """Stop journaling (its piece is closed and safe: ``remove`` it)."""
        if self._fd < 0:
            return
        os.close(self._fd)
        self._fd = -1
        if remove:
            self.path.unlink(missing_ok=True)


def read_journal(path: Path) -> tuple[dict, list[tuple[int, int, bytes]], bool]:
    """(header, records (connection, log time ns, data), whether the last one was cut
    short); ValueError naming the file when it is not a journal."""
    blob = Path(path).read_bytes()
    if not blob.startswith(MAGIC):
        raise ValueError(f'{path}: not a bag journal')
    end = blob.find(b'\n', len(MAGIC))
    try:
        header = json.loads(blob[len(MAGIC) : end])
    except (ValueError, UnicodeDecodeError):
        raise ValueError(f'{path}: unreadable journal header') from None
    if end < 0 or not isinstance(header, dict) or 'topics' not in header:
        raise ValueError(f'{path}: unreadable journal header')
    records, k, n_topics = [], end + 1, len(header['topics'])
    while k + _RECORD.size <= len(blob):
        index, t_ns, size = _RECORD.unpack_from(blob, k)
        start = k + _RECORD.size
        if start + size > len(blob):
            break
        if index >= n_topics:
            raise ValueError(f'{path}: record at byte {k} names connection {index}')
        records.append((index, t_ns, bytes(blob[start : start + size])))
        k = start + size
    return header, records, k < len(blob)
