"""Linearisation and LQR control of the SWIFT UAV (scipy's Riccati solver)."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'swift_control'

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
    install_requires=['numpy', 'scipy', 'swift_msgs_py', 'swift_sim'],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='SWIFT health monitor maintainers',
    maintainer_email='maintainers@swift-health-monitor.org',
    description="Linearisation and LQR control of the SWIFT UAV (scipy's Riccati solver).",
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'lqr_controller = swift_control.lqr_controller_node:main',
            'sil_container = swift_control.sil_container_node:main',
        ],
    },
)
