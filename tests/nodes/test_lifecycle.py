"""The monitor nodes are managed nodes: a detector started without autostart is driven
through configure, activate, deactivate, cleanup and shutdown by the standard lifecycle
services, publishing its status only while active; a configuration that fails leaves it
unconfigured with the reason, and the node keeps running."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from swift_msgs_py.names import DIAG_ELEVATOR
from swift_msgs_py.qos import DIAGNOSTICS_QOS

BIN = Path(sys.executable).parent


def _call(ex, client, request):
    future = client.call_async(request)
    ex.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.done(), f'no answer from {client.srv_name}'
    return future.result()


def test_a_detector_is_driven_through_its_lifecycle():
    domain = 60 + os.getpid() % 20
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    cmd = [str(BIN / 'svm_detector'), '--ros-args', '-r', '__node:=det']
    cmd += ['-p', 'autostart:=false', '-p', 'status_period_s:=0.2', '-p', 'model_dir:=/nowhere']
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('lifecycle_test', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    heard = []
    node.create_subscription(
        DiagnosticArray,
        '/diagnostics',
        lambda m: heard.extend(s for s in m.status if s.name == DIAG_ELEVATOR),
        DIAGNOSTICS_QOS,
    )

    def listen(seconds: float) -> int:
        heard.clear()
        for _ in range(int(seconds / 0.1)):
            ex.spin_once(timeout_sec=0.1)
        return len(heard)

    change = node.create_client(ChangeState, '/det/change_state')
    get = node.create_client(GetState, '/det/get_state')
    setp = node.create_client(SetParameters, '/det/set_parameters')

    def state() -> int:
        return _call(ex, get, GetState.Request()).current_state.id

    def transition(tid: int) -> bool:
        return _call(ex, change, ChangeState.Request(transition=Transition(id=tid))).success

    try:
        assert change.wait_for_service(timeout_sec=30.0), 'the detector did not come up'
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        assert listen(1.0) == 0  # nothing published before it is configured and active
        # a model folder that does not exist: configure fails, the node stays unconfigured
        assert not transition(Transition.TRANSITION_CONFIGURE)
        assert state() == State.PRIMARY_STATE_UNCONFIGURED and proc.poll() is None
        p = Parameter('model_dir', value='').to_parameter_msg()
        assert _call(ex, setp, SetParameters.Request(parameters=[p])).results[0].successful
        assert transition(Transition.TRANSITION_CONFIGURE)
        assert state() == State.PRIMARY_STATE_INACTIVE
        assert listen(1.0) == 0
        assert transition(Transition.TRANSITION_ACTIVATE)
        assert state() == State.PRIMARY_STATE_ACTIVE
        assert listen(1.5) >= 3  # at once, then every 0.2 s
        assert transition(Transition.TRANSITION_DEACTIVATE)
        assert listen(1.0) == 0
        assert transition(Transition.TRANSITION_CLEANUP)
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        assert transition(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert state() == State.PRIMARY_STATE_FINALIZED
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        proc.terminate()
        out, _ = proc.communicate(timeout=10)
    assert 'configuration failed' in out and 'manifest' in out, out
