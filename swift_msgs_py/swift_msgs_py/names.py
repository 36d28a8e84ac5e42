"""Names of the graph's topics, services, diagnostics and actuator joints (DESIGN.md)."""

IMU_TOPIC = '/swift/imu'
IMU_FILTERED_TOPIC = '/swift/imu/filtered'
ODOM_TOPIC = '/swift/odom'
ACTUATOR_COMMAND_TOPIC = '/swift/actuators/command'
ACTUATOR_STATE_TOPIC = '/swift/actuators/state'
DIAGNOSTICS_TOPIC = '/diagnostics'
CLOCK_TOPIC = '/clock'
INJECT_FAULT_SERVICE = '/swift/inject_fault'

#: JointState names of the actuators, in the order of swift_sim.airframe.SURFACES.
ACTUATOR_NAMES = ('elevator', 'aileron', 'rudder', 'throttle')
#: Surfaces the inject_fault service accepts.
FAULTABLE_SURFACES = ('elevator', 'aileron', 'rudder')

DIAG_ELEVATOR = 'swift_fdi: elevator actuator'
DIAG_AILERON = 'swift_fdi: aileron actuator'
DIAG_ISOLATION = 'swift_fdi: fault isolation'
DIAG_SIMULATOR = 'swift_sim: simulator'
