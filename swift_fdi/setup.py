"""SVM fault detection and isolation for the SWIFT UAV actuators, and the swift-fdi CLI."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'swift_fdi'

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
    package_data={
        package_name: [
            'paper/data/*.json',
            'models/*.joblib',
            'models/*.npz',
            'models/manifest.json',
            'models/control_response.json',
            'residual_models/*.joblib',
            'residual_models/*.npz',
            'residual_models/manifest.json',
        ]
    },
    install_requires=[
        'bayesian-optimization',
        'distributed',
        'joblib',
        'matplotlib',
        'numba',
        'numpy',
        'rosbags',
        'scikit-learn',
        'scipy',
        'swift_control',
        'swift_msgs_py',
        'swift_sim',
        'threadpoolctl',
        'tqdm',
    ],
    extras_require={'test': ['pytest']},
    zip_safe=False,
    maintainer='SWIFT health monitor maintainers',
    maintainer_email='maintainers@swift-health-monitor.org',
    description=(
        'SVM fault detection and isolation for the SWIFT UAV actuators, and the swift-fdi CLI.'
    ),
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'swift-fdi = swift_fdi.cli:main',
            'imu_filter = swift_fdi.nodes.imu_filter_node:main',
            'svm_detector = swift_fdi.nodes.svm_detector_node:main',
            'fault_isolator = swift_fdi.nodes.fault_isolator_node:main',
            'bag_recorder = swift_fdi.nodes.bag_recorder_node:main',
            'control_response = swift_fdi.nodes.control_response_node:main',
            'effectiveness_estimator = swift_fdi.nodes.effectiveness_estimator_node:main',
            'diagnostic_aggregator = swift_fdi.nodes.diagnostic_aggregator_node:main',
            'monitor_container = swift_fdi.nodes.monitor_container_node:main',
        ],
    },
)
