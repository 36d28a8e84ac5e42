"""What every node's main() does on a stop: SIGINT or SIGTERM while callbacks are running
ends it with status 0, and a teardown that hangs ends it with status 1 and every thread's
stack, not with a process that never exits; a crash in native code prints where it was.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

#: A node that publishes from a 1 kHz wall timer (callbacks in flight when the signal comes)
#: and says when it is up; HANG makes its destroy_node() block.
CHILD = textwrap.dedent(
    """
    import os, sys, time
    from rclpy.node import Node
    from std_msgs.msg import String
    from swift_msgs_py import node as swift_node

    class Busy(Node):
        def __init__(self):
            super().__init__('busy')
            if os.environ.get('CRASH'):
                import ctypes
                print('up', flush=True)
                ctypes.string_at(0)  # a crash in native code while starting: SIGSEGV
            self.pub = self.create_publisher(String, 'busy', 10)
            self.n = 0
            self.create_timer(0.001, self.tick)

        def tick(self):
            self.n += 1
            self.pub.publish(String(data=str(self.n)))
            if self.n == 200:
                print('up', flush=True)

        def destroy_node(self):
            if os.environ.get('HANG'):
                time.sleep(60)
            super().destroy_node()

    swift_node.SHUTDOWN_TIMEOUT_S = float(os.environ.get('SHUTDOWN_TIMEOUT_S', '3'))
    sys.exit(swift_node.spin_node(Busy))
    """
)


def _start(domain: int, **env: str) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, '-c', CHILD],
        env={**os.environ, 'ROS_DOMAIN_ID': str(domain), **env},
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    assert proc.stdout.readline().strip() == 'up', proc.communicate(timeout=20)[0]
    return proc


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_callbacks_stops_the_node_cleanly(sig):
    for k in range(3):
        proc = _start(150 + k)
        proc.send_signal(sig)
        t0 = time.monotonic()
        out = proc.communicate(timeout=20)[0]
        assert proc.returncode == 0, out
        assert time.monotonic() - t0 < 2.0, out  # one spin period and the teardown
        assert 'Traceback' not in out, out


def test_a_hung_teardown_exits_with_its_stack():
    proc = _start(153, HANG='1', SHUTDOWN_TIMEOUT_S='1.0')
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    out = proc.communicate(timeout=20)[0]
    assert proc.returncode == 1, out
    assert 1.0 <= time.monotonic() - t0 < 5.0
    assert 'destroy_node' in out and 'Timeout' in out, out  # faulthandler's dump


def test_a_native_crash_while_starting_says_where():
    """The launcher reports 'died [exit code -11]'; the node's own output says where, even
    before the executor exists (rclpy's events executor enables faulthandler only then)."""
    proc = _start(154, CRASH='1')
    # read on from the reader _start used: communicate() would skip what its readline()
    # already buffered, which is where a crash's few lines land
    killer = threading.Timer(20.0, proc.kill)
    killer.start()
    out = proc.stdout.read()
    proc.wait()
    killer.cancel()
    assert proc.returncode == -signal.SIGSEGV, out
    assert 'Segmentation fault' in out and 'in __init__' in out, out


def test_a_throttled_log_says_the_first_line_then_one_per_period():
    """A warning raised on every sample (2,000 calls in about 0.3 s, with a 0.1 s period) is
    said on the first call and then at most once per period, and the rest are counted."""
    from swift_msgs_py.node import ThrottledLog

    said: list[str] = []
    warn = ThrottledLog(said.append, period_s=0.1)
    t0 = time.monotonic()
    results = []
    for i in range(2000):
        results.append(warn(f'sample {i} dropped'))
        time.sleep(0.00015)
    elapsed = time.monotonic() - t0
    assert said[0] == 'sample 0 dropped' and results[0]
    assert 2 <= len(said) <= elapsed / 0.1 + 1, (len(said), elapsed)
    assert warn.suppressed == 2000 - len(said) == results.count(False)
    time.sleep(0.1)
    assert warn('after a quiet period') and said[-1] == 'after a quiet period'
