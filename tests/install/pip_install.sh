#!/usr/bin/env bash
# `pip install .` and a wheel cannot silently break (issue 44): from the source tree, with the
# targets of this build (LIDARPR_CMAKE_BUILD_DIR: nothing is rebuilt or reconfigured),
#  1. `pip install --no-build-isolation --no-deps <source>` into a temporary virtual
#     environment (--system-site-packages: Debian's numpy and torch), then, from a folder away
#     from the source tree: the package imported is the venv's, one evaluation on a bank of
#     position-dependent descriptors finds the revisits (and random descriptors do not), the
#     online module loads, the stubs and py.typed are there, `<venv>/bin/lidarpr --version`
#     names the package's version, no binary has a RUNPATH into the build or source tree;
#  2. the system-library check: check_libraries with a fake list (the message names each
#     missing soname, its package and the apt-get line; a present one passes; a library that
#     is there but fails to load shows the loader's words), the ldd listing parser, the
#     fallback table against dpkg for every library the build links, and end to end: a bogus
#     soname written into the venv's _needed_libraries.json makes `import lidarpr` fail naming
#     it;
#  3. `python3 -m build --wheel --no-isolation` into a temporary folder: one platform wheel
#     with the modules, the program (executable), the stubs, the list and the entry point,
#     installed into a second fresh venv with the import and --version checks again;
#  and setuptools wrote nothing into the source tree but build/pip-setuptools (no build/lib*,
#  no egg-info, no untracked file).
# Usage: pip_install.sh <source dir> <build dir> [python, default /usr/bin/python3]
set -euo pipefail
source_dir=$(cd "$1" && pwd)
build=$(cd "$2" && pwd)
python=${3:-/usr/bin/python3}

skip() {
  if [[ "${CI:-}" == "true" || "${CI:-}" == "1" ]]; then
    echo "FAILED: $1, and CI=true forbids skipping"
    exit 1
  fi
  echo "SKIPPED: $1"
  exit 0
}
"${python}" -c 'import venv, ensurepip' 2>/dev/null ||
  skip "${python} has no venv/ensurepip (python3-venv)"
"${python}" -c 'import build' 2>/dev/null || skip "${python} has no build module (python3-build)"
"${python}" -c 'import numpy' 2>/dev/null || skip "${python} has no numpy (python3-numpy)"
command -v readelf >/dev/null || skip "no readelf (binutils)"
suffix=$("${python}" -c 'import sysconfig; print(sysconfig.get_config_var("EXT_SUFFIX"))')
[[ -f "${build}/python/lidarpr/_lidarpr${suffix}" ]] ||
  skip "${build} has no Python package for ${python} (pybind11-dev, LIDARPR_BUILD_PYTHON)"

work=$(mktemp -d "${TMPDIR:-/tmp}/lidarpr-pip-XXXXXX")
trap 'rm -rf "${work}"' EXIT
mkdir "${work}/elsewhere"
# Nothing from the user's site, pip's configuration, cache or an index.
export PYTHONNOUSERSITE=1 PIP_CONFIG_FILE=/dev/null PIP_NO_INDEX=1 PIP_NO_CACHE_DIR=1
export PIP_DISABLE_PIP_VERSION_CHECK=1 LIDARPR_CMAKE_BUILD_DIR="${build}"
unset LIDARPR_CMAKE_ARGS PYTHONPATH

untracked() {
  git -C "${source_dir}" status --porcelain --untracked-files=all 2>/dev/null |
    grep '^??' | sort || true
}
untracked >"${work}/untracked.before"
ls -d "${source_dir}"/build/{lib,bdist,temp}* "${source_dir}"/{,python/}*.egg-info \
  2>/dev/null >"${work}/setuptools.before" || true

make_venv() {
  "${python}" -m venv --system-site-packages "$1"
}

# Imports the venv's package from ${work}/elsewhere: its own, its stubs, the online module, the
# command's version.
check_installed() {
  local venv=$1
  (cd "${work}/elsewhere" && "${venv}/bin/python" - "${venv}" "${source_dir}" "${build}") <<'PY'
import pathlib, sys, sysconfig
venv, source, build = (pathlib.Path(p).resolve() for p in sys.argv[1:])
import lidarpr
package = pathlib.Path(lidarpr.__file__).resolve().parent
assert package.is_relative_to(venv), f"imported {package}, not the package in {venv}"
assert package == pathlib.Path(sysconfig.get_paths()["platlib"]).resolve() / "lidarpr", package
for name in ("__init__.pyi", "py.typed", "_needed_libraries.json", "bin/lidarpr"):
    assert (package / name).is_file(), f"{name} is not installed in {package}"
assert lidarpr.PlaceRecognizer.__module__ == "lidarpr"  # the online module loads
print("imported", lidarpr.__version__, "from", package)
PY
  local version
  version=$(cd "${work}/elsewhere" &&
    "${venv}/bin/python" -c 'import lidarpr; print(lidarpr.__version__)')
  "${venv}/bin/lidarpr" --version | tee "${work}/version.txt"
  grep -q "^lidarpr ${version} " "${work}/version.txt" ||
    { echo "lidarpr --version does not name the package's version ${version}"; exit 1; }
}

