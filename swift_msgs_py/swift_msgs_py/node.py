"""What every node's ``main()`` does (the ros2/demos pattern, written once).

``rclpy.init``, build the node, spin, and on Ctrl-C, SIGTERM or an external shutdown destroy
the node and shut down cleanly. A node that cannot start (a bad parameter, a model file
that fails its checks) logs one readable line and exits with status 2.
"""

from __future__ import annotations

from collections.abc import Callable
import sys
import time

from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

#: How long a spin error may precede the shutdown it races before it counts as a failure (s).
SHUTDOWN_GRACE_S = 1.0


def spin_node(make_node: Callable[[], Node], args: list[str] | None = None) -> int:
    """Run the node ``make_node()`` builds until shutdown; the process's exit status."""
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        # the events executor (C++) costs a fraction of the Python one per callback: at 1 kHz
        # sensor rates that is the difference between a core and a tenth of one
        # (its spin() fired no timers in rclpy 9.1.2 here; spin_once in a loop does)
        executor = EventsExecutor()
        executor.add_node(node)
        while rclpy.ok():
            try:
                executor.spin_once(timeout_sec=0.1)
            except RuntimeError:
                # the events executor can raise from a callback racing a shutdown signal
                # ("Unable to convert call argument"): a clean stop, not a failure. The
                # context may not say so yet when the error comes (seen in CI on SIGTERM):
                # give the shutdown a moment before calling the error real
                deadline = time.monotonic() + SHUTDOWN_GRACE_S
                while rclpy.ok() and time.monotonic() < deadline:
                    time.sleep(0.01)
                if rclpy.ok():
                    raise
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError, InvalidParameterTypeException) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def relative(name: str) -> str:
    """A contract topic or service name (``/swift/...``) relative to the node's namespace:
    the same name in the root namespace, prefixed by the namespace otherwise."""
    return name.lstrip('/')


def declare(node: Node, name: str, default):
    """``node.declare_parameter(name, default).value``, except that a float parameter also
    accepts an integer (``real_time_factor:=10``), and a value of another type is a
    ValueError naming the parameter."""
    if not isinstance(default, float):
        return node.declare_parameter(name, default).value
    value = node.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True)).value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f'parameter {name} must be a number, got {value!r}')
    return float(value)
