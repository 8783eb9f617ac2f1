"""lidarpr: LiDAR place recognition with 2-D projections and visual foundation models.

The C++ core (scans, projections, descriptor banks, the evaluator, Scan Context), with
numpy arrays in and out. Every error is a ``lidarpr.Error`` (a ``ValueError``) whose
message names the file, key or argument and what was expected.

Evaluating your own descriptors under lidarpr's protocol::

    import lidarpr
    bank = lidarpr.Bank(descriptors, poses, timestamps, sequence="00")
    print(lidarpr.evaluate(bank)["summary"])
"""

# A wheel names the system libraries its modules need (lidarpr/_system_libraries.py): a
# missing one is an ImportError naming its Debian package. The build tree's package has no
# list, and the check passes.
from ._system_libraries import check as _check_libraries

_check_libraries("_lidarpr")

from ._lidarpr import (  # noqa: F401  (the public names)
    absolute_trajectory_error,
    kitti_relative_error,
    Bank,
    Cache,
    Config,
    Ensemble,
    Error,
    Projector,
    ScanContext,
    Sequence,
    __version__,
    build_info,
    evaluate,
    load_bank,
    load_config,
    load_ensemble,
    open_cache,
    open_sequence,
    make_scan_context,
    read_scan,
    scan_context_distance,
    set_log_level,
)

__all__ = [
    "absolute_trajectory_error",
    "kitti_relative_error",
    "Bank",
    "Cache",
    "Config",
    "Ensemble",
    "Error",
    "Projector",
    "ScanContext",
    "Sequence",
    "__version__",
    "build_info",
    "evaluate",
    "load_bank",
    "load_config",
    "load_ensemble",
    "open_cache",
    "open_sequence",
    "make_scan_context",
    "read_scan",
    "scan_context_distance",
    "set_log_level",
]

# The pose graph is in a build with Ceres (LIDARPR_WITH_CERES) only.
try:
    from ._lidarpr import PoseGraph  # noqa: F401

    __all__.append("PoseGraph")
except ImportError:
    pass

# The online recognizer lives in a module of its own (it loads LibTorch): imported when one of
# its names is first used.
_ONLINE = ("PlaceRecognizer", "Relocalizer", "LoopDecision", "Candidate", "Verification")


def __getattr__(name):
    if name in _ONLINE:
        _check_libraries("_online")
        from . import _online

        value = getattr(_online, name)
        value.__module__ = "lidarpr"
        return value
    raise AttributeError(f"module 'lidarpr' has no attribute '{name}'")


def __dir__():
    return sorted(list(globals()) + list(_ONLINE))


# Shown as lidarpr.Bank, lidarpr.Error, ... rather than the extension's own name.
for _name in __all__:
    _value = globals()[_name]
    if isinstance(_value, type):
        _value.__module__ = "lidarpr"
del _name, _value