echo "== pip install --no-build-isolation --no-deps ${source_dir}"
make_venv "${work}/venv"
start=${SECONDS}
"${work}/venv/bin/python" -m pip install --no-build-isolation --no-deps "${source_dir}" \
  >"${work}/pip.log" 2>&1 || { cat "${work}/pip.log"; exit 1; }
echo "installed in $((SECONDS - start)) s"
check_installed "${work}/venv"

echo "== one evaluation, the binaries' RUNPATH, the system-library check"
(cd "${work}/elsewhere" && "${work}/venv/bin/python" - "${source_dir}" "${build}") <<'PY'
import json, pathlib, re, subprocess, sys
import numpy as np
import lidarpr
from lidarpr import _system_libraries as system

# Two laps of a 50 m circle; descriptors that depend on the position (revisits look alike).
n = 300
angle = np.linspace(0.0, 4.0 * np.pi, n, endpoint=False)
poses = np.tile(np.eye(4), (n, 1, 1))
poses[:, 0, 3], poses[:, 1, 3] = 50.0 * np.cos(angle), 50.0 * np.sin(angle)
rng = np.random.default_rng(0)
projection = rng.normal(size=(3, 16))
places = np.sin(poses[:, :3, 3] / 20.0 @ projection) + 0.1 * rng.normal(size=(n, 16))
config = {"eval.regime": "time_window"}
result = lidarpr.evaluate(lidarpr.Bank(places.astype(np.float32), poses, np.arange(n) * 1.0,
                                       sequence="00"), config=config)
noise = lidarpr.evaluate(lidarpr.Bank(rng.normal(size=(n, 16)).astype(np.float32), poses,
                                      np.arange(n) * 1.0, sequence="00"), config=config)
print(result["summary"])
recall, chance = result["metrics"]["recall_at"]["1"], noise["metrics"]["recall_at"]["1"]
assert recall > 0.9 and chance < 0.3, (recall, chance)

package = pathlib.Path(lidarpr.__file__).parent
trees = [str(pathlib.Path(p).resolve()) for p in sys.argv[1:]]
binaries = [*package.glob("_lidarpr*.so"), *package.glob("_online*.so"), package / "bin/lidarpr"]
for binary in binaries:
    dynamic = subprocess.run(["readelf", "-d", binary], check=True, capture_output=True,
                             text=True).stdout
    for path in re.findall(r"\((?:RUNPATH|RPATH)\)\s+Library \w+: \[([^\]]*)\]", dynamic):
        assert not any(tree in path for tree in trees), f"{binary} has RUNPATH {path}"

needed = json.loads((package / "_needed_libraries.json").read_text())
assert sorted(needed["binaries"]) == ["_lidarpr", "_online", "lidarpr"], needed["binaries"].keys()
sonames = {entry["soname"] for each in needed["binaries"].values() for entry in each}
for expected in ("libtorch_cpu.so", "libpcl_common.so", "libopencv_core.so"):
    assert any(s.startswith(expected) for s in sonames), f"no {expected}* in {sorted(sonames)}"
# The fallback table against dpkg's answers on this machine (BLAS / LAPACK: any provider).
if needed["built_on"].startswith("Debian"):
    alternatives = {"libblas.so.3", "liblapack.so.3", "libopenblas.so.0"}
    for entry in (e for each in needed["binaries"].values() for e in each):
        known, soname = system.known_package(entry["soname"]), entry["soname"]
        if soname in alternatives:
            continue
        assert entry["package"] is not None, f"dpkg knows no package of {soname}"
        assert known in (None, entry["package"]), (soname, "table", known, "dpkg", entry)

# A fake list: the missing ones named with their packages and the apt-get line.
present = {"soname": "libc.so.6", "package": "libc6"}
system.check_libraries("_lidarpr", [present])
fake = [present, {"soname": "liblidarpr-absent.so.7", "package": "liblidarpr-absent7"},
        {"soname": "liblidarpr-nowhere.so.1", "package": None}]
try:
    system.check_libraries("_lidarpr", fake, built_on="Debian GNU/Linux 12 (bookworm)")
    raise AssertionError("no ImportError for two missing libraries")
except ImportError as error:
    message = str(error)
print(message)
assert "liblidarpr-absent.so.7 (Debian package liblidarpr-absent7)" in message, message
assert "liblidarpr-nowhere.so.1 (from no Debian package" in message, message
assert message.endswith(": sudo apt-get install liblidarpr-absent7"), message
assert "libc.so.6" not in message and "_lidarpr" in message, message
# There but not loadable: the loader's words are kept.
try:
    system.check_libraries("_online", [present], lambda soname: "libx.so.1: cannot open shared "
                           "object file: No such file or directory")
    raise AssertionError("no ImportError for a library whose dependency is missing")
