"""A remote user's workflow with the installed client against the real
segfilld on loopback: the client works in its own folder and never reads the
daemon's data folder. Streaming progress, artifacts (the bed against the
result's SHA-256, the VTK with an XML parser), DataFrames of
results(list_jobs(...)), labels and notes, submissions as records, resubmit."""

from __future__ import annotations

import csv
import hashlib
import math
import os
import shutil
import statistics
import sys
import tempfile
import xml.etree.ElementTree as ET

import harness
import segfill_client as sf


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 16), b""):
            h.update(block)
    return h.hexdigest()


class RemoteTest(harness.DaemonTestCase):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.out = tempfile.mkdtemp(prefix="segfill-remote-client-")  # not under the daemon's dir

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)
        super().tearDownClass()

    def scene(self, seed, **output):
        s = harness.small_scene(0.3, seed=seed)
        if output:
            s["output"] = output
        return s

    def test_stream_fetch_bed_and_vtk(self):
        job = self.client.submit(self.scene(901, write_vtk=True), name="remote-bed",
                                 labels={"case": "fetch"})
        seen = []
        (done,) = self.client.wait_all([job], progress=seen.append, timeout=120)
        self.assertEqual(done.state, "completed")
        messages = [p.progress for p in seen if p.progress is not None]
        self.assertTrue(messages, "no progress message streamed")
        self.assertEqual(messages[-1].state, "completed")
        self.assertTrue(all(m.job_id == job.id for m in messages))
        self.assertTrue(all(m.phase in ("", "queued", "feeding", "settling", "finished")
                            for m in messages), [m.phase for m in messages])
        result = self.client.result(job)
        self.assertTrue(result.ok)

        arts = {a.path: a for a in self.client.artifacts(job)}
        beds = [a for a in arts.values() if a.kind == "bed"]
        self.assertEqual(len(beds), 1, sorted(arts))
        self.assertEqual(beds[0].sha256, result.bed_sha256)
        self.assertIn("scene", {a.kind for a in arts.values()})
        out = os.path.join(self.out, "bed-%d" % job.id)
        paths = self.client.fetch(job, out)
        self.assertEqual(sorted(os.path.relpath(p, out).replace(os.sep, "/") for p in paths),
                         sorted(arts))
        bed = os.path.join(out, *beds[0].path.split("/"))
        self.assertEqual(sha256_of(bed), result.bed_sha256)
        with open(bed, newline="") as f:
            rows = list(csv.reader(f))
        self.assertEqual(len(rows) - 1, result.bed_particles)  # a header, a row per particle
        leftovers = [n for _, _, files in os.walk(out) for n in files if n.endswith(".part")]
        self.assertEqual(leftovers, [])
        for a in arts.values():
            self.assertEqual(os.path.getsize(os.path.join(out, *a.path.split("/"))), a.size_bytes)
        # the final bed as VTK: XML, one point per particle
        vtk = [a for a in arts.values() if a.kind == "vtk"]
        self.assertEqual(len(vtk), 1, sorted(arts))
        root = ET.parse(os.path.join(out, *vtk[0].path.split("/"))).getroot()
        self.assertEqual(root.tag, "VTKFile")
        piece = root.find(".//Piece")
        self.assertIsNotNone(piece)
        self.assertEqual(int(piece.get("NumberOfPoints")), result.bed_particles)
        # fetching only some files
        only = self.client.fetch(job, os.path.join(self.out, "only-%d" % job.id),
                                 paths=[beds[0].path])
        self.assertEqual(len(only), 1)
        self.assertEqual(self.client.fetch_bytes(job, beds[0].path), open(bed, "rb").read())

    def test_results_of_list_jobs_as_dataframe(self):
        tag = {"study": "remote-frame"}
        jobs = self.client.submit_many(harness.small_scene(0.3), overrides=[
            {"numerics.seed": 910 + k} for k in range(3)], labels=tag)
        self.client.wait_all(jobs, timeout=120)
        listed = self.client.list_jobs(labels=tag)
        self.assertEqual(sorted(j.id for j in listed), sorted(j.id for j in jobs))
        self.assertTrue(all(isinstance(j.id, int) for j in listed))
        results = self.client.results(listed)
        self.assertTrue(all(r.ok for r in results), results)
        df = sf.to_dataframe(results)
        self.assertEqual(len(df), 3)
        k_max = len(results[0].classes)
        i_seg = ["I_seg_%d" % k for k in range(1, k_max + 1)]
        counts = ["n_%d" % k for k in range(1, k_max + 1)]
        perc = [p.key for p in results[0].percolation]
        self.assertTrue(perc)
        for key in perc:
            self.assertRegex(key, r"^a_\d+_\d+\[\d+-\d+\]$")
        for c in i_seg + perc + counts + ["low_count_1", "job_id", "state", "label.study"]:
            self.assertIn(c, df.columns)
        for c in i_seg + perc:
            self.assertEqual(str(df[c].dtype), "float64", c)
        for c in counts + ["job_id", "bed_particles", "particles"]:
            self.assertEqual(str(df[c].dtype), "Int64", c)
        self.assertEqual(str(df["low_count_1"].dtype), "boolean")
        self.assertEqual(set(df["state"]), {"completed"})
        self.assertEqual(list(df[counts].sum(axis=1)), list(df["bed_particles"]))
        # 24 particles in two classes: every class is below the minimum
        flagged = [r.low_count_classes for r in results]
        self.assertTrue(results[0].min_class_count > 0)
        for r, flags in zip(results, flagged):
            self.assertEqual(flags, [c.k for c in r.classes if c.count < r.min_class_count])
        # mean and standard deviation per group, against numbers computed here
        table = sf.summarize(df, by=["label.study"])
        for c in i_seg:
            values = [r.i_seg[c] for r in results if r.i_seg[c] is not None]
            if len(values) < 2:
                continue
            self.assertAlmostEqual(table.loc["remote-frame", (c, "mean")], statistics.mean(values))
            self.assertAlmostEqual(table.loc["remote-frame", (c, "std")], statistics.stdev(values))
            self.assertEqual(table.loc["remote-frame", (c, "count")], len(values))
        by_server = self.client.table(labels=tag, by=["label.study"])
        self.assertEqual(by_server.loc["remote-frame", ("jobs", "count")], 3)

    def test_label_and_note_round_trip(self):
        job = self.client.submit(self.scene(920), labels={"draft": "yes", "project": "a"})
        self.client.wait_all([job], timeout=120)
        j = self.client.label(job.id, set={"project": "thesis", "reviewer": "kim"},
                              remove=["draft"], note="reference run, 24 particles")
        self.assertEqual(j.labels, {"project": "thesis", "reviewer": "kim"})
        self.assertEqual(j.note, "reference run, 24 particles")
        again = self.client.get(job.id)
        self.assertEqual(again.labels, j.labels)
        self.assertEqual(again.note, j.note)
        self.assertIn(job.id, [x.id for x in self.client.list_jobs(labels={"reviewer": "kim"})])
        self.assertNotIn(job.id, [x.id for x in self.client.list_jobs(labels={"draft": "yes"})])
        self.assertEqual(self.client.label(job.id, set={"x": "1"}).note, j.note)  # kept
        self.assertEqual(self.client.label(job.id, note="").note, "")
        with self.assertRaises(sf.SegfillError) as cm:
            self.client.label(10 ** 9, set={"a": "b"})
        self.assertEqual(cm.exception.code, "NOT_FOUND")

    def test_submission_records_client_and_cache_hit_keeps_labels(self):
        first = self.client.submit(self.scene(930), name="first", labels={"who": "a"})
        self.client.wait_all([first], timeout=120)
        self.assertEqual(first.client.version, sf.CLIENT_VERSION)
        self.assertEqual(first.client.command_line, sf.client_info().command_line)
        self.assertTrue(first.client.host)
        self.assertTrue(first.client.os_user)
        self.assertTrue(first.provenance.engine_version)
        # the same scene again, other labels: a record of its own, the shared result
        hit = self.client.submit(self.scene(930), name="second", labels={"who": "b"})
        self.assertTrue(hit.cached)
        self.assertNotEqual(hit.id, first.id)
        self.assertEqual(hit.result_job_id, first.id)
        self.assertEqual(hit.labels, {"who": "b"})
        self.assertEqual([j.id for j in self.client.list_jobs(labels={"who": "b"})], [hit.id])
        (r_hit, r_first) = self.client.results([hit, first], timeout=60)
        self.assertTrue(r_hit.ok)
        self.assertTrue(r_hit.cached)
        self.assertEqual(r_hit.bed_sha256, r_first.bed_sha256)
        self.assertEqual(r_hit.run_job_id, first.id)
        self.assertEqual({a.path for a in self.client.artifacts(hit)},
                         {a.path for a in self.client.artifacts(first)})

    def test_resubmit_with_a_change(self):
        job = self.client.submit(self.scene(940), name="base", labels={"series": "r"})
        self.client.wait_all([job], timeout=120)
        scene = self.client.scene(job)
        self.assertAlmostEqual(scene.numerics.end.max_time, 0.3)
        new = self.client.resubmit(job, {"numerics.end.max_time": 0.25,
                                         "materials[0].density": 2600})
        self.assertNotEqual(new.id, job.id)
        self.assertFalse(new.cached)
        self.assertEqual(new.labels, {"series": "r"})
        self.assertEqual(new.name, "base")
        (r,) = self.client.results([new], timeout=120)
        self.assertTrue(r.ok, r)
        changed = self.client.scene(new)
        self.assertAlmostEqual(changed.numerics.end.max_time, 0.25)
        self.assertAlmostEqual(changed.materials[0].density, 2600)
        self.assertEqual(len(changed.particles), len(scene.particles))
        self.assertTrue(math.isclose(r.summary["simulated_time"], 0.25, rel_tol=0.05)
                        or r.summary["end_reason"] == "at_rest", r.summary)
        with self.assertRaises(sf.SceneError):
            self.client.resubmit(job, {"numerics.end.max_tme": 1})

    def test_fetch_unknown(self):
        job = self.client.submit(self.scene(950))
        self.client.wait_all([job], timeout=120)
        with self.assertRaises(sf.SegfillError) as cm:
            self.client.fetch(job, os.path.join(self.out, "x"), paths=["no-such-file.csv"])
        self.assertEqual(cm.exception.code, "NOT_FOUND")
        with self.assertRaises(sf.SegfillError) as cm:
            self.client.artifacts(10 ** 9)
        self.assertEqual(cm.exception.code, "NOT_FOUND")


if __name__ == "__main__":
    sys.exit(__import__("unittest").main())
