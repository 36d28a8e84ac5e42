"""Nonlinear 6-DOF model of the SWIFT VTOL UAV with actuator faults, IMU and turbulence."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'swift_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.xml')),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['joblib', 'numba', 'numpy', 'scipy', 'swift_msgs_py', 'tqdm'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='SWIFT health monitor maintainers',
    maintainer_email='maintainers@swift-health-monitor.org',
    description=(
        'Nonlinear 6-DOF model of the SWIFT VTOL UAV with actuator faults, IMU and turbulence.'
    ),
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': ['simulator = swift_sim.simulator_node:main'],
    },
)
