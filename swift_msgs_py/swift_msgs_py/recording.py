"""Recording that keeps up: a queue on the callback path, a writer thread, gaps counted.

One home for what every recorder of the graph does (the ``bag_recorder`` node and the demo's
in-process recorder, :class:`swift_fdi.live.graph.GraphObserver`): a subscription callback
only queues the serialized message (:meth:`QueuedWriter.put`); a writer thread writes,
compresses and journals it (:class:`swift_msgs_py.bags.BagWriter`), so a slow disk or a
compressing chunk never holds up the executor and the best-effort readers' queues. What the
recorder cannot have received it counts: on a best-effort stream a header stamp that jumps by
more than :data:`GAP_FACTOR` times the stream's own spacing is a gap; the gaps per topic go
into the bag's ``custom_data`` (``swift.gaps``, JSON: topic -> [gaps, samples missing,
longest s]).

A write that fails (a full disk, the bag's folder gone) stops the writer, never the recorder's
process: :attr:`QueuedWriter.failed` says why, later messages are counted as ``dropped``, and
the pieces closed before the failure stay readable.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
import json
import struct
import threading
import time

from swift_msgs_py.bags import BagWriter

#: A stamp step this many times the stream's spacing (its median step so far) is a gap.
GAP_FACTOR = 1.5
#: Steps the spacing is learnt from before gaps are counted.
SPACING_STEPS = 25
#: Wall seconds between two journal hand-overs while the streams are quiet.
FLUSH_PERIOD_S = 0.25
_STAMP = struct.Struct('<iI')  # CDR (little endian): header.stamp sec, nanosec after 4 bytes


def header_stamp_ns(data: bytes) -> int | None:
    """The stamp of a serialized message whose first field is a std_msgs/Header or a
    builtin_interfaces/Time (every graph topic): read in place, no deserialisation."""
    if len(data) < 12 or data[1] != 1:  # little-endian CDR only
        return None
    sec, nsec = _STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nsec


class GapCounter:
    """Gaps in one stream's header stamps (see the module docstring)."""

    def __init__(self) -> None:
        self.last_ns: int | None = None
        self.steps: list[int] = []
        self.spacing_ns: float | None = None
        self.gaps = 0
        self.missing = 0
        self.longest_s = 0.0

    def take(self, stamp_ns: int) -> None:
        last, self.last_ns = self.last_ns, stamp_ns
        if last is None or stamp_ns <= last:
            return
        step = stamp_ns - last
        if self.spacing_ns is None:
            self.steps.append(step)
            if len(self.steps) >= SPACING_STEPS:
                self.spacing_ns = float(sorted(self.steps)[len(self.steps) // 2])
            return
        if step > GAP_FACTOR * self.spacing_ns:
            self.gaps += 1
            self.missing += round(step / self.spacing_ns) - 1
            self.longest_s = max(self.longest_s, step * 1e-9)

    def summary(self) -> list:
        return [self.gaps, self.missing, round(self.longest_s, 3)]


class QueuedWriter:
    """``writer`` fed from a queue by its own thread; the gaps of ``gap_topics`` counted.
    ``on_error(why)`` is called once, from the writer thread, when a write fails;
    ``on_first(topic)`` once per topic, from the writer thread, when its first message is
    written (what tells a user, or a test, that a topic really flows into the bag)."""

    def __init__(
        self,
        writer: BagWriter,
        gap_topics: Iterable[str] = (),
        on_error: Callable[[str], None] | None = None,
        on_first: Callable[[str], None] | None = None,
    ) -> None:
        self.writer = writer
        self.gaps = {t: GapCounter() for t in gap_topics}
        self.queue: deque[tuple[str, int, bytes]] = deque()
        self.failed = ''
        self.dropped = 0
        self._on_error = on_error
        self._on_first = on_first
        self._seen: set[str] = set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._write_loop, name='bag_writer', daemon=True)
        self._thread.start()

    def put(self, topic: str, t_ns: int, data: bytes) -> None:
        """Queue one serialized message (the callback path: nothing else happens here)."""
        if self.failed:
            self.dropped += 1
        else:
            self.queue.append((topic, t_ns, data))

    def _write_loop(self) -> None:
        last_flush = time.monotonic()
        while True:
            stopping = self._stop.is_set()
            try:
                wrote = self._drain()
                if time.monotonic() - last_flush >= FLUSH_PERIOD_S:
                    self.writer.flush()
                    last_flush = time.monotonic()
            except Exception as exc:  # noqa: BLE001 - any failure stops the writer, says why
                self._fail(exc)
                return
            if stopping:
                return
            if not wrote:
                self._stop.wait(0.005)

    def _fail(self, exc: Exception) -> None:
        self.failed = f'writing {self.writer.path} failed: {type(exc).__name__}: {exc}'
        self.dropped += len(self.queue)  # the message that failed is still first in it
        self.queue.clear()
        if self._on_error is not None:
            self._on_error(self.failed)

    def _drain(self) -> int:
        n = 0
        while self.queue:
            topic, t_ns, data = self.queue[0]
            counter = self.gaps.get(topic)
            if counter is not None:
                stamp = header_stamp_ns(data)
                if stamp is not None:
                    counter.take(stamp)
            self.writer.write(topic, t_ns, data)
            self.queue.popleft()
            n += 1
            if topic not in self._seen:
                self._seen.add(topic)
                if self._on_first is not None:
                    self._on_first(topic)
        if n:
            self.writer.custom_data['swift.gaps'] = json.dumps(self.gap_summary())
        return n

    def gap_summary(self) -> dict[str, list]:
        """Per counted topic: [gaps, samples missing, longest s]."""
        return {t: c.summary() for t, c in self.gaps.items()}

    def stop(self) -> None:
        """Write what is queued and stop the thread (the bag stays open)."""
        self._stop.set()
        self._thread.join()

    def close(self) -> None:
        """:meth:`stop`, then close the open piece (unless the writer failed: the pieces it
        closed before stay as they are)."""
        self.stop()
        if not self.failed:
            try:
                self.writer.close()
            except Exception as exc:  # noqa: BLE001
                self._fail(exc)

    def report(self) -> str:
        """One line: what was written, the gaps, and a failure if there was one."""
        gaps = ', '.join(
            f'{t} {c.gaps} ({c.missing} samples, longest {c.longest_s:.2f} s)'
            for t, c in self.gaps.items()
            if c.gaps
        )
        line = (
            f'{self.writer.count} messages in {len(self.writer.pieces)} pieces: '
            f'{self.writer.path}; gaps: {gaps or "none"}'
        )
        if self.failed:
            line += f'; {self.failed}, {self.dropped} messages not written'
        return line
