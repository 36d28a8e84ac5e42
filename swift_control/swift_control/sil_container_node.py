"""``sil_container``: the simulator and the LQR controller as one process (the SIL's
``controller_in_simulator:=true``, for pure simulation runs).

In the separate graph every sample of the lockstep loop crosses two processes: the simulator
publishes the state, waits, the controller answers with the command computed from it. Here the
two are nodes of one process and the state and the command go from one to the other by a call
(:mod:`swift_msgs_py.in_process`, deferred, so the loop does not nest), while every topic is
still published over DDS (the monitors, a recorder, the tests hear the same graph). The
separate controller process stays the default: it is what integration tests exercise.

Both nodes get the process's ROS arguments with their own names; the controller runs on sim
time (``use_sim_time`` true), the simulator is the clock.
"""

from __future__ import annotations

import sys

from rclpy.node import Node
from rclpy.parameter import Parameter
from swift_msgs_py.in_process import InProcessBus, component_options
from swift_msgs_py.names import ACTUATOR_COMMAND_TOPIC, ODOM_TOPIC, PITOT_TOPIC
from swift_msgs_py.node import relative, spin_node
from swift_sim.simulator_node import Simulator

from swift_control.lqr_controller_node import LqrController


class SilContainer(Node):
    """The container's own node; :attr:`children` are the simulator and the controller, and
    the process ends when the simulator's flight does (its ``done``)."""

    def __init__(self, argv: list[str] | None = None) -> None:
        super().__init__('sil_container')
        local = {
            self.resolve_topic_name(relative(t))
            for t in (ODOM_TOPIC, PITOT_TOPIC, ACTUATOR_COMMAND_TOPIC)
        }
        self.bus = InProcessBus(self, local, deferred=True)
        # the controller first: its subscription to the state is in place when the
        # simulator's first state goes out
        on_sim_time = [Parameter('use_sim_time', value=True)]
        self.controller = LqrController(
            bus=self.bus, **component_options('lqr_controller', on_sim_time, argv)
        )
        off_sim_time = [Parameter('use_sim_time', value=False)]  # it is the clock
        self.simulator = Simulator(
            bus=self.bus, **component_options('simulator', off_sim_time, argv)
        )
        self.children: list[Node] = [self.controller, self.simulator]
        self.get_logger().info('simulator and lqr_controller in one process')

    @property
    def done(self) -> bool:
        """The flight is over and the simulator does not keep running."""
        return self.simulator.done


def main(args: list[str] | None = None) -> int:
    """Entry point of ``sil_container``."""
    return spin_node(lambda: SilContainer(args), args)


if __name__ == '__main__':
    sys.exit(main())
