"""Run the node graph and talk to it as a user would: the demo's, the tests' and the
benchmark's way in.

:class:`LaunchedGraph` starts a launch file with ``swift-launch`` in its own process group
(stopped with SIGINT, like Ctrl-C). :class:`GraphObserver` is an rclpy node that follows
``/clock`` and ``/diagnostics``, calls ``/swift/inject_fault``, and can record the graph's
topics to a rosbag2 as they arrive (serialized, so nothing is converted on the way).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from swift_msgs_py.bags import BagWriter, message_class
from swift_msgs_py.launch_xml import package_share
from swift_msgs_py.names import (
    CLOCK_TOPIC,
    DIAGNOSTICS_TOPIC,
    IMU_TOPIC,
    INJECT_FAULT_SERVICE,
    status_node,
    status_task,
)
from swift_msgs_py.node import relative
from swift_msgs_py.qos import CLOCK_QOS, DIAGNOSTICS_QOS
from swift_msgs_py.recording import QueuedWriter

from swift_fdi.nodes.bag_recorder_node import RawRecording, sensor_streams
from swift_msgs_py import conversions as cv
from swift_msgs_py import inject_fault as inj


def sil_launch_file() -> Path:
    """``swift_sim/launch/sil.launch.xml``, wherever the package is."""
    return package_share('swift_sim') / 'launch' / 'sil.launch.xml'


def fdi_launch_file() -> Path:
    """``swift_fdi/launch/fdi.launch.xml``."""
    return package_share('swift_fdi') / 'launch' / 'fdi.launch.xml'


class LaunchedGraph:
    """A launch file running under ``swift-launch`` (a context manager)."""

    def __init__(
        self,
        launch_file: str | Path,
        args: dict[str, object] | None = None,
        log_path: str | Path | None = None,
        env: dict[str, str] | None = None,
    ) -> None:
        self.cmd = [sys.executable, '-P', '-m', 'swift_msgs_py.launch_xml', str(launch_file)]
        self.cmd += [f'{k}:={v}' for k, v in (args or {}).items()]
        self.log_path = Path(log_path) if log_path else None
        self.env = {**os.environ, **(env or {})}
        self.proc: subprocess.Popen | None = None
        self._log = None

    def start(self) -> LaunchedGraph:
        """Start the launcher."""
        if self.log_path:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            self._log = open(self.log_path, 'wb')  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(
            self.cmd,
            stdout=self._log or subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
            env=self.env,
            start_new_session=True,
        )
        return self

    def alive(self) -> bool:
        """True while the launcher runs."""
        return self.proc is not None and self.proc.poll() is None

    def stop(self, timeout_s: float = 20.0) -> int | None:
        """SIGINT (Ctrl-C) to the launcher, which stops its nodes; its exit status."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        if self._log:
            self._log.close()
            self._log = None
        return self.proc.returncode

    def log(self) -> str:
        """What the launcher and its nodes printed so far."""
        return self.log_path.read_text(errors='replace') if self.log_path else ''

    def dead(self) -> list[str]:
        """The nodes the launcher reported dead so far (``<label> died`` lines): a test that
        waits for a flight can stop waiting when a node it needs has died."""
        return re.findall(r'\[swift-launch\] (\S+) died', self.log())

    def pids(self) -> dict[str, int]:
        """The process id of every node started so far, by its launch label (the
        launcher's ``started <label> [pid <n>]`` lines)."""
        return {m[1]: int(m[2]) for m in re.finditer(r'started (\S+) \[pid (\d+)\]', self.log())}

    def __enter__(self) -> LaunchedGraph:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


#: An inject_fault request unanswered for this long (wall s) is sent again.
RESEND_AFTER_S = 2.0


@dataclass
class StatusRecord:
    """One DiagnosticStatus as received: sim time of its array, level, message, values."""

    t_s: float
    level: int
    message: str
    values: dict[str, str]


def _namespace_of(name: str) -> str:
    """The namespace of the node a status name carries (``/`` for a name without one)."""
    return status_node(name).rpartition('/')[0] or '/'


