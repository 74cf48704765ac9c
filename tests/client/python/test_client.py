"""The Python client against a real segfilld (loopback, no credentials)."""

import os
import subprocess
import sys
import time
import unittest

import harness
import segfill_client as sf


class ClientTest(harness.DaemonTestCase):
    def test_server_info(self):
        info = self.client.server_info()
        self.assertEqual(info["workers"], 2)
        self.assertTrue(info["engine_version"])
        self.assertEqual(self.client.info["version"], info["version"])

    def test_submit_one_and_result(self):
        job = self.client.submit(harness.small_scene(0.3, seed=11), name="one", labels={"k": "v"})
        self.assertIsNotNone(job.id)
        self.assertEqual(job.labels, {"k": "v"})
        (row,) = self.client.results([job], timeout=60)
        self.assertTrue(row.ok, row)
        self.assertEqual(row.state, "completed")
        self.assertIsNone(row.error)
        self.assertEqual(row.job_id, job.id)
        self.assertEqual(row.bed_particles, 24)
        self.assertEqual(len(row.bed_sha256), 64)
        self.assertEqual(list(row.i_seg), ["I_seg_%d" % k for k in range(1, len(row.classes) + 1)])
        self.assertIn(row.summary["end_reason"], ("at_rest", "max_time"))
        # numbers as numbers
        self.assertIsInstance(row.summary["particles"], int)
        self.assertIsInstance(row.classes[0].count, int)
        self.assertEqual(sum(row.counts.values()), 24)
        # the identical scene again: served from the cache
        again = self.client.submit(harness.small_scene(0.3, seed=11))
        self.assertTrue(again.cached)
        self.assertEqual(again.run_job_id, job.id)  # its own record, the same run

    def test_many_in_submission_order_with_failures_as_data(self):
        base = harness.small_scene(0.2)
        overrides = [{"numerics.seed": 100 + k} for k in range(4)]
        scenes = [base] * 4 + [harness.failing_scene(), harness.small_scene(0.2, seed=1)]
        ovs = overrides + [{}, {"materials[0].density": -1}]
        jobs = self.client.submit_many(scenes, overrides=ovs, invalid="record")
        self.assertEqual([j.index for j in jobs], list(range(6)))
        self.assertEqual(jobs[5].state, "invalid")
        self.assertIsNone(jobs[5].id)
        self.assertEqual(jobs[5].error.violations[0].field, "scene.materials[0].density")
        self.assertEqual(jobs[0].labels, {"numerics.seed": "100"})  # labelled by overrides
        seen = []
        rows = self.client.results(jobs, progress=seen.append, timeout=90)
        self.assertEqual([r.index for r in rows], list(range(6)))
        self.assertEqual([r.overrides for r in rows], ovs)
        for r in rows[:4]:
            self.assertTrue(r.ok, r)
        self.assertEqual(rows[4].state, "failed")
        self.assertFalse(rows[4].ok)
        self.assertTrue(rows[4].error.code)
        self.assertTrue(rows[4].error.message)
        self.assertEqual(rows[5].state, "invalid")
        self.assertEqual(rows[5].error.code, "invalid_scene")
        # progress: counts per state, ending with everything done
        self.assertTrue(seen)
        self.assertEqual(seen[-1].done, 6)
        self.assertEqual(seen[-1].completed, 4)
        self.assertEqual(seen[-1].failed, 1)
        self.assertEqual(seen[-1].invalid, 1)
        self.assertAlmostEqual(seen[-1].fraction, 1.0)

    def test_invalid_raises_with_every_violation(self):
        bad = harness.small_scene(0.2)
        with self.assertRaises(sf.SegfillError) as cm:
            self.client.submit_many([bad, bad], overrides=[{}, {"materials[0].density": -1,
                                                                "container.width": -2}])
        e = cm.exception
        self.assertEqual(e.code, "INVALID_ARGUMENT")
        fields = sorted(v.field for v in e.violations)
        self.assertTrue(any(f.startswith("jobs[1].scene.materials[0].density") for f in fields), fields)
        self.assertTrue(any("container.width" in f for f in fields), fields)
        # all or none: nothing was queued by that call
        with self.assertRaises(sf.SceneError):
            self.client.submit(bad, overrides={"chute.no_such_field": 1})

    def test_wait_any_and_cancel(self):
        long_job = self.client.submit(harness.small_scene(1000, never_rest=True, seed=21))
        short = self.client.submit(harness.small_scene(0.2, seed=22))
        done, pending = self.client.wait([long_job, short], return_when=sf.FIRST_COMPLETED, timeout=60)
        self.assertEqual([j.id for j in done], [short.id])
        self.assertEqual([j.id for j in pending], [long_job.id])
        # timeout: returns, does not raise
        t0 = time.monotonic()
        done, pending = self.client.wait([long_job], timeout=0.5)
        self.assertLess(time.monotonic() - t0, 10)
        self.assertEqual(pending, [long_job])
        self.client.cancel(long_job)
        self.assertEqual(long_job.state, "cancelled")
        (row,) = self.client.results([long_job])
        self.assertFalse(row.ok)
        self.assertEqual(row.error.code, "cancelled")
        listed = self.client.list_jobs(states=["cancelled"])
        self.assertIn(long_job.id, [j.id for j in listed])

    def test_as_completed(self):
        jobs = self.client.submit_many(harness.small_scene(0.2), overrides=[
            {"numerics.seed": 300 + k} for k in range(3)])
        ids = sorted(j.id for j in self.client.as_completed(jobs, timeout=90))
        self.assertEqual(ids, sorted(j.id for j in jobs))

    def test_watch_streams_until_the_end(self):
        job = self.client.submit(harness.small_scene(0.3, seed=31))
        messages = list(self.client.watch(job, timeout=120))
        self.assertTrue(messages)
        self.assertEqual(messages[-1].state, "completed")
        self.assertIsInstance(messages[-1].step, int)
        fractions = [m.fraction for m in messages]
        self.assertTrue(all(0.0 <= f <= 1.0 for f in fractions), fractions)

    def test_results_of_list_jobs(self):
        jobs = self.client.submit_many(harness.small_scene(0.2), overrides=[
            {"numerics.seed": 700 + k} for k in range(2)], labels={"set": "list-results"})
        self.client.wait_all(jobs, timeout=90)
        listed = self.client.list_jobs(labels={"set": "list-results"})
        rows = self.client.results(listed)
        self.assertEqual(sorted(r.job_id for r in rows), sorted(j.id for j in jobs))
        self.assertTrue(all(r.ok for r in rows))
        df = sf.to_dataframe(rows)
        self.assertEqual(list(df["job_id"]), [j.id for j in listed])
        self.assertIn("I_seg_1", df.columns)

    def test_unreachable_server(self):
        with self.assertRaises(sf.SegfillError) as cm:
            sf.connect("127.0.0.1:1", timeout=5)
        self.assertEqual(cm.exception.code, "UNAVAILABLE")


class ExamplesTest(harness.DaemonTestCase):
    """The examples, on their --quick scenes with the fewest points."""

    def run_example(self, *args):
        path = os.path.join(harness.SOURCE_DIR, "client", "python", "examples", args[0])
        # --quick, and a shorter chute still: about 90 particles a run
        r = subprocess.run([sys.executable, path, "--server", self.daemon.address, "--quick",
                            "--set", "chute.height=0.08", "--set", "numerics.end.max_time=1.5",
                            "--quiet"] + list(args[1:]), capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return r.stdout

    def test_examples(self):
        png = os.path.join(self.tmp, "factorial.png")
        out = self.run_example("full_factorial.py", "--materials", "glass_beads", "alumina",
                               "--velocities", "0.5", "--plot", png)
        self.assertIn("I_seg_5", out)
        self.assertEqual(out.count("completed"), 2, out)
        self.assertGreater(os.path.getsize(png), 10000)
        out = self.run_example("latin_hypercube.py", "-n", "2")
        self.assertEqual(out.count("completed"), 2, out)
        out = self.run_example("optuna_alpha.py", "--trials", "2", "--target", "20")
        self.assertIn("best: alpha", out)


if __name__ == "__main__":
    unittest.main()
