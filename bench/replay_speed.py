"""Offline replay speed: a bag through the monitors against only reading it.

Prints a few readable lines, then, as its last line, one JSON object:

* ``read_samples_per_s``: opening the bag and reading and deserialising every message the
  replay uses (its Imu topic and, when the bag has them, the surface demands) with rosbags,
  what any tool reading them pays; Imu samples per second, median of ``--repeats``;
* ``replay_samples_per_s``: ``swift-fdi replay``'s work on the same bag, measured in the same
  run: the same reading, the conversion to features, the moving-mean filter, the elevator
  and aileron detectors, the isolator and the control-response monitor with their alarm
  logic, and the model files' loading and checks (median of ``--repeats``);
* ``replay_vs_read`` (target >= 0.5): their ratio;
* ``samples``: the Imu messages in the bag.

Run: ``.venv/bin/python bench/replay_speed.py [--bag bags/sil_elevator_loe50_closed_loop]``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import statistics
import time

ROOT = Path(__file__).resolve().parents[1]


def read_only(bag: Path, topic: str) -> int:
    """Open, read and deserialise every message of ``topic`` and of the demands; the number
    of ``topic`` messages."""
    from rosbags.highlevel import AnyReader
    from swift_msgs_py.bags import TYPESTORE
    from swift_msgs_py.names import ACTUATOR_DEMAND_TOPIC

    n = 0
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        conns = [c for c in reader.connections if c.topic in (topic, ACTUATOR_DEMAND_TOPIC)]
        for conn, _, raw in reader.messages(connections=conns):
            reader.deserialize(raw, conn.msgtype)
            n += conn.topic == topic
    return n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--bag', type=Path, default=ROOT / 'bags/sil_elevator_loe50_closed_loop')
    parser.add_argument('--topic', default='/swift/imu')
    parser.add_argument('--repeats', type=int, default=7)
    args = parser.parse_args()

    from swift_fdi.offline.replay import replay_bag

    replay_bag(args.bag, args.topic)  # warm-up: imports, page cache, BLAS threads
    read_s, replay_s = [], []
    for _ in range(args.repeats):  # interleaved, so both see the same machine
        t = time.perf_counter()
        n = read_only(args.bag, args.topic)
        read_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        rp = replay_bag(args.bag, args.topic)
        replay_s.append(time.perf_counter() - t)
    assert len(rp.t_s) == n
    read_rate = n / statistics.median(read_s)
    replay_rate = n / statistics.median(replay_s)
    print(f'bag {args.bag} ({args.topic}): {n} samples')
    print(f'read + deserialise: {read_rate:,.0f} samples/s (median of {args.repeats})')
    print(f'replay (read, filter, 2 detectors, isolator, response): {replay_rate:,.0f} samples/s')
    for line in rp.summary_lines()[1:]:
        print(line)
    print(
        json.dumps(
            {
                'samples': n,
                'read_samples_per_s': round(read_rate),
                'replay_samples_per_s': round(replay_rate),
                'replay_vs_read': round(replay_rate / read_rate, 3),
            }
        )
    )


if __name__ == '__main__':
    main()
