"""ament_python package: pure-Python ROS 2 messages, CDR, topic contract and rosbag2 I/O."""

from setuptools import setup

package_name = 'pneu_msgs_py'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    extras_require={'bag': ['rosbags>=0.11', 'numpy']},
    zip_safe=True,
    maintainer='pneu teleoperation team',
    maintainer_email='pneu-teleop@example.invalid',
    description=(
        'Pure-Python mirrors of ROS 2 Jazzy messages, ROS-identical CDR, the topic '
        'contract and rosbag2 (MCAP) recording for the pneumatic teleoperator.'
    ),
    license='Apache-2.0',
    tests_require=['pytest'],
    python_requires='>=3.11',
    entry_points={'console_scripts': ['pneu_recorder = pneu_msgs_py.recorder:main']},
)
