"""Rewrite the build-machine include paths baked into the ROS wheels' CMake exports.

The ROS 2 Jazzy wheels export CMake targets (``share/*/cmake/*Export.cmake``)
that name the include directories of the machine that built them
(``/opt/python/cp311-cp311/...``). CMake refuses targets whose include paths do
not exist, so building any interface package against the wheels fails. This
script points those paths at this interpreter's Python and numpy headers.
It is idempotent: a second run finds nothing to change.

Usage: python fix_wheel_cmake.py <prefix>   (the venv, e.g. .venv)
"""
import pathlib
import re
import sys
import sysconfig

import numpy

BUILD_PY_INCLUDE = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")
BUILD_NUMPY_INCLUDE = re.compile(
    r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/(?:_core|core)/include")


def fix(prefix: pathlib.Path) -> int:
    """Rewrite every CMake file under prefix/share; return how many changed."""
    py_include = sysconfig.get_paths()["include"]
    np_include = numpy.get_include()
    changed = 0
    for path in sorted((prefix / "share").glob("*/cmake/*.cmake")):
        text = path.read_text()
        new = BUILD_NUMPY_INCLUDE.sub(np_include, text)
        new = BUILD_PY_INCLUDE.sub(py_include, new)
        if new != text:
            path.write_text(new)
            changed += 1
    return changed


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    n = fix(pathlib.Path(sys.argv[1]))
    print(f"fix_wheel_cmake: {n} CMake export file(s) rewritten")
