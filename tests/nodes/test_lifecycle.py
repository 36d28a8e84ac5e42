"""The monitor nodes are managed nodes: a detector started without autostart is driven
through configure, activate, deactivate, cleanup and shutdown by the standard lifecycle
services, publishing its status only while active; a configuration that fails leaves it
unconfigured with the reason, and the node keeps running."""

from __future__ import annotations

import os

from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from support import call, listen_statuses, node_process, spin_for
from swift_msgs_py.names import DIAG_ELEVATOR


def test_a_detector_is_driven_through_its_lifecycle():
    args = ['-r', '__node:=det', '-p', 'autostart:=false', '-p', 'status_period_s:=0.2']
    args += ['-p', 'model_dir:=/nowhere']
    with node_process('svm_detector', *args, domain=60 + os.getpid() % 20) as (proc, node, ex):
        heard = listen_statuses(node, DIAG_ELEVATOR)

        def listen(seconds: float) -> int:
            heard.clear()
            spin_for(ex, seconds)
            return len(heard)

        change = node.create_client(ChangeState, '/det/change_state')
        get = node.create_client(GetState, '/det/get_state')
        setp = node.create_client(SetParameters, '/det/set_parameters')

        def state() -> int:
            return call(ex, get, GetState.Request(), idempotent=True).current_state.id

        def transition(tid: int) -> bool:
            return call(ex, change, ChangeState.Request(transition=Transition(id=tid))).success

        assert change.wait_for_service(timeout_sec=30.0), 'the detector did not come up'
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        assert listen(1.0) == 0  # nothing published before it is configured and active
        # a model folder that does not exist: configure fails, the node stays unconfigured
        assert not transition(Transition.TRANSITION_CONFIGURE)
        assert state() == State.PRIMARY_STATE_UNCONFIGURED and proc.poll() is None
        p = Parameter('model_dir', value='').to_parameter_msg()
        assert call(ex, setp, SetParameters.Request(parameters=[p])).results[0].successful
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
    assert 'configuration failed' in proc.output and 'manifest' in proc.output, proc.output
