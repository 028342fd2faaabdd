"""ament_python package quad_control: pure core modules plus thin rclpy nodes."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'quad_control'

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
    description='Interchangeable PID, LQR and LADRC quadrotor controllers.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'controller = quad_control.controller_node:main',
        ],
    },
)
