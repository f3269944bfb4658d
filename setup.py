"""
Build script of the ament_python package crane_absorber.

The same file serves both install paths:

* ``colcon build`` (ROS-native): setuptools installs the console scripts into
  ``<prefix>/lib/crane_absorber`` (see ``setup.cfg``), where ``ros2 run`` looks for them.
* ``pip install .`` (plain venv, ``.ci/setup``): pip puts them into ``<venv>/bin``;
  ``.ci/setup`` then mirrors them into ``<venv>/lib/crane_absorber``.
"""

from glob import glob
import os
import xml.etree.ElementTree as ElementTree

from setuptools import find_packages
from setuptools import setup

PACKAGE_NAME = 'crane_absorber'

# Every command-line tool of the package: crane_absorber/tools/<name>.py with main(argv=None).
# A name whose module does not exist yet is skipped, so tools can be added one by one.
TOOL_NAMES = [
    'sim',
    'replay',
    'analyze',
    'salvage',
    'tune',
    'sweep',
    'map',
    'descent',
    'make_sample_bag',
    'description',
    'crane',
    'teleop',
    'identify',
]

HERE = os.path.dirname(os.path.abspath(__file__))


def manifest_version():
    """Return package.xml's <version>: the package's version, kept in that one place."""
    return ElementTree.parse(os.path.join(HERE, 'package.xml')).getroot().findtext('version')


def existing_tools():
    """Return the names in TOOL_NAMES whose module file exists in this source tree."""
    return [
        name for name in TOOL_NAMES
        if os.path.exists(os.path.join(HERE, PACKAGE_NAME, 'tools', name + '.py'))
    ]


def files_matching(pattern):
    """Return the regular files matching a glob pattern, relative to this directory, sorted."""
    matches = glob(os.path.join(HERE, pattern))
    return sorted(os.path.relpath(path, HERE) for path in matches if os.path.isfile(path))


def data_files():
    """Return the data_files mapping; optional directories that are empty are left out."""
    entries = [
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE_NAME]),
        ('share/' + PACKAGE_NAME, ['package.xml']),
    ]
    optional = [
        ('share/' + PACKAGE_NAME + '/config', 'config/*.yaml'),
        ('share/' + PACKAGE_NAME + '/layouts', 'docs/layouts/*'),
        ('share/' + PACKAGE_NAME + '/launch', 'launch/*.launch.py'),
        ('share/' + PACKAGE_NAME + '/rviz', 'rviz/*.rviz'),
        ('share/' + PACKAGE_NAME + '/bags/sample', 'bags/sample/*'),
    ]
    for destination, pattern in optional:
        files = files_matching(pattern)
        if files:
            entries.append((destination, files))
    return entries


ENTRY = {'sim': 'run'}
"""Entry functions other than ``main`` (the sim's exits without the interpreter's teardown)."""

setup(
    name=PACKAGE_NAME,
    version=manifest_version(),
    packages=find_packages(where=HERE, exclude=['test', 'test.*']),
    data_files=data_files(),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='crane_absorber developers',
    maintainer_email='dev@crane-absorber.invalid',
    description='Real-time simulation, recording and design of pendulum absorbers for crane '
                'payload sway.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            '{0} = {1}.tools.{0}:{2}'.format(name, PACKAGE_NAME, ENTRY.get(name, 'main'))
            for name in existing_tools()
        ],
    },
)