class GraphObserver(Node):
    """Follows sim time and the diagnostics of the graph in ``namespace``; calls its
    inject_fault; optionally records a bag.

    ``statuses`` holds, by task (``elevator actuator``), the statuses of the nodes in
    ``namespace`` only: /diagnostics is shared by every aircraft on the domain."""

    def __init__(
        self,
        record: BagWriter | None = None,
        name: str = 'swift_observer',
        follow_clock: bool = False,
        context: rclpy.context.Context | None = None,
        namespace: str = '/',
    ) -> None:
        super().__init__(name, namespace=namespace, context=context)
        self.sim_time_s = 0.0  # the latest sim time seen (/clock, or diagnostics stamps)
        self.statuses: dict[str, list[StatusRecord]] = {}
        #: the recording (a queue and a writer thread, as the bag_recorder node records)
        self.recording = (
            None if record is None else QueuedWriter(record, sensor_streams(record.topics))
        )
        if follow_clock:  # /clock comes with every sample: only when it must be exact
            # a namespaced SIL remaps /clock into its namespace (sil.launch.xml)
            self.create_subscription(Clock, relative(CLOCK_TOPIC), self.clock_callback, CLOCK_QOS)
        self.create_subscription(
            DiagnosticArray, DIAGNOSTICS_TOPIC, self.diagnostics_callback, DIAGNOSTICS_QOS
        )
        self.inject_client = self.create_client(SetParameters, relative(INJECT_FAULT_SERVICE))
        self._record_subs = []
        self._imu_pending = False
        if record is not None:
            # /swift/imu last, once every other recorded topic hears its publisher: the
            # simulator (wait_for_imu_subscribers) then starts when nothing would be missed
            for topic in record.topics:
                if topic == IMU_TOPIC:
                    self._imu_pending = True
                else:
                    self._record_subs.append(self._record(topic))
            if self._imu_pending:
                self._join_timer = self.create_timer(0.05, self._join_imu_callback)
        self._executor = EventsExecutor(context=self.context)  # keeps up with 1 kHz streams
        self._executor.add_node(self)

    def _record(self, topic: str):
        return RawRecording(self, topic, self._recorder_for(topic))

    def _join_imu_callback(self) -> None:
        if self._imu_pending and all(s.get_publisher_count() > 0 for s in self._record_subs):
            self._imu_pending = False
            self._record_subs.append(self._record(IMU_TOPIC))
            self._join_timer.cancel()

    def _recorder_for(self, topic: str) -> Callable[[bytes], None]:
        put = self.recording.put

        def callback(data: bytes) -> None:
            put(topic, int(self.sim_time_s * 1e9), data)

        return callback

    def drain_recording(self, t_s: float, timeout_s: float = 60.0) -> list[str]:
        """Spin until every recorded sensor stream's messages stamped up to ``t_s`` are
        written (a recorder the machine held back receives them late, from the publishers'
        reliable history; its gap counters hold the last stamp written); the streams still
        short of ``t_s`` after ``timeout_s`` wall seconds."""
        gaps = self.recording.gaps if self.recording else {}
        t_ns = int(t_s * 1e9)

        def short() -> list[str]:
            return [t for t, c in gaps.items() if (c.last_ns or 0) < t_ns]

        self.spin_until(lambda: not short(), timeout_s)
        return short()

    def destroy_node(self) -> None:
        """Write what the recording queued (the bag stays open for its owner), then the
        node."""
        if self.recording is not None:
            self.recording.stop()
        super().destroy_node()

    def clock_callback(self, msg: Clock) -> None:
        """Sim time from the simulator."""
        self.sim_time_s = max(self.sim_time_s, cv.from_stamp(msg.clock))

    def diagnostics_callback(self, msg: DiagnosticArray) -> None:
        """Every status of this graph's nodes, by task."""
        mine = [s for s in msg.status if _namespace_of(s.name) == self.get_namespace()]
        if not mine:
            return
        t = cv.from_stamp(msg.header.stamp)
        self.sim_time_s = max(self.sim_time_s, t)
        for s in mine:
            rec = StatusRecord(t, cv.status_level(s), s.message, cv.status_values(s))
            self.statuses.setdefault(status_task(s.name), []).append(rec)

    def spin_for(self, wall_s: float) -> None:
        """Process callbacks for ``wall_s`` seconds."""
        self.spin_until(lambda: False, wall_s)

    def latest(self, name: str) -> StatusRecord | None:
        """The last status of ``name`` received, if any."""
        got = self.statuses.get(name)
        return got[-1] if got else None

    def spin_until(self, condition: Callable[[], bool], timeout_s: float) -> bool:
        """Spin until ``condition()`` holds or ``timeout_s`` wall seconds pass."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if condition():
                return True
            self._executor.spin_once(timeout_sec=0.02)
        return condition()

    def fly_until(
        self, t_s: float, stall_s: float = 30.0, alive: Callable[[], bool] = lambda: True
    ) -> bool:
        """Spin until the sim clock reaches ``t_s``, however slowly a loaded machine flies;
        False when the clock stands still for ``stall_s`` wall seconds or ``alive()`` no
        longer holds (the graph died)."""
        seen, seen_at = self.sim_time_s, time.monotonic()
        while self.sim_time_s < t_s:
            if not alive():
                return False
            self.spin_until(lambda: self.sim_time_s >= t_s, 0.5)
            now = time.monotonic()
            if self.sim_time_s > seen:
                seen, seen_at = self.sim_time_s, now
            elif now - seen_at > stall_s:
                return False
        return True

    def inject(
        self,
        surface: str | None,
        loss_of_effectiveness: float | None = None,
        start_time_s: float | None = None,
        kind: str | None = None,
        value: float | None = None,
        timeout_s: float = 10.0,
        parameters: list | None = None,
    ) -> list[tuple[bool, str]]:
        """Call ``/swift/inject_fault``; (successful, reason) per request parameter.
        ``parameters`` sends those rcl_interfaces Parameters as they are (for bad requests).
        TimeoutError when the service does not answer."""
        if not self.inject_client.wait_for_service(timeout_sec=timeout_s):
            raise TimeoutError(f'{self.inject_client.srv_name} is not available')
        req = SetParameters.Request()
        if parameters is not None:
            req.parameters = parameters
        else:
            req.parameters = inj.to_parameters(
                surface, loss_of_effectiveness, start_time_s, kind, value
            )
        # wait_for_service says the server exists, not that it has matched this client's
        # reply reader yet: on a loaded machine the first answer can be lost to that DDS
        # discovery race, so an unanswered request is sent again (applied twice, the same
        # fault results; without a start time it starts at the later request's time)
        result = self._call(self.inject_client, req, timeout_s)
        return [(r.successful, r.reason) for r in result.results]

    def _call(self, client, request, timeout_s: float):
        """``request`` answered within ``timeout_s``, sent again every RESEND_AFTER_S (an
        unanswered request: see :meth:`inject`); TimeoutError naming the service."""
        deadline = time.monotonic() + timeout_s
        while True:
            future = client.call_async(request)
            left = deadline - time.monotonic()
            if self.spin_until(future.done, min(RESEND_AFTER_S, max(left, 0.0))):
                return future.result()
            client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                raise TimeoutError(f'{client.srv_name} did not answer in {timeout_s:g} s')

    def reset_services(self, timeout_s: float = 10.0, settle_s: float = 1.0) -> list[str]:
        """The monitors' ``~/reset`` services (std_srvs/Trigger) of the nodes in this
        namespace, once discovery has found some and found no new one for ``settle_s``
        (empty after ``timeout_s``)."""
        ns = self.get_namespace().rstrip('/')
        found: list[str] = []
        stable_since = time.monotonic()
        deadline = stable_since + timeout_s

        def settled() -> bool:
            nonlocal found, stable_since
            names = sorted(
                n
                for n, types in self.get_service_names_and_types()
                if 'std_srvs/srv/Trigger' in types
                and n.endswith('/reset')
                and n.rsplit('/', 2)[0] == ns
            )
            if names != found:
                found, stable_since = names, time.monotonic()
            return bool(found) and time.monotonic() - stable_since >= settle_s

        self.spin_until(settled, max(deadline - time.monotonic(), 0.0))
        return found

    def reset_monitors(self, timeout_s: float = 10.0) -> list[tuple[str, bool, str]]:
        """Call every monitor's ``~/reset`` in this namespace: (node, success, message) per
        node; an empty list when none was found within ``timeout_s``. (A reset sent twice
        releases nothing more: resending an unanswered one is safe.)"""
        from std_srvs.srv import Trigger

        out = []
        for name in self.reset_services(timeout_s):
            client = self.create_client(Trigger, name)
            try:
                if not client.wait_for_service(timeout_sec=timeout_s):
                    out.append((name.rsplit('/', 1)[0], False, 'the service went away'))
                    continue
                r = self._call(client, Trigger.Request(), timeout_s)
                out.append((name.rsplit('/', 1)[0], r.success, r.message))
            finally:
                self.destroy_client(client)
        return out


def decode(msgtype: str, data: bytes):
    """A serialized message as its rclpy class (for tests and tools)."""
    return deserialize_message(data, message_class(msgtype))
