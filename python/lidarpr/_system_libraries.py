"""The shared libraries a wheel's binaries need from the system, named with their Debian packages.

A wheel (setup.py) carries the C++ core linked into three binaries, the modules _lidarpr and
_online and the command lidarpr, and links LibTorch, PCL, OpenCV, OpenBLAS, yaml-cpp, spdlog,
fmt, the ROS bag codecs (bz2, lz4, zstd, sqlite3) and what Debian's static Ceres pulls in
(glog, SuiteSparse) from the system; FAISS (Debian ships libfaiss.a only) and Ceres are
inside the binaries. At build time, describe() reads each binary's NEEDED entries
(`readelf -d`) and asks dpkg which package ships each library, and setup.py writes the answer
into the package as _needed_libraries.json::

    {"built_on": "Debian GNU/Linux 12 (bookworm)",
     "binaries": {"_lidarpr": [{"soname": "libpcl_common.so.1.13",
                                "package": "libpcl-common1.13"}, ...],
                  "_online": [...], "lidarpr": [...]}}

("package" is null for a library no Debian package shipped on the build machine.)

At run time, check(binary) runs right before a module is imported and check_program(path)
before the command is executed: a missing library is an ImportError that names every missing
one, its package and the apt-get line. A module's libraries are dlopen()ed, which costs
nothing as the import loads them next; the command's are listed by the dynamic loader
(`ldd`), so the Python process does not load LibTorch only to exec a program that loads it
again. The build tree's package (PYTHONPATH=build/python) has no list and is not checked.
"""

import ctypes
import os
import re

_NEEDED_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_needed_libraries.json")
_needed_cache = {}

# Debian 12's packages of the libraries lidarpr links, for a build machine without dpkg
# (dpkg's answer, where there is one, is the one written into the wheel).
_KNOWN_PACKAGES = {
    "libc10.so.1.13": "libtorch1.13",
    "libtorch.so.1.13": "libtorch1.13",
    "libtorch_cpu.so.1.13": "libtorch1.13",
    "libceres.so.3": "libceres3",  # Debian's CMake config links libceres.a: needed only by
    # a build against another Ceres
    "libopenblas.so.0": "libopenblas0",
    "libblas.so.3": "libblas3",  # or any other provider: libopenblas0, libatlas3-base
    "liblapack.so.3": "liblapack3",
    "libglog.so.1": "libgoogle-glog0v6",
    "libcholmod.so.3": "libcholmod3",
    "libcxsparse.so.3": "libcxsparse3",
    "libyaml-cpp.so.0.7": "libyaml-cpp0.7",
    "libspdlog.so.1.10": "libspdlog1.10",
    "libfmt.so.9": "libfmt9",
    "libxxhash.so.0": "libxxhash0",
    "libbz2.so.1.0": "libbz2-1.0",
    "liblz4.so.1": "liblz4-1",
    "libzstd.so.1": "libzstd1",
    "libsqlite3.so.0": "libsqlite3-0",
    "libgomp.so.1": "libgomp1",
    "libstdc++.so.6": "libstdc++6",
    "libgcc_s.so.1": "libgcc-s1",
    "libc.so.6": "libc6",
    "libm.so.6": "libc6",
    "ld-linux-x86-64.so.2": "libc6",
}
# PCL and OpenCV: one package per component, named after the library and its version
# (libpcl_io.so.1.13 -> libpcl-io1.13, libopencv_imgcodecs.so.406 -> libopencv-imgcodecs406).
_COMPONENT_PACKAGES = re.compile(r"lib(pcl|opencv)_(\w+)\.so\.([0-9.]+)$")


def known_package(soname):
    """The Debian 12 package that ships soname, from lidarpr's table; None when not listed."""
    if soname in _KNOWN_PACKAGES:
        return _KNOWN_PACKAGES[soname]
    match = _COMPONENT_PACKAGES.match(soname)
    if match:
        library, component, version = match.groups()
        return f"lib{library}-{component.replace('_', '-')}{version}"
    return None


# --- at build time (setup.py) ---------------------------------------------------------------


def needed_sonames(path):
    """The NEEDED entries of an ELF file, in order, from `readelf -d`."""
    import subprocess

    listing = subprocess.run(["readelf", "-d", path], check=True, capture_output=True,
                             text=True).stdout
    return re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", listing)


