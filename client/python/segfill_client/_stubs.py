"""Finds the Python stubs that the CMake build generates from proto/.

The stubs (segfill/v1/*_pb2.py, *_pb2_grpc.py) live in the build tree, in
BUILD/client/python/gen (target segfill_python_stubs); they are never checked
in. They are found, in this order: already importable (PYTHONPATH), the folder
in $SEGFILL_PYTHON_STUBS, or a build*/client/python/gen folder of the source
tree this package sits in (newest first).
"""

import glob
import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
_REPO = os.path.normpath(os.path.join(_HERE, "..", "..", ".."))


def _importable():
    try:
        from segfill.v1 import service_pb2  # noqa: F401
        from segfill.v1 import service_pb2_grpc  # noqa: F401
    except ImportError:
        return False
    return True


def _candidates():
    env = os.environ.get("SEGFILL_PYTHON_STUBS")
    if env:
        yield env
    found = glob.glob(os.path.join(_REPO, "build*", "client", "python", "gen"))
    found.sort(key=lambda p: os.path.getmtime(p), reverse=True)
    yield from found


def load():
    """Makes `segfill.v1` importable; raises ImportError saying how if not."""
    if _importable():
        return
    tried = []
    for path in _candidates():
        tried.append(path)
        if os.path.exists(os.path.join(path, "segfill", "v1", "service_pb2.py")):
            sys.path.insert(0, path)
            # a namespace package cached before the path was added
            for name in ("segfill.v1", "segfill"):
                sys.modules.pop(name, None)
            if _importable():
                return
            sys.path.remove(path)
    raise ImportError(
        "segfill_client: no generated stubs (segfill/v1/service_pb2.py). Build them with "
        "`cmake --build BUILD --target segfill_python_stubs` and put BUILD/client/python/gen "
        "on PYTHONPATH or in $SEGFILL_PYTHON_STUBS"
        + (" (looked in: " + ", ".join(tried) + ")" if tried else "")
        + ". Run with /usr/bin/python3, which sees Debian's python3-grpcio and python3-protobuf."
    )
