"""ament_python package: Channel node of the pneumatic teleoperator: relays the state streams with
configurable delay, jitter and loss.
"""
from setuptools import setup

package_name = 'pneu_channel'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='pneu teleoperation team',
    maintainer_email='pneu-teleop@example.invalid',
    description=('Channel node of the pneumatic teleoperator: relays the state streams with configurable delay, jitter'
                 ' and loss.'),
    license='Apache-2.0',
    tests_require=['pytest'],
    python_requires='>=3.11',
    entry_points={'console_scripts': ['pneu_channel = pneu_channel.node:main']},
)