def _library_paths():
    """soname -> path of the dynamic loader's cache (`ldconfig -p`), native ABI first."""
    import subprocess
    import sysconfig

    ldconfig = next((p for p in ("/sbin/ldconfig", "/usr/sbin/ldconfig") if os.path.exists(p)),
                    "ldconfig")
    try:
        listing = subprocess.run([ldconfig, "-p"], check=True, capture_output=True,
                                 text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return {}
    multiarch = sysconfig.get_config_var("MULTIARCH") or ""
    paths = {}
    for soname, path in re.findall(r"^\s+(\S+) \([^)]*\) => (\S+)$", listing, re.MULTILINE):
        native = bool(multiarch) and f"/{multiarch}/" in path
        if soname not in paths or (native and f"/{multiarch}/" not in paths[soname]):
            paths[soname] = path
    return paths


def _candidate_paths(path):
    """The path, the file it resolves to, each with and without the /usr of merged-usr
    (dpkg knows /lib/x86_64-linux-gnu/libc.so.6 but /usr/lib/x86_64-linux-gnu/libfmt.so.9)."""
    candidates = []
    for one in (path, os.path.realpath(path)):
        other = one[len("/usr"):] if one.startswith("/usr/") else "/usr" + one
        for each in (one, other):
            if each not in candidates:
                candidates.append(each)
    return candidates


def dpkg_packages(sonames):
    """soname -> the Debian package that ships it on this machine (`dpkg -S`), for the sonames
    dpkg knows; empty without dpkg."""
    import shutil
    import subprocess

    if shutil.which("dpkg") is None:
        return {}
    paths = _library_paths()
    candidates = {soname: _candidate_paths(paths[soname]) for soname in sonames if soname in paths}
    queried = sorted({path for each in candidates.values() for path in each})
    if not queried:
        return {}
    # dpkg -S exits 1 when some paths belong to no package (alternatives' links): the others
    # are still answered.
    listing = subprocess.run(["dpkg", "-S", *queried], capture_output=True, text=True).stdout
    owner = {}
    for line in listing.splitlines():
        packages, separator, path = line.partition(": /")
        if separator and not packages.startswith("diversion by"):
            owner["/" + path] = packages.split(",")[0].split(":")[0].strip()
    return {soname: next(owner[p] for p in paths_ if p in owner)
            for soname, paths_ in candidates.items() if any(p in owner for p in paths_)}


def _os_name():
    try:
        with open("/etc/os-release", encoding="utf-8") as release:
            match = re.search(r'^PRETTY_NAME="?([^"\n]*)"?$', release.read(), re.MULTILINE)
            return match.group(1) if match else "unknown"
    except OSError:
        return "unknown"


def describe(binaries):
    """The contents of _needed_libraries.json for binaries ({name: path of the ELF file})."""
    needed = {name: needed_sonames(path) for name, path in binaries.items()}
    packages = dpkg_packages(sorted({soname for each in needed.values() for soname in each}))
    return {
        "built_on": _os_name(),
        "binaries": {name: [{"soname": soname,
                             "package": packages.get(soname) or known_package(soname)}
                            for soname in sonames]
                     for name, sonames in needed.items()},
    }


# --- at run time -----------------------------------------------------------------------------


def _needed(binary):
    """The libraries of binary from the wheel's list; None without a list (a build tree)."""
    if "binaries" not in _needed_cache:
        try:
            with open(_NEEDED_FILE, encoding="utf-8") as listing:
                import json

                _needed_cache.update(json.load(listing))
        except FileNotFoundError:
            _needed_cache["binaries"] = None
    binaries = _needed_cache["binaries"]
    return None if binaries is None else binaries.get(binary, [])


def _dlopen_error(soname):
    """None when soname loads, else the loader's message."""
    try:
        ctypes.CDLL(soname)
        return None
    except OSError as error:
        return str(error)


def check_libraries(binary, libraries, load_error=_dlopen_error, built_on=None):
    """Raises ImportError naming every library of libraries ([{"soname", "package"}], what
    binary needs) for which load_error(soname) gives a message ("<soname>: <why>" when the
    library itself is not found); returns None when all load."""
    missing = []
    for library in libraries:
        error = load_error(library["soname"])
        if error is not None:
            missing.append((library["soname"], library.get("package"), error))
    if not missing:
        return
    described = []
    for soname, package, error in missing:
        text = soname + (f" (Debian package {package})" if package else
                         " (from no Debian package on the machine the wheel was built on)")
        # There but not loadable (a library it needs is missing, a symbol version too new):
        # the loader's own words.
        if not re.match(re.escape(soname) + r": (cannot open shared object file|not found)",
                        error):
            text += f" [{error}]"
        described.append(text)
    packages = sorted({package for _, package, _ in missing if package})
    install = f": sudo apt-get install {' '.join(packages)}" if packages else ""
    several = len(missing) > 1
    origin = f"; the wheel was built on {built_on}" if built_on else ""
    raise ImportError(f"lidarpr needs {', '.join(described)}, which "
                      f"{'do' if several else 'does'} not load on this system (the wheel's "
                      f"{binary} links {'them' if several else 'it'}{origin}){install}")


def check(binary):
    """Before importing the module binary (_lidarpr, _online): ImportError naming every
    library of the wheel's list that does not load. No list (a build tree): no check."""
    libraries = _needed(binary)
    if libraries:
        check_libraries(binary, libraries, built_on=_needed_cache.get("built_on"))


def parse_loader_listing(listing):
    """The sonames that `ldd`'s listing reports as not found ("libx.so.1 => not found")."""
    return set(re.findall(r"^\s*(\S+) => not found\s*$", listing, re.MULTILINE))


def check_program(path, binary="lidarpr"):
    """Before executing the command at path: ImportError naming every library the dynamic
    loader cannot find for it (those of another library included). No list, or no ldd:
    no check (the loader still refuses to start the program, naming the first missing)."""
    import shutil
    import subprocess

    libraries = _needed(binary)
    if libraries is None or shutil.which("ldd") is None:
        return
    result = subprocess.run(["ldd", path], capture_output=True, text=True)
    not_found = parse_loader_listing(result.stdout)
    if not not_found:
        return
    listed = {library["soname"] for library in libraries}
    others = [{"soname": soname, "package": known_package(soname)}
              for soname in sorted(not_found - listed)]
    check_libraries(binary, list(libraries) + others,
                    lambda soname: f"{soname}: not found" if soname in not_found else None,
                    built_on=_needed_cache.get("built_on"))
