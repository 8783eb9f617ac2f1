"""The `lidarpr` command of a wheel: the console script that runs the bundled C++ program.

pip installs the script `lidarpr` on PATH (pyproject.toml's [project.scripts]); it replaces
itself with lidarpr/bin/lidarpr, the same program as a build tree's build/lidarpr, after
checking that the system has the libraries the program links (lidarpr/_system_libraries.py).
"""

import os
import sys

from ._system_libraries import check_program

PROGRAM = os.path.join(os.path.dirname(os.path.abspath(__file__)), "bin", "lidarpr")


def main():
    if not os.access(PROGRAM, os.X_OK):
        sys.exit(f"lidarpr: the bundled program {PROGRAM} is missing or not executable: "
                 "reinstall the lidarpr wheel")
    try:
        check_program(PROGRAM)
    except ImportError as error:
        sys.exit(str(error))
    os.execv(PROGRAM, [sys.argv[0], *sys.argv[1:]])


if __name__ == "__main__":
    main()