except ImportError as error:
    assert "libc.so.6 (Debian package libc6) [libx.so.1: cannot open" in str(error), error
listing = ("\tlinux-vdso.so.1 (0x00007ffd)\n\tlibpcl_io.so.1.13 => not found\n"
           "\tlibc.so.6 => /lib/x86_64-linux-gnu/libc.so.6 (0x00007f)\n")
assert system.parse_loader_listing(listing) == {"libpcl_io.so.1.13"}
system.check_program(str(package / "bin/lidarpr"))  # this system has them all
print("the system-library check names what is missing")
PY

# End to end: a library the list says _lidarpr needs is missing, and `import lidarpr` says so.
site=$("${work}/venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["platlib"])')
listing=${site}/lidarpr/_needed_libraries.json
cp "${listing}" "${work}/listing.json"
"${work}/venv/bin/python" - "${listing}" <<'PY'
import json, sys
needed = json.load(open(sys.argv[1]))
needed["binaries"]["_lidarpr"].append({"soname": "liblidarpr-bogus.so.9",
                                       "package": "liblidarpr-bogus9"})
json.dump(needed, open(sys.argv[1], "w"))
PY
if (cd "${work}/elsewhere" && "${work}/venv/bin/python" -c 'import lidarpr') \
  >"${work}/bogus.log" 2>&1; then
  echo "import lidarpr succeeded although _needed_libraries.json lists a missing library"
  exit 1
fi
bogus="liblidarpr-bogus.so.9 (Debian package liblidarpr-bogus9).*apt-get install liblidarpr-bogus9"
grep -q "ImportError: lidarpr needs ${bogus}" "${work}/bogus.log" ||
  { cat "${work}/bogus.log"; exit 1; }
tail -n 1 "${work}/bogus.log"
cp "${work}/listing.json" "${listing}"

echo "== python3 -m build --wheel --no-isolation"
start=${SECONDS}
(cd "${source_dir}" && "${work}/venv/bin/python" -m build --wheel --no-isolation \
  --outdir "${work}/dist" .) >"${work}/build.log" 2>&1 || { cat "${work}/build.log"; exit 1; }
echo "built in $((SECONDS - start)) s"
wheels=("${work}"/dist/*.whl)
[[ ${#wheels[@]} -eq 1 ]] || { echo "expected one wheel, got: ${wheels[*]}"; exit 1; }
wheel=${wheels[0]}
"${python}" - "${wheel}" "${suffix}" <<'PY'
import re, sys, zipfile
wheel, suffix = sys.argv[1:]
name = wheel.rsplit("/", 1)[1]
assert re.fullmatch(r"lidarpr-[0-9.]+-cp3\d+-cp3\d+-linux_\w+\.whl", name), name
members = {info.filename: info for info in zipfile.ZipFile(wheel).infolist()}
for path in (f"lidarpr/_lidarpr{suffix}", f"lidarpr/_online{suffix}", "lidarpr/bin/lidarpr",
             "lidarpr/__init__.py", "lidarpr/__init__.pyi", "lidarpr/py.typed",
             "lidarpr/_cli.py", "lidarpr/_system_libraries.py", "lidarpr/_needed_libraries.json"):
    assert path in members, f"{path} is not in {name}"
assert members["lidarpr/bin/lidarpr"].external_attr >> 16 & 0o111, "bin/lidarpr is not executable"
(entry_points,) = [p for p in members if p.endswith(".dist-info/entry_points.txt")]
assert "lidarpr = lidarpr._cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()
print(name, f"{sum(i.file_size for i in members.values()) / 2**20:.0f} MiB unpacked")
PY
make_venv "${work}/venv-wheel"
"${work}/venv-wheel/bin/python" -m pip install --no-deps "${wheel}" >"${work}/pip-wheel.log" 2>&1 ||
  { cat "${work}/pip-wheel.log"; exit 1; }
check_installed "${work}/venv-wheel"

# setuptools kept to build/pip-setuptools: no build/lib*, bdist*, temp*, egg-info, untracked file.
ls -d "${source_dir}"/build/{lib,bdist,temp}* "${source_dir}"/{,python/}*.egg-info \
  2>/dev/null >"${work}/setuptools.after" || true
diff "${work}/setuptools.before" "${work}/setuptools.after" ||
  { echo "setuptools wrote into ${source_dir}/build outside build/pip-setuptools"; exit 1; }
[[ -d "${source_dir}/build/pip-setuptools" ]] ||
  { echo "setuptools did not use ${source_dir}/build/pip-setuptools"; exit 1; }
untracked >"${work}/untracked.after"
diff "${work}/untracked.before" "${work}/untracked.after" ||
  { echo "pip or build left files in the source tree that git does not ignore"; exit 1; }
echo "pip install and the wheel: installed, imported, evaluated, --version"
