"""ament_python package: ROS-free core of the pneumatic teleoperator (model, control, simulator)."""
import os
from glob import glob

from setuptools import setup

package_name = 'pneu_sim'
here = os.path.dirname(os.path.abspath(__file__))
params = sorted(os.path.relpath(p, here) for p in glob(os.path.join(here, '..', '..', 'params', '*.*')))

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name] + [f'{package_name}.{layer}' for layer in
                               ('base', 'model', 'control', 'drivers', 'nodes', 'analysis', 'studies', 'tools')],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/params', params),
        ('share/' + package_name + '/launch', ['launch/teleop.launch.py']),
        ('share/' + package_name + '/foxglove', ['foxglove/pneu_teleop.json']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='pneu teleoperation team',
    maintainer_email='pneu-teleop@example.invalid',
    description='Pneumatic cylinder and servovalve model, linearization, 4-channel '
                'controller, hand/environment models, delay line and in-process simulator.',
    license='Apache-2.0',
    tests_require=['pytest'],
    python_requires='>=3.11',
    entry_points={
        'console_scripts': [
            'pneu_simulate = pneu_sim.studies.simulate:main',
            'pneu_fit_valve = pneu_sim.tools.fit_valve:main',
            'pneu_valve_table = pneu_sim.tools.valve_table:main',
            'pneu_linearize = pneu_sim.analysis.linearize:main',
            'pneu_orchestrate = pneu_sim.tools.orchestrate:main',
            'pneu_host = pneu_sim.tools.host:main',
            'pneu_preflight = pneu_sim.tools.preflight:main',
            'pneu_sweep = pneu_sim.studies.sweep:main',
            'pneu_analyze = pneu_sim.tools.analyze:main',
            'pneu_replay = pneu_sim.tools.replay:main',
            'pneu_live = pneu_sim.tools.live:main',
            'pneu_stability = pneu_sim.studies.stability:main',
        ],
    },
)
