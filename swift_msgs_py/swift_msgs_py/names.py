"""Names of the graph's topics, services, diagnostics and actuator joints (docs/design.md)."""

IMU_TOPIC = '/swift/imu'
IMU_FILTERED_TOPIC = '/swift/imu/filtered'
ODOM_TOPIC = '/swift/odom'
#: The pitot tube's differential (dynamic) pressure, sensor_msgs/FluidPressure in Pa,
#: ``1/2 rho u_air |u_air|`` of the forward airspeed ``u_air`` along the body x axis: what a
#: controller that holds airspeed feeds back (``lqr_controller``'s ``speed_feedback``).
PITOT_TOPIC = '/swift/pitot'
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
#: The estimator's no-fault filter innovations (sensor_msgs/Imu, body FRD: the IMU sample less
#: the model's prediction, with the innovation covariance's diagonal blocks as covariances):
#: what the residual SVMs classify (docs/design.md).
INNOVATION_TOPIC = '/swift/fdi/innovation'

#: JointState names of the actuators, in the order of swift_sim.airframe.SURFACES.
ACTUATOR_NAMES = ('elevator', 'aileron', 'rudder', 'throttle')
#: Surfaces the inject_fault service accepts.
FAULTABLE_SURFACES = ('elevator', 'aileron', 'rudder')

#: The task of each of the graph's statuses: what it is about. On /diagnostics a status is
#: named as diagnostic_updater names it, ``<node>: <task>``, the node with its namespace
#: (:func:`status_name`), and consumers match on the task (:func:`status_task`).
DIAG_ELEVATOR = 'elevator actuator'
DIAG_AILERON = 'aileron actuator'
DIAG_ISOLATION = 'fault isolation'
DIAG_SIMULATOR = 'simulation'
DIAG_IMU_FILTER = 'imu filter'
DIAG_CONTROL_RESPONSE = 'control response'
DIAG_EFFECTIVENESS = 'control effectiveness'
#: The task of each detector's status, by monitored surface.
DETECTOR_DIAG = {'elevator': DIAG_ELEVATOR, 'aileron': DIAG_AILERON}
#: The node publishing each task in the shipped launch files (its name without namespace);
#: the offline graph (replay, scorecard) names its statuses after these.
DEFAULT_NODE = {
    DIAG_ELEVATOR: 'elevator_detector',
    DIAG_AILERON: 'aileron_detector',
    DIAG_ISOLATION: 'fault_isolator',
    DIAG_SIMULATOR: 'simulator',
    DIAG_IMU_FILTER: 'imu_filter',
    DIAG_CONTROL_RESPONSE: 'control_response',
    DIAG_EFFECTIVENESS: 'effectiveness_estimator',
}
#: The part of the vehicle each status is about (its hardware_id is ``<vehicle>/<part>``, or
#: ``<vehicle>`` for the whole aircraft).
HARDWARE_PARTS = {
    'elevator': 'elevator',
    'aileron': 'aileron',
    'isolator': '',
    'imu': 'imu',
    'simulator': '',
    'response': '',
    'estimator': '',
}
#: The vehicle of a graph in the root namespace.
DEFAULT_VEHICLE = 'swift'


def status_name(node: str, task: str) -> str:
    """A status's name on /diagnostics: ``<node>: <task>``, the node's fully qualified name
    without its leading slash (``uav1/elevator_detector: elevator actuator``), so two
    namespaced aircraft on one /diagnostics never share a name."""
    return f'{node.lstrip("/")}: {task}'


def status_task(name: str) -> str:
    """The task of a status name (what follows the last ``': '``; the name if none)."""
    return name.rpartition(': ')[2]


def status_node(name: str) -> str:
    """The fully qualified node of a status name (``/uav1/elevator_detector``; ``''`` if the
    name has no node)."""
    node, sep, _ = name.rpartition(': ')
    return f'/{node}' if sep else ''


def vehicle_of_namespace(namespace: str) -> str:
    """The vehicle a graph's namespace names: its last part (``/fleet/uav1`` -> ``uav1``), or
    :data:`DEFAULT_VEHICLE` in the root namespace."""
    return namespace.strip('/').rpartition('/')[2] or DEFAULT_VEHICLE


def hardware_id(namespace: str, part: str) -> str:
    """The hardware_id of a status about ``part`` (a :data:`HARDWARE_PARTS` value) of the
    vehicle of ``namespace``: ``uav1/elevator``, ``swift``."""
    vehicle = vehicle_of_namespace(namespace)
    return f'{vehicle}/{part}' if part else vehicle


#: Where each task sits in the aggregated tree: its subsystem and item
#: (``/<vehicle>/<subsystem>/<item>``); a status whose task is not listed goes under ``other``.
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
#: Every monitor node's service (std_srvs/Trigger) releasing its latched alarm.
RESET_SERVICE = '~/reset'
#: When the alarm a monitor's latch holds was confirmed (empty: nothing held).
KEY_LATCHED_SINCE = 'latched_since'
KEY_MODEL = 'model'
KEY_SAMPLES = 'samples'
KEY_P_ELEVATOR = 'p_elevator'
KEY_P_AILERON = 'p_aileron'
KEY_ISOLATED_SURFACE = 'isolated_surface'

#: The turbulence levels a flight may expect (the launch argument ``turbulence``: the
#: effectiveness estimator's model and the SVM detectors' alarm rule; the simulator's Dryden
#: levels, swift_sim.turbulence).
TURBULENCE_LEVELS: tuple[str, ...] = ('none', 'light', 'moderate')

#: The monitors' features, in order: the IMU channels in body FRD, SI units (the paper's ax, ay,
#: az, p, q, r). The order is a contract: every feature matrix, model and manifest uses it.
IMU_CHANNELS: tuple[str, ...] = ('ax_mps2', 'ay_mps2', 'az_mps2', 'p_radps', 'q_radps', 'r_radps')
IMU_FEATURE_FRAME = 'body FRD (x forward, y right, z down)'
IMU_FEATURE_UNITS: dict[str, str] = {
    name: ('m/s^2' if name.endswith('mps2') else 'rad/s') for name in IMU_CHANNELS
}
#: The residual SVMs' features: each IMU channel's innovation over its standard deviation
#: (dimensionless; swift_fdi.estimation.residuals), body FRD, in the IMU channels' order.
INNOVATION_CHANNELS: tuple[str, ...] = ('z_ax', 'z_ay', 'z_az', 'z_p', 'z_q', 'z_r')
#: Each feature set a model may take, by the name its manifest records (``feature_set``):
#: ``imu``, the paper's (the filtered IMU), and ``innovation`` (the filtered normalised
#: innovations).
FEATURE_SETS: dict[str, tuple[str, ...]] = {'imu': IMU_CHANNELS, 'innovation': INNOVATION_CHANNELS}

#: Frames: the odometry's world frame (ENU) and the IMU/body frames (see frames.py).
ODOM_FRAME = 'odom'
