"""ament_python package: Master node of the pneumatic teleoperator: master half of the 4-channel controller
with the simulated master cylinder and hand (or a hardware driver).
"""
from setuptools import setup

package_name = 'pneu_master'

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
    description=('Master node of the pneumatic teleoperator: master half of the 4-channel controller with the '
                 'simulated master cylinder and hand (or a hardware driver).'),
    license='Apache-2.0',
    tests_require=['pytest'],
    python_requires='>=3.11',
    entry_points={'console_scripts': ['pneu_master = pneu_master.node:main']},
)
