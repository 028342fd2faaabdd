#!/usr/bin/env python3
"""Point the ROS 2 wheels' CMake export files at this environment's Python and numpy headers.

The Jazzy wheels on PyPI were built in a manylinux image, so the rosidl_generator_py export
files of every message package name include directories such as
``/opt/python/cp311-cp311/include/python3.11``. CMake refuses imported targets whose include
directories do not exist, which breaks any rosidl build against them (quad_msgs here).

This rewrites those paths, in the files under ``<venv>/share`` only, to the running
interpreter's include directory and the venv's numpy include directory. It is idempotent: a
file already pointing at this environment is left untouched. Usage: fix_wheel_cmake.py VENV
"""
import pathlib
import re
import sys
import sysconfig

import numpy

BUILD_MACHINE_PYTHON_INCLUDE = re.compile(r"/opt/python/cp\d+-cp\d+t?/include/python3\.\d+t?")
BUILD_MACHINE_NUMPY_INCLUDE = re.compile(
    r"/opt/python/cp\d+-cp\d+t?/lib/python3\.\d+t?/site-packages/numpy/(_core|core)/include")


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    share = pathlib.Path(argv[1]) / "share"
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    for needed in (python_include, numpy_include):
        if not pathlib.Path(needed).is_dir():
            print(f"fix_wheel_cmake: {needed} does not exist", file=sys.stderr)
            return 1
    changed = 0
    for path in share.glob("*/cmake/*.cmake"):
        text = path.read_text()
        if "/opt/python/" not in text:
            continue
        fixed = BUILD_MACHINE_NUMPY_INCLUDE.sub(numpy_include, text)
        fixed = BUILD_MACHINE_PYTHON_INCLUDE.sub(python_include, fixed)
        if fixed != text:
            path.write_text(fixed)
            changed += 1
    print(f"fix_wheel_cmake: {changed} file(s) rewritten to {python_include} and {numpy_include}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
