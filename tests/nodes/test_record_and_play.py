"""The recorder and the player as users run them: separate processes over DDS.

``swift-fdi record`` killed mid-flight leaves every closed piece readable; ``swift-fdi play``
feeds a recorded flight to the live monitor nodes, which reach the offline replay's decisions."""

from __future__ import annotations

import itertools
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.node import Node
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from swift_fdi.core.monitor import PERSISTENCE
from swift_fdi.live.graph import GraphObserver, LaunchedGraph, fdi_launch_file
from swift_fdi.offline.bag_reader import read_imu
from swift_fdi.offline.replay import replay_bag
from swift_msgs_py.bags import TYPESTORE
from swift_msgs_py.levels import STALE
from swift_msgs_py.names import (
    CLOCK_TOPIC,
    DETECTOR_DIAG,
    DIAG_ISOLATION,
    IMU_FILTERED_TOPIC,
    IMU_TOPIC,
)
from swift_msgs_py.qos import CLOCK_QOS, SENSOR_QOS

from swift_msgs_py import conversions as cv

BIN = Path(sys.executable).parent


BAGS = Path(__file__).resolve().parents[2] / 'bags'


_DOMAINS = itertools.count(110 + os.getpid() % 40 * 2)


class Context:
    """An rclpy context in a domain of its own, and that domain's environment."""

    def __init__(self) -> None:
        self.domain = next(_DOMAINS)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        self.env = {**os.environ, 'ROS_DOMAIN_ID': str(self.domain)}

    def close(self) -> None:
        rclpy.try_shutdown(context=self.context)


