"""segfill_client as installed, without the daemon: the package itself, its
typed data, to_dataframe and summarize, and its streaming, fetch, label and
resubmit against an in-process fake FillingService (grpc.server)."""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import tempfile
import threading
import time
import unittest
from concurrent import futures

import grpc
from google.protobuf import json_format

import segfill_client as sf
from segfill.v1 import result_pb2, scene_pb2, service_pb2, service_pb2_grpc

SOURCE_DIR = os.environ.get("SEGFILL_SOURCE_DIR") or os.path.normpath(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", ".."))


class InstalledTest(unittest.TestCase):
    def test_imported_from_the_installation_not_the_sources(self):
        src = os.path.realpath(os.path.join(SOURCE_DIR, "client", "python"))
        for module in (sf, service_pb2):
            path = os.path.realpath(module.__file__)
            self.assertFalse(path.startswith(src + os.sep), path)
            self.assertIn("-packages", path)
        self.assertFalse(any(os.path.realpath(p) == src for p in sys.path if p))

    def test_typed_and_versioned(self):
        pkg = os.path.dirname(sf.__file__)
        self.assertTrue(os.path.exists(os.path.join(pkg, "py.typed")))
        v1 = os.path.dirname(service_pb2.__file__)
        self.assertTrue(os.path.exists(os.path.join(v1, "service_pb2.pyi")))
        self.assertEqual(sf.CLIENT_VERSION, "segfill-client (python) " + sf.__version__)
        from importlib.metadata import version

        self.assertEqual(version("segfill-client"), sf.__version__)

    def test_client_info(self):
        info = sf.client_info()
        self.assertTrue(info.version.startswith("segfill-client (python) "))
        self.assertIn(os.path.basename(sys.argv[0]), info.command_line)
        self.assertTrue(info.host)
        self.assertTrue(info.os_user)


def _result_proto(job_id=7, counts=(3, 40, 51), low=(True, False, False)):
    seg = result_pb2.Segregation(x_sections=9, z_sections=8, x_min=0, x_max=0.3, z_bottom=0,
                                 z_top=0.1, normalization="row", min_class_count=30)
    for k, (n, flag) in enumerate(zip(counts, low)):
        c = seg.classes.add(d_low=0.004 * k, d_high=0.004 * (k + 1), count=n, rows_used=8,
                            low_count=flag)
        if n:
            c.segregation_index = 10.0 * (k + 1) + 0.5
    seg.percolation.add(i=2, j=1, first=1, last=7, a=0.125, points=7, low_count=True)
    seg.percolation.add(i=3, j=2, first=7, last=9, points=1, reason="fewer than two positions")
    summary = result_pb2.RunSummary(particles=2 ** 40, steps=123456789012, simulated_time=1.5,
                                    wall_time=2.25, end_reason="at_rest")
    return service_pb2.Result(job_id=job_id, segregation=seg, summary=summary,
                              bed_sha256="ab" * 32, bed_file="jobs/7/bed.csv", bed_particles=94)


def _job(job_id=7, state="completed", **kw):
    pb = service_pb2.Job(id=job_id, name="j%d" % job_id,
                         state=service_pb2.JobState.Value("JOB_STATE_" + state.upper()), **kw)
    return sf.Job.from_proto(pb)


class DataTest(unittest.TestCase):
    def test_plain_numbers_and_words(self):
        info = service_pb2.ServerInfo(version="x", workers=2, queued=2 ** 40,
                                      limits=service_pb2.Limits(max_particles=5 * 10 ** 9))
        d = sf.plain(info)
        self.assertEqual(d["queued"], 2 ** 40)
        self.assertIsInstance(d["limits"]["max_particles"], int)
        job = sf.plain(service_pb2.Job(id=3, state=service_pb2.JOB_STATE_COMPLETED, labels={"a": "b"}))
        self.assertEqual(job["state"], "completed")
        self.assertEqual(job["id"], 3)
        self.assertEqual(job["labels"], {"a": "b"})
        self.assertIsNone(job["error"])
        cls = sf.plain(result_pb2.SizeClass(count=4))
        self.assertIsNone(cls["segregation_index"])

    def test_key_names(self):
        self.assertEqual(sf.segregation_key(5), "I_seg_5")
        self.assertEqual(sf.percolation_key(2, 1, 1, 7), "a_2_1[1-7]")
        self.assertEqual(sf.count_key(1), "n_1")

    def test_job_from_proto(self):
        pb = service_pb2.Job(
            id=2 ** 40, state=service_pb2.JOB_STATE_FAILED, submitted_at_ms=1700000000123,
            result_job_id=5, note="n", client=service_pb2.ClientInfo(version="v", os_user="u"),
            provenance=service_pb2.Provenance(engine_commit="abc", parent_job_id=4),
            error=result_pb2.RunError(code="diverged", message="m", step=2 ** 33, particle=-1))
        j = sf.Job.from_proto(pb)
        self.assertEqual(j.id, 2 ** 40)
        self.assertEqual(j.state, "failed")
        self.assertTrue(j.done)
        self.assertFalse(j.ok)
        self.assertEqual(j.submitted_at_ms, 1700000000123)
        self.assertEqual(j.run_job_id, 5)
        self.assertEqual(j.client.os_user, "u")
        self.assertEqual(j.provenance.parent_job_id, 4)
        self.assertEqual(j.error, sf.JobError("diverged", "m", 2 ** 33, -1, ""))

    def test_result(self):
        r = sf.JobResult.from_proto(_job(), _result_proto())
        self.assertEqual(r.i_seg, {"I_seg_1": 10.5, "I_seg_2": 20.5, "I_seg_3": 30.5})
        self.assertEqual(r.a, {"a_2_1[1-7]": 0.125, "a_3_2[7-9]": None})
        self.assertEqual(r.counts, {"n_1": 3, "n_2": 40, "n_3": 51})
        self.assertEqual(r.low_count_classes, [1])
        self.assertEqual(r.summary["particles"], 2 ** 40)
        self.assertEqual(r.summary["steps"], 123456789012)
        self.assertEqual(r.summary["end_reason"], "at_rest")
        self.assertEqual(r.min_class_count, 30)
        self.assertEqual(list(r.values())[:3], ["I_seg_1", "I_seg_2", "I_seg_3"])
        d = r.as_dict()
        self.assertEqual(d["state"], "completed")
        json.dumps(d)  # plain data

    def test_to_dataframe(self):
        ok = sf.JobResult.from_proto(_job(1), _result_proto(1))
        ok.job.overrides = {"chute.feed_velocity": 0.3}
        ok.job.labels = {"material": "glass"}
        other = sf.JobResult.from_proto(_job(2), _result_proto(2, counts=(0, 12, 80),
                                                                 low=(True, True, False)))
        failed = sf.JobResult(job=_job(3, "failed"))
        df = sf.to_dataframe([ok, other, failed])
        self.assertEqual(len(df), 3)
        cols = list(df.columns)
        for c in ("I_seg_1", "I_seg_2", "I_seg_3", "a_2_1[1-7]", "a_3_2[7-9]", "n_1", "n_2", "n_3",
                  "low_count_1", "chute.feed_velocity", "label.material", "job_id", "state"):
            self.assertIn(c, cols)
        self.assertLess(cols.index("I_seg_3"), cols.index("a_2_1[1-7]"))
        self.assertLess(cols.index("a_3_2[7-9]"), cols.index("n_1"))
        self.assertEqual(str(df["I_seg_1"].dtype), "float64")
        self.assertEqual(str(df["a_2_1[1-7]"].dtype), "float64")
        self.assertEqual(str(df["n_1"].dtype), "Int64")
        self.assertEqual(str(df["job_id"].dtype), "Int64")
        self.assertEqual(str(df["low_count_1"].dtype), "boolean")
        self.assertEqual(list(df["state"]), ["completed", "completed", "failed"])
        self.assertEqual(df["particles"][0], 2 ** 40)
        self.assertTrue(math.isnan(df["I_seg_1"][1]))  # an empty class
        self.assertTrue(math.isnan(df["a_3_2[7-9]"][0]))  # no fit
        self.assertTrue(df["I_seg_2"].isna()[2])  # no result
        self.assertEqual(df["error_code"][2], "failed")
        self.assertEqual(list(df["low_count_2"][:2]), [False, True])
        # Jobs give their metadata
        jobs = sf.to_dataframe([_job(4), _job(5, "running")])
        self.assertEqual(list(jobs["state"]), ["completed", "running"])

    def test_summarize(self):
        rows = []
        values = {"a": [10.0, 12.0, 17.0], "b": [5.0, 7.0]}
        for group, vs in values.items():
            for n, v in enumerate(vs):
                p = _result_proto()
                p.segregation.classes[1].segregation_index = v
                r = sf.JobResult.from_proto(_job(len(rows) + 1), p)
                r.job.labels = {"g": group}
                rows.append(r)
        table = sf.summarize(sf.to_dataframe(rows), by=["label.g"])
        for group, vs in values.items():
            mean = sum(vs) / len(vs)
            sd = math.sqrt(sum((v - mean) ** 2 for v in vs) / (len(vs) - 1))
            self.assertAlmostEqual(table.loc[group, ("I_seg_2", "mean")], mean)
            self.assertAlmostEqual(table.loc[group, ("I_seg_2", "std")], sd)
            self.assertEqual(table.loc[group, ("I_seg_2", "count")], len(vs))
            self.assertEqual(table.loc[group, ("jobs", "count")], len(vs))
            self.assertEqual(table.loc[group, ("low_count_1", "sum")], len(vs))
        # a_3_2 never had a fit: count 0
        self.assertEqual(table.loc["a", ("a_3_2[7-9]", "count")], 0)
        everything = sf.summarize(sf.to_dataframe(rows))
        self.assertEqual(everything.loc["all", ("jobs", "count")], 5)

    def test_format_table(self):
        r = sf.JobResult.from_proto(_job(), _result_proto())
        text = sf.format_table([r], [("job", "job_id"), ("state", "state"), ("I2", "I_seg_2"),
                                     ("a", "a_3_2[7-9]")])
        self.assertIn("completed", text)
        self.assertIn("20.5", text)
        self.assertTrue(text.splitlines()[-1].rstrip().endswith("-"))


class FakeService(service_pb2_grpc.FillingServiceServicer):
    """Jobs that progress on a timer; artifacts from memory."""

    def __init__(self):
        self.jobs = {}
        self.files = {}  # job id -> {path: bytes}
        self.corrupt = set()  # (job id, path) served with a bad byte
        self.submitted = []
        self.lock = threading.Lock()
        self.watch_calls = 0

    def add_job(self, job_id, seconds, files=None, scene=None):
        self.jobs[job_id] = {"end": time.monotonic() + seconds, "seconds": seconds,
                             "labels": {}, "note": "", "state": None}
        self.files[job_id] = dict(files or {})
        if scene is not None:
            self.files[job_id]["scene.json"] = json_format.MessageToJson(scene).encode()

    def _state(self, job_id):
        j = self.jobs[job_id]
        if j["state"]:
            return j["state"], 1.0
        left = j["end"] - time.monotonic()
        if left <= 0:
            return service_pb2.JOB_STATE_COMPLETED, 1.0
        return service_pb2.JOB_STATE_RUNNING, 1.0 - left / max(j["seconds"], 1e-9)

    def _job(self, job_id):
        state, fraction = self._state(job_id)
        j = self.jobs[job_id]
        return service_pb2.Job(id=job_id, state=state, labels=j["labels"], note=j["note"],
                               name="fake", progress=service_pb2.JobProgress(
                                   job_id=job_id, state=state, fraction=fraction))

    def _check(self, job_id, context):
        if job_id not in self.jobs:
            context.abort(grpc.StatusCode.NOT_FOUND, "no job %d" % job_id)

    def GetServerInfo(self, request, context):
        return service_pb2.ServerInfo(version="fake", workers=1)

    def GetJob(self, request, context):
        self._check(request.job_id, context)
        return self._job(request.job_id)

    def WatchJob(self, request, context):
        self._check(request.job_id, context)
        with self.lock:
            self.watch_calls += 1
        while context.is_active():
            job = self._job(request.job_id)
            yield job.progress
            if job.state == service_pb2.JOB_STATE_COMPLETED:
                return
            time.sleep(0.05)

    def GetResult(self, request, context):
        self._check(request.job_id, context)
        return _result_proto(request.job_id)

    def ListJobs(self, request, context):
        return service_pb2.ListJobsResponse(jobs=[self._job(k) for k in sorted(self.jobs, reverse=True)])

    def SubmitJobs(self, request, context):
        out = service_pb2.SubmitJobsResponse()
        for r in request.jobs:
            with self.lock:
                job_id = max(self.jobs, default=0) + 1
                self.submitted.append(r)
                self.add_job(job_id, 0.2)
                self.jobs[job_id]["labels"] = dict(r.labels)
            out.jobs.add(job=self._job(job_id))
        return out

    def UpdateJob(self, request, context):
        self._check(request.job_id, context)
        j = self.jobs[request.job_id]
        j["labels"].update(request.set_labels)
        for k in request.remove_labels:
            j["labels"].pop(k, None)
        if request.HasField("note"):
            j["note"] = request.note
        return self._job(request.job_id)

    def _artifact(self, job_id, path):
        data = self.files[job_id][path]
        kind = "scene" if path == "scene.json" else "bed" if path == "bed.csv" else "snapshot"
        return service_pb2.Artifact(path=path, kind=kind, size_bytes=len(data),
                                    sha256=hashlib.sha256(data).hexdigest(),
                                    content_type="text/plain")

    def ListArtifacts(self, request, context):
        self._check(request.job_id, context)
        return service_pb2.ListArtifactsResponse(
            job_id=request.job_id, run_job_id=request.job_id,
            artifacts=[self._artifact(request.job_id, p) for p in sorted(self.files[request.job_id])])

    def FetchArtifact(self, request, context):
        self._check(request.job_id, context)
        if request.path not in self.files[request.job_id]:
            context.abort(grpc.StatusCode.NOT_FOUND, "no file %s" % request.path)
        data = self.files[request.job_id][request.path]
        if (request.job_id, request.path) in self.corrupt:
            data = data[:-1] + bytes([data[-1] ^ 1])
        chunk = 1000
        for off in range(0, max(len(data), 1), chunk):
            msg = service_pb2.ArtifactChunk(offset=off, data=data[off:off + chunk])
            if off == 0:
                msg.artifact.CopyFrom(self._artifact(request.job_id, request.path))
            yield msg


class FakeServerTest(unittest.TestCase):
    def setUp(self):
        self.service = FakeService()
        self.server = grpc.server(futures.ThreadPoolExecutor(max_workers=32))
        service_pb2_grpc.add_FillingServiceServicer_to_server(self.service, self.server)
        port = self.server.add_insecure_port("127.0.0.1:0")
        self.server.start()
        self.client = sf.connect("127.0.0.1:%d" % port, timeout=10)
        self.tmp = tempfile.mkdtemp(prefix="segfill-pkg-")

    def tearDown(self):
        self.client.close()
        self.server.stop(0)
        import shutil

        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_wait_streams_progress(self):
        for k, s in ((1, 0.3), (2, 0.6), (3, 0.9)):
            self.service.add_job(k, s)
        jobs = [self.client.get(k) for k in (1, 2, 3)]
        seen = []
        t0 = time.monotonic()
        done = self.client.wait_all(jobs, progress=seen.append, timeout=20)
        self.assertLess(time.monotonic() - t0, 5)
        self.assertEqual([j.state for j in done], ["completed"] * 3)
        self.assertEqual(self.service.watch_calls, 3)  # one stream per job, no polling
        fractions = [p.progress.fraction for p in seen if p.progress and p.job.id == 3]
        self.assertGreater(len(fractions), 3)
        self.assertEqual(fractions, sorted(fractions))
        self.assertEqual(seen[-1].done, 3)
        self.assertAlmostEqual(seen[-1].fraction, 1.0)
        self.assertIsInstance(seen[-1], sf.WaitProgress)

    def test_progress_line(self):
        import io

        self.service.add_job(1, 0.2)
        out = io.StringIO()
        self.client.wait_all([self.client.get(1)],
                             progress=lambda p: sf.print_progress(p, out), timeout=20)
        lines = out.getvalue().splitlines()
        self.assertTrue(lines)
        self.assertIn("1/1 done (1 completed", lines[-1])
        self.assertTrue(lines[-1].endswith("100 %"), lines[-1])

    def test_wait_first_and_timeout(self):
        self.service.add_job(1, 0.2)
        self.service.add_job(2, 60)
        jobs = [self.client.get(1), self.client.get(2)]
        done, pending = self.client.wait(jobs, return_when=sf.FIRST_COMPLETED, timeout=20)
        self.assertEqual([j.id for j in done], [1])
        t0 = time.monotonic()
        done, pending = self.client.wait([jobs[1]], timeout=0.3)
        self.assertLess(time.monotonic() - t0, 3)
        self.assertEqual(pending, [jobs[1]])
        with self.assertRaises(TimeoutError):
            self.client.wait_all([jobs[1]], timeout=0.2)

    def test_more_jobs_than_streams(self):
        self.client.max_streams = 2
        self.client.poll_interval = 0.1
        for k in range(1, 7):
            self.service.add_job(k, 0.1 * k)
        jobs = [self.client.get(k) for k in range(1, 7)]
        done = self.client.wait_all(jobs, timeout=20)
        self.assertEqual(len(done), 6)

    def test_results_of_list_jobs(self):
        for k in (1, 2):
            self.service.add_job(k, 0)
        listed = self.client.list_jobs(states=["completed"])
        self.assertEqual([j.id for j in listed], [2, 1])
        self.assertIsInstance(listed[0].id, int)
        rows = self.client.results(listed)
        self.assertEqual([r.job_id for r in rows], [2, 1])
        self.assertEqual(rows[0].i_seg["I_seg_2"], 20.5)
        self.assertEqual(len(self.client.results([1, 2])), 2)  # ids too

    def test_fetch_checks_and_renames(self):
        bed = b"x,y,z\n" + b"0.1,0.2,0.3\n" * 500
        self.service.add_job(1, 0, files={"bed.csv": bed, "snapshots/s_0001.vtp": b"<VTKFile/>"})
        arts = self.client.artifacts(1)
        self.assertEqual([a.path for a in arts], ["bed.csv", "snapshots/s_0001.vtp"])
        self.assertEqual(arts[0].size_bytes, len(bed))
        out = os.path.join(self.tmp, "out")
        paths = self.client.fetch(1, out)
        self.assertEqual(paths, [os.path.join(out, "bed.csv"),
                                 os.path.join(out, "snapshots", "s_0001.vtp")])
        with open(paths[0], "rb") as f:
            self.assertEqual(f.read(), bed)
        self.assertEqual(sorted(os.listdir(out)), ["bed.csv", "snapshots"])
        # a corrupted transfer: an error, and nothing left behind
        self.service.corrupt.add((1, "bed.csv"))
        out2 = os.path.join(self.tmp, "out2")
        with self.assertRaises(sf.ArtifactError) as cm:
            self.client.fetch(1, out2, paths=["bed.csv"])
        self.assertIn("SHA-256", str(cm.exception))
        self.assertEqual(os.listdir(out2), [])
        with self.assertRaises(sf.SegfillError) as cm:
            self.client.fetch(1, out2, paths=["nope.csv"])
        self.assertEqual(cm.exception.code, "NOT_FOUND")
        with self.assertRaises(ValueError):
            self.client.fetch(1, out2, paths=["../escape"])

    def test_label_and_note(self):
        self.service.add_job(1, 0)
        j = self.client.label(1, set={"project": "thesis", "n": 3}, note="first try")
        self.assertEqual(j.labels, {"project": "thesis", "n": "3"})
        self.assertEqual(j.note, "first try")
        j = self.client.label(j, remove=["n"])
        self.assertEqual(j.labels, {"project": "thesis"})
        self.assertEqual(j.note, "first try")  # unchanged without note=
        self.assertEqual(self.client.label(j, note="").note, "")

    def test_resubmit_applies_changes(self):
        with open(os.path.join(SOURCE_DIR, "scenes", "demo-glass-beads.json")) as f:
            scene = json_format.Parse(f.read(), scene_pb2.Scene())
        self.service.add_job(1, 0, scene=scene)
        self.service.jobs[1]["labels"] = {"study": "s"}
        new = self.client.resubmit(1, {"chute.feed_velocity": 0.77, "materials[0].alpha": 1e-5})
        self.assertEqual(new.id, 2)
        sent = self.service.submitted[-1]
        self.assertAlmostEqual(sent.scene.chute.feed_velocity, 0.77)
        self.assertAlmostEqual(sent.scene.materials[0].alpha, 1e-5)
        self.assertEqual(sent.scene.materials[1:], scene.materials[1:])
        self.assertEqual(dict(sent.labels), {"study": "s"})
        self.assertTrue(sent.client.version.startswith("segfill-client (python) "))
        with self.assertRaises(sf.SceneError):
            self.client.resubmit(1, {"chute.feed_velocty": 1})


if __name__ == "__main__":
    unittest.main()
