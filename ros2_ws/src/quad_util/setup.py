"""ament_python package quad_util: the ROS 2 helpers shared by the quadstack nodes (no executables)."""
from setuptools import find_packages, setup

package_name = 'quad_util'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='quadstack developers',
    maintainer_email='dev@quadstack.invalid',
    description='The ROS 2 kit shared by the quadstack nodes: parameter tables, QoS profiles, the '
                'hot-path executor, CDR readers and the node entry point.',
    license='Apache-2.0',
    tests_require=['pytest'],
)