@pytest.mark.parametrize('sig', [signal.SIGKILL, signal.SIGTERM])
def test_recorder_killed_mid_flight_leaves_its_closed_pieces(tmp_path, sig):
    ctx = Context()
    bag = tmp_path / 'flight'
    rec = subprocess.Popen(
        [
            str(BIN / 'swift-fdi'),
            'record',
            str(bag),
            '--topics',
            IMU_TOPIC,
            CLOCK_TOPIC,
            '--split-duration',
            '1',
            '--use-sim-time',
        ],
        env=ctx.env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    node = Node('test_imu_source', context=ctx.context)
    imu_pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
    clock_pub = node.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
    try:
        deadline = time.monotonic() + 30
        while imu_pub.get_subscription_count() < 1 or clock_pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline and rec.poll() is None, 'recorder did not subscribe'
            time.sleep(0.05)
        # the publisher sees the recorder before the recorder's readers have matched this
        # writer (best effort: what comes before is lost); discovery took up to 2.4 s here,
        # and once in CI the first 0.6 s of samples after a 0.5 s wait were lost
        time.sleep(2.5)
        sent = []
        for i in range(600):  # 12 s of sim time in about 3 s
            t = i * 0.02
            clock_pub.publish(cv.clock(t))
            imu_pub.publish(cv.imu_msg(t, np.array([0.5, 0.0, -9.8, 0.01 * i, 0.0, 0.0])))
            sent.append(t)
            time.sleep(0.005)
        time.sleep(1.0)  # let the recorder take the last messages
        rec.send_signal(sig)
        rec.wait(timeout=20)
    finally:
        node.destroy_node()
        ctx.close()
        if rec.poll() is None:
            rec.kill()
    log = rec.stdout.read()
    with AnyReader([bag], default_typestore=TYPESTORE) as r:
        conns = [c for c in r.connections if c.topic == IMU_TOPIC]
        stamps = [
            round(cv.from_stamp(r.deserialize(raw, c.msgtype).header.stamp), 6)
            for c, _, raw in r.messages(connections=conns)
        ]
        listed, total = r.message_count, sum(1 for _ in r.messages())
    assert stamps == sorted(stamps) and set(stamps) <= {round(t, 6) for t in sent}
    pieces = sorted(bag.glob('*.mcap'))
    if sig == signal.SIGKILL:
        assert rec.returncode == -signal.SIGKILL
        # the open piece is not listed (up to a second of sim time), every closed one is
        assert len(pieces) >= 8 and (bag / '.open').exists(), (pieces, log)
        assert len(stamps) >= 0.95 * 550 and stamps[-1] >= 10.0, (len(stamps), log)
        # its journal rebuilds it: the bag then ends where the recording did
        r = subprocess.run(
            [str(BIN / 'swift-fdi'), 'recover-bag', str(bag)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert r.returncode == 0 and 'recovered' in r.stdout, r.stdout + r.stderr
        after = [round(t, 6) for t in read_imu(bag).t_s.tolist()]
        assert after[: len(stamps)] == stamps and after == sorted(set(after))
        assert after[-1] >= sent[-1] - 0.25, (after[-1], sent[-1])
        assert not (bag / '.open').exists()
    else:
        assert rec.returncode == 0, log
        assert not (bag / '.open').exists() and len(pieces) >= 11
        assert len(stamps) >= 0.95 * len(sent) and stamps[-1] >= 11.9, (len(stamps), log)
        # what it could not have received it says, in the bag and in its last line
        meta = (bag / 'metadata.yaml').read_text()
        assert 'swift.gaps' in meta and 'gaps:' in log, log
    assert listed == total  # metadata.yaml counts what the listed pieces hold


def _start_recorder(ctx: Context, bag: Path, *topics: str) -> subprocess.Popen:
    """``swift-fdi record``; its output lines gather in ``rec.lines`` as it runs."""
    rec = subprocess.Popen(
        [str(BIN / 'swift-fdi'), 'record', str(bag), '--topics', *topics],
        env=ctx.env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    rec.lines = []
    rec.reader = threading.Thread(target=lambda: rec.lines.extend(rec.stdout), daemon=True)
    rec.reader.start()
    return rec


def _wait_for_subscriber(pub, rec: subprocess.Popen, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while pub.get_subscription_count() < 1:
        assert time.monotonic() < deadline and rec.poll() is None, 'recorder did not subscribe'
        time.sleep(0.02)


def _publish_imu(pub, first: int, n: int, dt_s: float = 0.001) -> list[float]:
    sent = []
    for i in range(first, first + n):
        t = i * dt_s
        pub.publish(cv.imu_msg(t, np.array([0.5, 0.0, -9.8, 1e-4 * i, 0.0, 0.0])))
        sent.append(round(t, 6))
        time.sleep(dt_s)
    return sent


def _prime(pub, rec: subprocess.Popen, timeout_s: float = 30.0) -> list[float]:
    """Samples at 1 kHz until the recorder says it wrote the first: the publisher sees the
    recorder's reader before that reader has matched this writer (discovery took up to 2.4 s
    here), and a volatile reader is not sent again what came before."""
    deadline, sent = time.monotonic() + timeout_s, []
    while not any('first message written' in line for line in rec.lines):
        assert time.monotonic() < deadline and rec.poll() is None, ''.join(rec.lines)
        sent += _publish_imu(pub, len(sent), 1)
    return sent


def _stop_recorder(rec: subprocess.Popen) -> str:
    rec.send_signal(signal.SIGINT)
    rec.wait(timeout=30)
    rec.reader.join(timeout=10)
    return ''.join(rec.lines)


def test_a_recorder_the_machine_holds_back_loses_nothing(tmp_path):
    """``swift-fdi record`` stopped (SIGSTOP: what an overloaded machine does to a process)
    for about 2 s while a graph publisher sends a 1 kHz IMU stream: the writer's reliable
    history sends it what it missed once it runs again, so the bag holds every sample sent
    from its first one on and counts no gap. With the sensor streams best effort, it
    lost most of the stop."""
    ctx = Context()
    bag = tmp_path / 'held_back'
    rec = _start_recorder(ctx, bag, IMU_TOPIC)
    node = Node('test_imu_source', context=ctx.context)
    pub = node.create_publisher(Imu, IMU_TOPIC, SENSOR_QOS)
    try:
        _wait_for_subscriber(pub, rec)
        primed = _prime(pub, rec)
        k = len(primed)
        sent = _publish_imu(pub, k, 500)
        rec.send_signal(signal.SIGSTOP)
        sent += _publish_imu(pub, k + 500, 2000)
        rec.send_signal(signal.SIGCONT)
        sent += _publish_imu(pub, k + 2500, 500)
        time.sleep(2.0)  # the retransmissions, then the last samples
        log = _stop_recorder(rec)
    finally:
        node.destroy_node()
        ctx.close()
        if rec.poll() is None:
            rec.send_signal(signal.SIGCONT)
            rec.kill()
    got = [round(t, 6) for t in read_imu(bag).t_s.tolist()]
    assert rec.returncode == 0, log
    assert got and got[0] in primed, (got[:3], log)
    assert got == (primed + sent)[primed.index(got[0]) :], (len(got), len(sent), log)
    assert 'gaps: none' in log, log


@pytest.mark.parametrize('publisher_first', [True, False])
def test_a_best_effort_sensor_publisher_is_recorded_best_effort(tmp_path, publisher_first):
    """A sensor driver publishing /swift/imu with ROS's sensor-data profile (best effort),
    found before the recorder starts or after: the recorder, which asks the graph's sensor
    streams for reliable delivery, reads it best effort instead, says so, and records it."""
    from rclpy.qos import qos_profile_sensor_data

    ctx = Context()
    bag = tmp_path / 'driver'
    node = Node('test_imu_driver', context=ctx.context)
    pub = (
        node.create_publisher(Imu, IMU_TOPIC, qos_profile_sensor_data) if publisher_first else None
    )
    if publisher_first:
        time.sleep(1.0)  # the recorder's participant then finds the publisher as it starts
    rec = _start_recorder(ctx, bag, IMU_TOPIC)
    try:
        if pub is None:
            time.sleep(2.0)  # the recorder is up, reliable, when the driver appears
            pub = node.create_publisher(Imu, IMU_TOPIC, qos_profile_sensor_data)
        _wait_for_subscriber(pub, rec)
        # best effort: what the reader is sent before it has matched is lost, and a fixed
        # wait of 1 s lost the first 27 samples once (CI, 2026-12-21): prime until it writes
        primed = _prime(pub, rec)
        sent = _publish_imu(pub, len(primed), 300, dt_s=0.005)
        time.sleep(1.0)
        log = _stop_recorder(rec)
    finally:
        node.destroy_node()
        ctx.close()
        if rec.poll() is None:
            rec.kill()
    got = [round(t, 6) for t in read_imu(bag).t_s.tolist()]
    assert rec.returncode == 0, log
    assert 'recording it best effort' in log, log
    kept = set(got) & set(sent)
    assert set(got) <= set(primed + sent) and len(kept) >= 0.95 * len(sent), (len(kept), log)


def test_played_bag_drives_the_live_monitors_to_the_offline_decisions(tmp_path):
    """``swift-fdi play`` of a recorded SIL flight into fdi.launch.xml (use_sim_time), at 4x:
    the nodes change level at the sample times the offline replay does."""
    bag = BAGS / 'sil_elevator_loe50_closed_loop'
    ctx = Context()
    observer = GraphObserver(context=ctx.context, name='test_play_observer')
    # the SVM path only (the estimator would want the demands, which are not played): one
    # process fewer starting up beside the detectors, whose discovery this test times
    # the bag is a calm flight: the graph told so, as the SIL told the nodes that recorded it
    # (the detectors' alarm rule is calm air's)
    args = {'estimator': 'false', 'turbulence': 'none'}
    graph = LaunchedGraph(fdi_launch_file(), args, log_path=tmp_path / 'graph.log', env=ctx.env)
    graph.start()
    player = None
    try:
        ok = observer.spin_until(
            lambda: (
                observer.count_subscribers(IMU_TOPIC) >= 1
                and observer.count_subscribers(IMU_FILTERED_TOPIC) >= 4
                and observer.count_publishers(IMU_FILTERED_TOPIC) >= 1
            ),
            60,
        )
        assert ok, graph.log()[-3000:]
        observer.spin_for(2.0)  # the nodes find each other as the observer found them
        player = subprocess.Popen(
            [
                str(BIN / 'swift-fdi'),
                'play',
                str(bag),
                '--topics',
                IMU_TOPIC,
                '--rate',
                '4',
                '--wait-for-subscribers',
                IMU_TOPIC,
            ],
            env=ctx.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        done = observer.spin_until(lambda: player.poll() is not None, 120)
        assert done and player.returncode == 0, player.stdout.read()
        observer.spin_for(2.0)
    finally:
        if player is not None and player.poll() is None:
            player.kill()
        observer.destroy_node()
        ctx.close()
        assert graph.stop() == 0, graph.log()[-3000:]
    rp = replay_bag(bag, IMU_TOPIC, turbulence='none')
    for surface, name in DETECTOR_DIAG.items():
        live, missed, index = [], set(), {round(t, 6): i for i, t in enumerate(rp.t_s)}
        for rec in observer.statuses[name]:
            if not live or live[-1][1] != rec.level:
                live.append((round(rec.t_s, 6), rec.level))
                if rec.level != STALE:  # published on the sample that changed it
                    missed.add(index[round(rec.t_s, 6)] + 1 - int(rec.values['samples']))
        lv = rp.result.level[surface]
        changes = np.flatnonzero(np.diff(lv)) + 1
        offline = [(round(rp.t_s[i], 6), int(lv[i])) for i in changes]
        # the first samples may go before discovery completes between filter and detector
        # (0-5 here, 404 once in a fresh-clone CI run: the filter's writer matched the
        # detector 2 s after the observer saw it); after that, none is lost: the same number
        # missing at every change, and all of them before the first decision to compare
        assert len(missed) == 1, (surface, missed)
        first = changes[0] if len(changes) else len(lv)  # the aileron's level never changes
        assert min(missed) < first - 2 * PERSISTENCE, (surface, missed, first)
        # a node working off a backlog can be called STALE by its clock for a moment (the
        # player's /clock runs ahead of the queued samples); then the level it had resumes
        steady = []
        for c in live:
            if c[1] != STALE and (not steady or steady[-1][1] != c[1]):
                steady.append(c)
        assert steady[1:] == offline, surface
    iso = observer.statuses[DIAG_ISOLATION][-1]
    assert iso.values['isolated_surface'] == rp.result.isolator.surface == 'elevator'
