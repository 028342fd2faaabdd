"""ament_python package quad_campaign: experiment campaigns (plan / track trials) on Ray."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'quad_campaign'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
        ('share/' + package_name + '/campaigns', glob('campaigns/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='quadstack developers',
    maintainer_email='dev@quadstack.invalid',
    description='Declarative experiment campaigns over the quadstack cores, run locally or on a Ray cluster.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'campaign = quad_campaign.cli:main',
        ],
    },
)
