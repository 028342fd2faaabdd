"""ament_python package quad_sim: pure core modules plus thin rclpy nodes."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'quad_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/maps', glob('config/maps/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='quadstack developers',
    maintainer_email='dev@quadstack.invalid',
    description='6-DOF Newton-Euler quadrotor plant with lockstep simulated time and pulse disturbances.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'plant = quad_sim.plant_node:main',
            'world = quad_sim.world_node:main',
        ],
    },
)
