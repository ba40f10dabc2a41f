"""Mend the CMake exports of the ROS 2 Jazzy PyPI wheels for this interpreter.

The wheels' ``share/*/cmake/*Export.cmake`` files name include paths of the machine that
built them (``/opt/python/cp3XX-cp3XX/...``), and CMake's generate step fails for any
interface package that depends on another message package ("Imported target ...
includes non-existent path"). This rewrites those paths to this interpreter's include
directory and numpy's include directory. Run it with the venv's python, once per venv;
it is idempotent and touches only files under the given prefix.

Usage: python mend_wheel_cmake_exports.py PREFIX
"""

import re
import sys
import sysconfig
from pathlib import Path

import numpy

BUILD_MACHINE_NUMPY = re.compile(
    r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/_core/include")
BUILD_MACHINE_PYTHON = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")


def mend(prefix: Path) -> int:
    """Rewrite every export file under ``prefix/share``; return how many changed."""
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    for needed in (python_include, numpy_include):
        if not Path(needed).is_dir():
            raise SystemExit(f"mend: include directory {needed} does not exist; "
                             "install the Python development headers (python3-dev)")
    changed = 0
    for path in sorted(prefix.glob("share/*/cmake/*Export*.cmake")):
        text = path.read_text(encoding="utf-8")
        new = BUILD_MACHINE_NUMPY.sub(numpy_include, text)
        new = BUILD_MACHINE_PYTHON.sub(python_include, new)
        if new != text:
            path.write_text(new, encoding="utf-8")
            changed += 1
    return changed


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    n = mend(Path(sys.argv[1]))
    print(f"mended {n} CMake export files of the ROS wheels")
