"""What every node's ``main()`` does (the ros2/demos pattern, written once).

``rclpy.init``, build the node, spin, and on Ctrl-C, SIGTERM, an external shutdown or the
node's own ``done`` flag destroy the node and shut down cleanly. A node that cannot start (a
bad parameter, a model file that fails its checks) logs one readable line and exits with
status 2.

One change from ros2/demos: rclpy's own SIGINT/SIGTERM handlers shut the context down from
a signal thread while the main thread may be inside the executor. With the events executor
that race showed up as a pybind11 "Unable to convert call argument" error on SIGTERM (once
in CI) and as a detector still alive 5 s after SIGINT (once in CI, once in 93 local runs of
the graph tests). Here a signal only sets a flag; the loop sees it within one spin and tears
down on the main thread, in order (executor, node, context). A teardown that still hangs
prints every thread's stack and exits with status 1 after :data:`SHUTDOWN_TIMEOUT_S` (inside
the launcher's 5 s), so a hang is a readable failure.
"""

from __future__ import annotations

from collections.abc import Callable
import faulthandler
import signal
import sys
import threading
import time

import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from swift_msgs_py.names import HARDWARE_PARTS, hardware_id, status_name

#: How long the teardown after a stop may take before the node dumps every thread's stack
#: to stderr and exits with status 1 (s); swift-launch waits 5 s before it sends SIGTERM.
SHUTDOWN_TIMEOUT_S = 4.5
#: The longest the spin loop waits for work before it looks at the stop flag again (s).
SPIN_PERIOD_S = 0.1


class ThrottledLog:
    """A log line said at most once per ``period_s`` (steady clock), for a warning a node may
    raise on every sample (a frozen sensor, a malformed stream). rclpy's own
    ``throttle_duration_sec`` finds its caller with :mod:`inspect` on every call, said or not:
    about 0.5 ms here, so at 1 kHz a node refusing every sample spent half a core on lines it
    never printed. This checks the clock first. ``log`` is e.g. ``node.get_logger().warning``;
    :attr:`suppressed` counts the calls not said."""

    def __init__(self, log: Callable[[str], object], period_s: float = 1.0) -> None:
        self.log, self.period_s = log, period_s
        self._last_s: float | None = None
        self.suppressed = 0

    def __call__(self, message: str) -> bool:
        """Say ``message`` unless a line was said less than ``period_s`` ago; True if said."""
        now_s = time.monotonic()
        if self._last_s is not None and now_s - self._last_s < self.period_s:
            self.suppressed += 1
            return False
        self._last_s = now_s
        self.log(message)
        return True


def spin_node(make_node: Callable[[], Node], args: list[str] | None = None) -> int:
    """Run the node ``make_node()`` builds until a signal or shutdown; the exit status. A
    node with ``children`` (a composed process) spins them on the same executor and is torn
    down after them."""
    # a crash in the native layers (SIGSEGV, SIGABRT) prints every thread's Python stack
    # before the process dies, so the launcher's "died [exit code -11]" comes with a where.
    # rclpy's events executor enables this too, but only once it exists: a node that died
    # of SIGSEGV while starting (the aggregator, once in CI) said nothing
    faulthandler.enable()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    signals = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in signals}
    node = executor = None
    nodes: list[Node] = []
    try:
        node = make_node()
        nodes = [*getattr(node, 'children', ()), node]
        # the events executor (C++) costs a fraction of the Python one per callback: at 1 kHz
        # sensor rates that is the difference between a core and a tenth of one
        # (its spin() fired no timers in rclpy 9.1.2 here; spin_once in a loop does)
        executor = EventsExecutor()
        for n in nodes:
            executor.add_node(n)
        # a node whose work is over (the simulator after its flight) sets ``done``
        while not stop.is_set() and rclpy.ok() and not getattr(node, 'done', False):
            executor.spin_once(timeout_sec=SPIN_PERIOD_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # Ctrl-C before the handlers were in place; a shutdown from elsewhere
    except (ValueError, OSError, InvalidParameterTypeException) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    finally:
        faulthandler.dump_traceback_later(SHUTDOWN_TIMEOUT_S, exit=True)
        if executor is not None:
            # the node leaves the executor before it is destroyed, so no entity of it is
            # still registered with the executor's event thread while its handles go away
            # (a destroy_node that hung past 3 s once in CI, at the end of a graph test)
            for n in nodes:
                executor.remove_node(n)
            executor.shutdown()
        for n in nodes:  # empty only when make_node raised: nothing was built
            n.destroy_node()
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
        for s, handler in previous.items():
            signal.signal(s, handler)
    return 0


def status_identity(node: Node, task: str, part: str) -> tuple[str, str]:
    """The name and hardware_id of ``node``'s status about ``task`` and the vehicle part
    ``part`` (a key of :data:`~swift_msgs_py.names.HARDWARE_PARTS`): the node with its
    namespace, and the vehicle its namespace names (docs/design.md, "Diagnostics")."""
    name = status_name(node.get_fully_qualified_name(), task)
    return name, hardware_id(node.get_namespace(), HARDWARE_PARTS[part])


def relative(name: str) -> str:
    """A contract topic or service name (``/swift/...``) relative to the node's namespace:
    the same name in the root namespace, prefixed by the namespace otherwise."""
    return name.lstrip('/')
