"""ament_python package quad_bringup: orchestration, recorder, replay, scenarios and Rerun assets."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'quad_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
        ('share/' + package_name + '/scenarios/tracking', glob('scenarios/tracking/*.yaml')),
        ('share/' + package_name + '/rerun', glob('rerun/*.rbl')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='quadstack developers',
    maintainer_email='dev@quadstack.invalid',
    description='Bringup of the quadstack graph: the mission orchestrator, the MCAP recorder, Rerun '
                'replay and figures, mission scenarios and Rerun layouts.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'mission = quad_bringup.mission_cli:main',
            'recorder = quad_bringup.recorder.node:main',
            'replay = quad_bringup.replay_cli:main',
        ],
    },
)
