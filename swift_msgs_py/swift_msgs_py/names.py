"""Names of the graph's topics, services, diagnostics and actuator joints (docs/design.md)."""

IMU_TOPIC = '/swift/imu'
IMU_FILTERED_TOPIC = '/swift/imu/filtered'
ODOM_TOPIC = '/swift/odom'
ACTUATOR_COMMAND_TOPIC = '/swift/actuators/command'
ACTUATOR_STATE_TOPIC = '/swift/actuators/state'
#: What the surfaces are asked for (the controller's command plus the pilot's inputs), before
#: any fault: what a flight computer sends its servos (ALFA's rc/out).
ACTUATOR_DEMAND_TOPIC = '/swift/actuators/demand'
DIAGNOSTICS_TOPIC = '/diagnostics'
#: The detectors' statuses for the isolator (relative to the graph's namespace): the isolator
#: reads them here, not on the shared /diagnostics bus, so a status from another graph or any
#: other node with a detector's name is not a detection (docs/design.md "Threat model").
DETECTOR_STATUS_TOPIC = '/swift/fdi/detector_status'
#: The aggregated tree (diagnostic_aggregator's topic), what rqt_robot_monitor reads.
DIAGNOSTICS_AGG_TOPIC = '/diagnostics_agg'
CLOCK_TOPIC = '/clock'
INJECT_FAULT_SERVICE = '/swift/inject_fault'
#: The effectiveness estimator's per-surface estimates and standard deviations
#: (std_msgs/Float64MultiArray, layout in docs/design.md).
EFFECTIVENESS_TOPIC = '/swift/fdi/effectiveness'

#: JointState names of the actuators, in the order of swift_sim.airframe.SURFACES.
ACTUATOR_NAMES = ('elevator', 'aileron', 'rudder', 'throttle')
#: Surfaces the inject_fault service accepts.
FAULTABLE_SURFACES = ('elevator', 'aileron', 'rudder')

DIAG_ELEVATOR = 'swift_fdi: elevator actuator'
DIAG_AILERON = 'swift_fdi: aileron actuator'
DIAG_ISOLATION = 'swift_fdi: fault isolation'
DIAG_SIMULATOR = 'swift_sim: simulator'
DIAG_IMU_FILTER = 'swift_fdi: imu filter'
DIAG_CONTROL_RESPONSE = 'swift_fdi: control response'
DIAG_EFFECTIVENESS = 'swift_fdi: control effectiveness'
#: Status name and hardware id of each detector, by monitored surface.
DETECTOR_DIAG = {'elevator': DIAG_ELEVATOR, 'aileron': DIAG_AILERON}
HARDWARE_IDS = {
    'elevator': 'swift/elevator',
    'aileron': 'swift/aileron',
    'isolator': 'swift',
    'imu': 'swift/imu',
    'simulator': 'swift',
    'response': 'swift',
    'estimator': 'swift',
}

#: Where each of the graph's statuses sits in the aggregated tree: its subsystem and item
#: (``/<vehicle>/<subsystem>/<item>``); a status not listed goes under ``other``.
DIAG_TREE = {
    DIAG_ELEVATOR: ('actuators', 'elevator'),
    DIAG_AILERON: ('actuators', 'aileron'),
    DIAG_ISOLATION: ('actuators', 'isolation'),
    DIAG_CONTROL_RESPONSE: ('actuators', 'control response'),
    DIAG_EFFECTIVENESS: ('actuators', 'effectiveness'),
    DIAG_IMU_FILTER: ('sensors', 'imu filter'),
    DIAG_SIMULATOR: ('simulation', 'simulator'),
}

#: Diagnostic value keys (docs/design.md).
KEY_P_FAULT = 'p_fault'
KEY_P_NOMINAL = 'p_nominal'
KEY_FAULT_DETECTED_AT = 'fault_detected_at'
KEY_MODEL = 'model'
KEY_SAMPLES = 'samples'
KEY_P_ELEVATOR = 'p_elevator'
KEY_P_AILERON = 'p_aileron'
KEY_ISOLATED_SURFACE = 'isolated_surface'

#: The monitors' features, in order: the IMU channels in body FRD, SI units (the paper's ax, ay,
#: az, p, q, r). The order is a contract: every feature matrix, model and manifest uses it.
IMU_CHANNELS: tuple[str, ...] = ('ax_mps2', 'ay_mps2', 'az_mps2', 'p_radps', 'q_radps', 'r_radps')
IMU_FEATURE_FRAME = 'body FRD (x forward, y right, z down)'
IMU_FEATURE_UNITS: dict[str, str] = {
    name: ('m/s^2' if name.endswith('mps2') else 'rad/s') for name in IMU_CHANNELS
}

#: Frames: the odometry's world frame (ENU) and the IMU/body frames (see frames.py).
ODOM_FRAME = 'odom'
