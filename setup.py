"""The lidarpr package for pip and python3 -m build: the C++ core built by CMake.

    python3 -m venv --system-site-packages .venv && . .venv/bin/activate
    pip install --no-build-isolation .                   # or:
    python3 -m build --wheel --no-isolation              # dist/lidarpr-*.whl

build_ext configures a CMake build folder, build/pip (the Python package on, the tests off,
for the interpreter that runs setup.py: -DPython_EXECUTABLE), builds the targets _lidarpr,
_online and lidarpr there (-j CMAKE_BUILD_PARALLEL_LEVEL, else every core), and puts the two
modules, the program (lidarpr/bin/lidarpr, run by the console script lidarpr._cli:main) and
the list of the system libraries they need (lidarpr/_needed_libraries.json) into the package,
beside the Python sources, the stubs and py.typed.

Environment:
    LIDARPR_CMAKE_BUILD_DIR  a build folder to use instead of build/pip. One already configured
                             (the project's build/) is only built, the three targets, with its
                             own cache: nothing is reconfigured. An empty one is configured.
    LIDARPR_CMAKE_ARGS       more configure options for a folder configured here, e.g.
                             "-DLIDARPR_WITH_PCL=OFF".

setuptools' own files go to build/pip-setuptools (its build/lib* and bdist* would otherwise land
in the project's build/ folder), the egg-info too.
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
from importlib.util import module_from_spec, spec_from_file_location

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

SOURCE_DIR = os.path.dirname(os.path.abspath(__file__))
PACKAGE_SOURCE = os.path.join(SOURCE_DIR, "python", "lidarpr")
SETUPTOOLS_DIR = os.path.join(SOURCE_DIR, "build", "pip-setuptools")
TARGETS = ("_lidarpr", "_online", "lidarpr")


def project_version():
    with open(os.path.join(SOURCE_DIR, "CMakeLists.txt"), encoding="utf-8") as cmake_lists:
        match = re.search(r"project\(\s*lidarpr\s+VERSION\s+([0-9][0-9.]*)", cmake_lists.read())
    if not match:
        raise RuntimeError(f"{SOURCE_DIR}/CMakeLists.txt has no `project(lidarpr VERSION x.y.z`")
    return match.group(1)


def system_libraries():
    """python/lidarpr/_system_libraries.py, loaded by path: the package itself cannot be
    imported before its modules are built."""
    spec = spec_from_file_location("lidarpr_system_libraries",
                                   os.path.join(PACKAGE_SOURCE, "_system_libraries.py"))
    module = module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(command):
    print("+", shlex.join(command), flush=True)
    subprocess.run(command, check=True)


class CMakeBuild(build_ext):
    """Builds the CMake targets once for both extensions, then copies what the package holds."""

    def run(self):
        build_dir = os.environ.get("LIDARPR_CMAKE_BUILD_DIR") or os.path.join(SOURCE_DIR, "build",
                                                                             "pip")
        build_dir = os.path.abspath(build_dir)
        if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
            run(["cmake", "-S", SOURCE_DIR, "-B", build_dir, "-DCMAKE_BUILD_TYPE=Release",
                 f"-DPython_EXECUTABLE={sys.executable}", "-DLIDARPR_BUILD_PYTHON=ON",
                 "-DLIDARPR_BUILD_TESTS=OFF", "-DLIDARPR_BUILD_BENCHMARKS=OFF",
                 *shlex.split(os.environ.get("LIDARPR_CMAKE_ARGS", ""))])
        elif "LIDARPR_CMAKE_ARGS" in os.environ:
            raise RuntimeError(f"LIDARPR_CMAKE_ARGS is for a folder configured here, and "
                               f"{build_dir} is configured already: change its options with "
                               f"`cmake {build_dir} -D...`, or pick a new folder")
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 1)
        try:
            run(["cmake", "--build", build_dir, "--target", *TARGETS, "-j", jobs])
        except subprocess.CalledProcessError as error:
            raise RuntimeError(f"building {' '.join(TARGETS)} in {build_dir} failed (no _lidarpr "
                               "target: CMake found no pybind11, see the configure output; "
                               "scripts/install_deps.sh installs it)") from error

        modules = {}
        for extension in self.extensions:
            name = extension.name.split(".")[-1]
            destination = self.get_ext_fullpath(extension.name)
            built = os.path.join(build_dir, "python", "lidarpr", os.path.basename(destination))
            if not os.path.exists(built):
                raise RuntimeError(f"{built} is missing: the build folder {build_dir} is not "
                                   f"configured for this Python ({sys.executable}, modules "
                                   f"named *{sysconfig.get_config_var('EXT_SUFFIX')}); use "
                                   "another LIDARPR_CMAKE_BUILD_DIR")
            os.makedirs(os.path.dirname(destination), exist_ok=True)
            shutil.copy2(built, destination)
            modules[name] = destination
        package_dir = os.path.dirname(modules["_lidarpr"])
        program = os.path.join(package_dir, "bin", "lidarpr")
        os.makedirs(os.path.dirname(program), exist_ok=True)
        shutil.copy2(os.path.join(build_dir, "lidarpr"), program)

        import json

        needed = system_libraries().describe({**modules, "lidarpr": program})
        with open(os.path.join(package_dir, "_needed_libraries.json"), "w",
                  encoding="utf-8") as listing:
            json.dump(needed, listing, indent=1)
            listing.write("\n")

    def get_outputs(self):
        package_dir = os.path.dirname(self.get_ext_fullpath("lidarpr._lidarpr"))
        return super().get_outputs() + [os.path.join(package_dir, "bin", "lidarpr"),
                                        os.path.join(package_dir, "_needed_libraries.json")]


os.makedirs(SETUPTOOLS_DIR, exist_ok=True)  # egg_info wants its folder to exist
setup(
    version=project_version(),
    packages=["lidarpr"],
    package_dir={"": "python"},
    package_data={"lidarpr": ["__init__.pyi", "py.typed"]},
    ext_modules=[Extension("lidarpr._lidarpr", sources=[]),
                 Extension("lidarpr._online", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": SETUPTOOLS_DIR}, "egg_info": {"egg_base": SETUPTOOLS_DIR}},
    zip_safe=False,
)
