"""Builds segfill-client with the gRPC stubs of proto/segfill/v1 generated into the build.

The stubs (segfill/v1/{scene,result,service}_pb2.py, .pyi, service_pb2_grpc.py)
are written into the build's lib folder, never into the source tree, and are
installed as the package `segfill.v1` next to `segfill_client`. They are
made by, in this order:
  $SEGFILL_PYTHON_STUBS         a folder of stubs made already (CMake's
                                BUILD/client/python/gen), copied
  protoc + grpc_python_plugin   Debian's protobuf-compiler and
                                protobuf-compiler-grpc ($SEGFILL_PROTOC and
                                $SEGFILL_GRPC_PYTHON_PLUGIN override PATH)
  grpc_tools.protoc             the grpcio-tools package, where installed
The .proto files are read from $SEGFILL_PROTO_DIR, else the repository's
proto/ (two folders up). Build folders go to $SEGFILL_PYTHON_BUILD_DIR, else
to a temporary folder removed at exit, so that builds from one source tree
never share (or litter) a build/ folder.
"""

from __future__ import annotations

import atexit
import os
import shutil
import subprocess
import sys
import tempfile

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
PROTOS = ["segfill/v1/scene.proto", "segfill/v1/result.proto", "segfill/v1/service.proto"]
V1_INIT = '"""segfill.v1: the generated messages and stubs of proto/segfill/v1 (segfill-client)."""\n'


def _proto_root() -> str:
    env = os.environ.get("SEGFILL_PROTO_DIR")
    candidates = [env] if env else []
    candidates += [os.path.join(HERE, "..", "..", "proto"), os.path.join(HERE, "proto")]
    for c in candidates:
        if os.path.exists(os.path.join(c, PROTOS[0])):
            return os.path.abspath(c)
    raise SystemExit("segfill-client: no %s under %s (set SEGFILL_PROTO_DIR to the repository's "
                     "proto/)" % (PROTOS[0], ", ".join(candidates)))


def _generate(out: str) -> str:
    """Writes the stubs under out/segfill/v1; returns how they were made."""
    stubs = os.environ.get("SEGFILL_PYTHON_STUBS")
    if stubs:
        src = os.path.join(stubs, "segfill", "v1")
        if not os.path.exists(os.path.join(src, "service_pb2_grpc.py")):
            raise SystemExit("segfill-client: $SEGFILL_PYTHON_STUBS=%s has no segfill/v1/"
                             "service_pb2_grpc.py" % stubs)
        dst = os.path.join(out, "segfill", "v1")
        os.makedirs(dst, exist_ok=True)
        for name in os.listdir(src):
            if name.endswith((".py", ".pyi")):
                shutil.copyfile(os.path.join(src, name), os.path.join(dst, name))
        return "copied from " + stubs
    root = _proto_root()
    protoc = os.environ.get("SEGFILL_PROTOC") or shutil.which("protoc")
    plugin = os.environ.get("SEGFILL_GRPC_PYTHON_PLUGIN") or shutil.which("grpc_python_plugin")
    outs = ["--python_out=" + out, "--pyi_out=" + out]
    if protoc and plugin:
        cmd = [protoc, "-I", root] + outs + ["--grpc_out=" + out,
                                             "--plugin=protoc-gen-grpc=" + plugin] + PROTOS
        how = "%s + %s" % (protoc, plugin)
    else:
        try:
            import grpc_tools  # type: ignore[import-not-found]
        except ImportError:
            raise SystemExit(
                "segfill-client: cannot generate the gRPC stubs: need protoc and grpc_python_plugin "
                "(apt-get install protobuf-compiler protobuf-compiler-grpc) or grpcio-tools") from None
        include = os.path.join(os.path.dirname(grpc_tools.__file__), "_proto")
        cmd = [sys.executable, "-m", "grpc_tools.protoc", "-I", root, "-I", include] + outs + [
            "--grpc_python_out=" + out] + PROTOS
        how = "grpc_tools.protoc"
    subprocess.run(cmd, check=True, cwd=root)
    return how


class BuildWithStubs(build_py):
    """build_py, then the stubs into the build's lib folder as the package segfill.v1."""

    def run(self) -> None:
        super().run()
        how = _generate(self.build_lib)
        v1 = os.path.join(self.build_lib, "segfill", "v1")
        # segfill is a namespace package; segfill.v1 a regular one, typed by its .pyi files
        with open(os.path.join(v1, "__init__.py"), "w") as f:
            f.write(V1_INIT)
        open(os.path.join(v1, "py.typed"), "w").close()
        self.announce("segfill-client: stubs of %s (%s)" % (", ".join(PROTOS), how), level=2)


def _build_base() -> str:
    env = os.environ.get("SEGFILL_PYTHON_BUILD_DIR")
    if env:
        os.makedirs(env, exist_ok=True)
        return env
    tmp = tempfile.mkdtemp(prefix="segfill-client-build-")
    atexit.register(shutil.rmtree, tmp, True)
    return tmp


_base = _build_base()
setup(cmdclass={"build_py": BuildWithStubs},
      options={"build": {"build_base": os.path.join(_base, "build")},
               "egg_info": {"egg_base": _base}})
