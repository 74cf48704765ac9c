"""Starts the real segfilld on a free loopback port with a temporary database
(like tests/server/daemon_harness.*) for the Python client's tests.

Environment (set by CMake, tests/client/python/CMakeLists.txt):
  SEGFILLD              the segfilld binary
  SEGFILL_CLI           the segfill CLI (optional)
  SEGFILL_SOURCE_DIR    the repository
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

SOURCE_DIR = os.environ.get("SEGFILL_SOURCE_DIR") or os.path.normpath(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", ".."))

import segfill_client as sf  # noqa: E402  (as installed: tests/client/python/CMakeLists.txt)


def _find(env, *candidates):
    path = os.environ.get(env)
    if path:
        return path
    for c in candidates:
        for build in sorted(os.listdir(SOURCE_DIR)):
            p = os.path.join(SOURCE_DIR, build, c)
            if build.startswith("build") and os.access(p, os.X_OK):
                return p
    return None


SEGFILLD = _find("SEGFILLD", "server/segfilld")
SEGFILL_CLI = _find("SEGFILL_CLI", "client/segfill")


def small_scene(max_time=0.3, never_rest=False, seed=1, n=24):
    """24 explicit particles (4 and 12 mm) in a 10 x 2 x 10 cm box: < 1 s."""
    particles = [{"position": {"x": 0.01 + 0.015 * (k % 6), "y": 0.01, "z": 0.01 + 0.015 * (k // 6)},
                  "diameter": 0.012 if k % 2 else 0.004, "material": "glass"} for k in range(n)]
    end = {"max_time": max_time}
    if never_rest:
        end["rest_kinetic_energy"] = 0
    return {
        "name": "small",
        "materials": [{"name": "glass", "density": 2500, "youngs_modulus": 1e7, "poisson_ratio": 0.25},
                      {"name": "steel", "density": 7800, "youngs_modulus": 1e7, "poisson_ratio": 0.3}],
        "pairs": [{"material_a": "glass", "material_b": "glass", "restitution": 0.5,
                   "sliding_friction": 0.3}],
        "wall_pairs": [{"particle_material": "glass", "wall_material": "steel", "restitution": 0.5,
                        "sliding_friction": 0.3}],
        "container": {"width": 0.1, "depth": 0.02, "height": 0.1, "wall_material": "steel"},
        "particles": particles,
        "numerics": {"seed": seed, "end": end},
    }


def failing_scene():
    """One particle shot into the floor at 100 m/s by a scene whose step resolves impacts of
    0.1 m/s (numerics.max_impact_speed): admitted, the engine fails."""
    s = small_scene(0.1)
    s["particles"] = [{"position": {"x": 0.05, "y": 0.01, "z": 0.01}, "velocity": {"z": -100},
                       "diameter": 0.004, "material": "glass"}]
    s["numerics"] = {"max_impact_speed": 0.1, "end": {"max_time": 0.1}}
    return s


class Daemon:
    """segfilld serve in its own temp dir; stop() sends SIGTERM."""

    def __init__(self, dir, extra=(), listen="127.0.0.1:0", workers=2, db=None):
        self.dir = dir
        os.makedirs(dir, exist_ok=True)
        self.db = db or os.path.join(dir, "segfill.db")
        self.data_dir = os.path.join(dir, "data")
        self.port_file = os.path.join(dir, "port")
        self.log_path = os.path.join(dir, "daemon.log")
        self.args = [SEGFILLD, "serve", "--db", self.db, "--data-dir", self.data_dir,
                     "--listen", listen, "--port-file", self.port_file, "--workers", str(workers),
                     "--threads-per-job", "1", "--progress-interval", "0.1"] + list(extra)
        self.proc = None
        self.port = None

    def start(self, timeout=20.0):
        if os.path.exists(self.port_file):
            os.remove(self.port_file)
        self._log = open(self.log_path, "ab")
        self.proc = subprocess.Popen(self.args, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL)
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if os.path.exists(self.port_file):
                with open(self.port_file) as f:
                    self.port = int(f.read())
                return self
            if self.proc.poll() is not None:
                self._log.close()
                raise RuntimeError("segfilld exited %d:\n%s" % (self.proc.returncode, self.log()))
            time.sleep(0.02)
        raise RuntimeError("segfilld did not serve within %.0f s:\n%s" % (timeout, self.log()))

    @property
    def address(self):
        return "127.0.0.1:%d" % self.port

    def log(self):
        try:
            with open(self.log_path, errors="replace") as f:
                return f.read()
        except OSError:
            return ""

    def stop(self, timeout=30.0):
        """SIGTERM, wait; the exit code (-1 when it had to be killed)."""
        if self.proc is None or self.proc.poll() is not None:
            return self.proc.returncode if self.proc else 0
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            return -1
        finally:
            self._log.close()

    def kill(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
            self._log.close()


class DaemonTestCase(unittest.TestCase):
    """One daemon per test class (loopback, no credentials)."""

    daemon_args = ()
    workers = 2

    @classmethod
    def setUpClass(cls):
        if not SEGFILLD:
            raise unittest.SkipTest("no segfilld binary (set SEGFILLD)")
        cls.tmp = tempfile.mkdtemp(prefix="segfill-pytest-")
        cls.daemon = Daemon(os.path.join(cls.tmp, "d"), extra=cls.daemon_args, workers=cls.workers).start()
        cls.client = sf.connect(cls.daemon.address)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        code = cls.daemon.stop()
        if code != 0:
            print(cls.daemon.log(), file=sys.stderr)
        shutil.rmtree(cls.tmp, ignore_errors=True)
        assert code == 0, "segfilld exited %d after SIGTERM" % code


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f)
    return path
