"""The cost of a per-sample warning that is not said: rclpy's ``throttle_duration_sec`` against
:class:`swift_msgs_py.node.ThrottledLog`, measured in the same run.

A node refusing every sample of a bad stream (a frozen sensor at 1 kHz) calls its warning on
every sample and says it once a second; what the other calls cost is what this measures.
Prints a line, then, as its last line, one JSON object: ``rclpy_throttle_us_per_call``,
``throttled_log_us_per_call`` and ``ratio`` (the first over the second).

Run: ``.venv/bin/python bench/log_throttle.py [--calls 2000]``.
"""

from __future__ import annotations

import argparse
import json
import time

import rclpy
from rclpy.node import Node
from swift_msgs_py.node import ThrottledLog


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--calls', type=int, default=2000)
    args = parser.parse_args()
    rclpy.init()
    node = Node('bench_log_throttle')
    logger = node.get_logger()
    try:
        # the first call of each is said; the timed ones fall within the period
        logger.warning('bench: rclpy throttle', throttle_duration_sec=60.0)
        t0 = time.perf_counter()
        for i in range(args.calls):
            logger.warning(f'bench: sample {i} dropped', throttle_duration_sec=60.0)
        rclpy_us = (time.perf_counter() - t0) / args.calls * 1e6
        warn = ThrottledLog(logger.warning, period_s=60.0)
        warn('bench: ThrottledLog')
        t0 = time.perf_counter()
        for i in range(args.calls):
            warn(f'bench: sample {i} dropped')
        ours_us = (time.perf_counter() - t0) / args.calls * 1e6
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(
        f'{args.calls} warnings not said: rclpy throttle {rclpy_us:.1f} us/call, '
        f'ThrottledLog {ours_us:.2f} us/call (x{rclpy_us / ours_us:.0f})'
    )
    print(
        json.dumps(
            {
                'rclpy_throttle_us_per_call': round(rclpy_us, 2),
                'throttled_log_us_per_call': round(ours_us, 3),
                'ratio': round(rclpy_us / ours_us, 1),
            }
        )
    )


if __name__ == '__main__':
    main()
