"""swift_sim: nonlinear 6-DOF model of the SWIFT VTOL UAV with actuator faults (pure Python core).

The core modules (airframe, aerodynamics, dynamics, actuators, turbulence, imu, excitation,
trim, scenario, flight, batch) import no rclpy; the ROS 2 node lives in its own module.
"""

__version__ = '0.1.0'
