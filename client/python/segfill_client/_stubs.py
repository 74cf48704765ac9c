"""The generated messages and stubs of proto/segfill/v1.

They are generated when the package is built (setup.py) and installed with it
as the package `segfill.v1`; they are never checked in.
"""

try:
    from segfill.v1 import result_pb2, scene_pb2, service_pb2, service_pb2_grpc
except ImportError as e:  # pragma: no cover - a broken installation
    raise ImportError(
        "segfill_client: the generated stubs (segfill.v1) are not installed with it (%s). Install "
        "the package: pip install --no-build-isolation --no-deps ./client/python "
        "(client/python/README.md)" % e) from e

__all__ = ["result_pb2", "scene_pb2", "service_pb2", "service_pb2_grpc"]
