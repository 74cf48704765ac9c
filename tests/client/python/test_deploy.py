"""deploy/: the systemd units, the example config, TLS + tokens made by
make-lab-credentials.sh over loopback, and backup then restore."""

import os
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

import harness
import segfill_client as sf

DEPLOY = os.path.join(harness.SOURCE_DIR, "deploy")


def run(args, **kw):
    return subprocess.run(args, capture_output=True, text=True, timeout=kw.pop("timeout", 120), **kw)


class DeployTestCase(unittest.TestCase):
    def setUp(self):
        if not harness.SEGFILLD:
            self.skipTest("no segfilld binary (set SEGFILLD)")
        self.tmp = tempfile.mkdtemp(prefix="segfill-deploy-")
        self.daemons = []

    def tearDown(self):
        for d in self.daemons:
            d.kill()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def daemon(self, name, **kw):
        d = harness.Daemon(os.path.join(self.tmp, name), **kw)
        self.daemons.append(d)
        return d


class SystemdTest(DeployTestCase):
    def test_units_verify(self):
        analyze = shutil.which("systemd-analyze")
        if not analyze:
            self.skipTest("no systemd-analyze (apt-get install systemd)")
        # verify checks that ExecStart exists: point it at this build
        units = {
            "segfilld.service": ("/usr/local/bin/segfilld", harness.SEGFILLD),
            "segfill-backup.service": ("/usr/local/lib/segfill/segfill-backup.sh",
                                       os.path.join(DEPLOY, "segfill-backup.sh")),
            "segfill-backup.timer": None,
        }
        paths = []
        for name, swap in units.items():
            with open(os.path.join(DEPLOY, name)) as f:
                text = f.read()
            if swap:
                self.assertIn(swap[0], text)
                text = text.replace(swap[0], os.path.abspath(swap[1]))
            path = os.path.join(self.tmp, name)
            with open(path, "w") as f:
                f.write(text)
            paths.append(path)
        r = run([analyze, "verify"] + paths, cwd=self.tmp)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(r.stderr.strip(), "", r.stderr)  # no warnings either
        with open(os.path.join(DEPLOY, "segfilld.service")) as f:
            unit = f.read()
        for line in ("User=segfill", "Restart=on-failure", "KillSignal=SIGTERM",
                     "StateDirectory=segfill", "--config /etc/segfill/segfilld.conf"):
            self.assertIn(line, unit)


class InstallTest(DeployTestCase):
    def test_install_into_destdir(self):
        cli = harness.SEGFILL_CLI
        if not cli:
            self.skipTest("no segfill CLI")
        build = os.path.dirname(os.path.dirname(os.path.abspath(harness.SEGFILLD)))
        built = os.path.join(build, "client", "segfill")
        if not (os.path.exists(built) and os.path.samefile(built, cli)):
            self.skipTest("segfilld and segfill from different builds")
        root = os.path.join(self.tmp, "root")
        for _ in range(2):  # idempotent
            r = run([os.path.join(DEPLOY, "install.sh"), build], env=dict(os.environ, DESTDIR=root))
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for f in ("usr/local/bin/segfilld", "usr/local/bin/segfill",
                  "usr/local/lib/segfill/segfill-backup.sh", "etc/segfill/segfilld.conf",
                  "etc/systemd/system/segfilld.service", "etc/systemd/system/segfill-backup.timer",
                  "usr/local/share/doc/segfill/operations.md"):
            self.assertTrue(os.path.exists(os.path.join(root, f)), f)
        self.assertTrue(os.path.isdir(os.path.join(root, "var/lib/segfill")))


class ConfigTest(DeployTestCase):
    def test_example_config_is_accepted(self):
        d = self.daemon("conf", extra=[])
        # the file first, then this test's paths (flags win over the file)
        d.args[2:2] = ["--config", os.path.join(DEPLOY, "segfilld.conf")]
        d.start()
        with sf.connect(d.address) as c:
            info = c.server_info()
        self.assertEqual(info["workers"], 2)
        self.assertEqual(info["limits"]["max_simulated_time"], 600)  # from the file
        self.assertEqual(d.stop(), 0, d.log())
        self.assertTrue(os.path.exists(d.db))

    def test_every_option_of_the_parser_is_documented(self):
        with open(os.path.join(harness.SOURCE_DIR, "server", "config.cc")) as f:
            source = f.read()
        import re
        # {"name", "METAVAR", "help", ...} entries of the option tables; --config
        # itself names the file
        options = [o for o in re.findall(r'\{"([a-z][a-z-]*)", "[A-Z0-9|_]+",', source)
                   if o != "config"]
        self.assertGreater(len(options), 10)
        docs = {}
        for name in ("segfilld.conf", os.path.join("slurm", "segfilld-slurm.conf")):
            with open(os.path.join(DEPLOY, name)) as f:
                docs[name] = f.read()
        missing = []
        for o in options:
            conf = os.path.join("slurm", "segfilld-slurm.conf") if o.startswith("slurm-") \
                else "segfilld.conf"
            if not re.search(r"(?m)^#? ?%s = " % re.escape(o), docs[conf]):
                missing.append("%s (deploy/%s)" % (o, conf))
        self.assertEqual(missing, [], "options of server/config.cc not in the example configs")

    def test_off_loopback_needs_tls_and_tokens(self):
        d = self.daemon("open", listen="0.0.0.0:0")
        with self.assertRaisesRegex(RuntimeError, "needs --tls-cert, --tls-key and --tokens"):
            d.start()


class TlsTokenTest(DeployTestCase):
    def test_lab_credentials_over_loopback(self):
        cred = os.path.join(self.tmp, "cred")
        r = run([os.path.join(DEPLOY, "make-lab-credentials.sh"), "--dir", cred, "--host",
                 "sim.lab.example", "alice", "bob:admin"])
        self.assertEqual(r.returncode, 0, r.stderr)
        # again, with one more user: the certificate and alice's token stay
        with open(os.path.join(cred, "users", "alice.token")) as f:
            alice = f.read().strip()
        with open(os.path.join(cred, "server.crt")) as f:
            cert = f.read()
        r = run([os.path.join(DEPLOY, "make-lab-credentials.sh"), "--dir", cred, "alice", "carol"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(cred, "server.crt")) as f:
            self.assertEqual(f.read(), cert)
        with open(os.path.join(cred, "tokens")) as f:
            lines = [l.split() for l in f if l.strip()]
        self.assertEqual([l[1:] for l in lines], [["alice", "user"], ["bob", "admin"], ["carol", "user"]])
        self.assertEqual(lines[0][0], alice)
        self.assertEqual(os.stat(os.path.join(cred, "tokens")).st_mode & 0o777, 0o600)
        self.assertEqual(os.stat(os.path.join(cred, "server.key")).st_mode & 0o777, 0o600)
        with open(os.path.join(cred, "users", "bob.token")) as f:
            bob = f.read().strip()

        d = self.daemon("tls", extra=["--tls-cert", os.path.join(cred, "server.crt"),
                                      "--tls-key", os.path.join(cred, "server.key"),
                                      "--tokens", os.path.join(cred, "tokens")]).start()
        ca = os.path.join(cred, "ca.crt")
        addr = "localhost:%d" % d.port
        with sf.connect(addr, token=alice, ca=ca) as c:
            self.assertEqual(c.info["user"], "alice")
            job = c.submit(harness.small_scene(0.2, seed=41))
            (row,) = c.results([job], timeout=60)
            self.assertTrue(row.ok, row)
            long_job = c.submit(harness.small_scene(1000, never_rest=True, seed=42))
        # the certificate names 127.0.0.1 as well
        with sf.connect(d.address, token=bob, ca=ca) as c:
            self.assertEqual((c.info["user"], c.info["role"]), ("bob", "admin"))
            self.assertEqual(c.cancel(long_job.id).state, "cancelled")  # admin: anyone's job
        # no token, a wrong token: UNAUTHENTICATED
        for token in ("", "x" * 48):
            with self.subTest(token=token), self.assertRaises(sf.SegfillError) as cm:
                sf.connect(addr, token=token, ca=ca)
            self.assertEqual(cm.exception.code, "UNAUTHENTICATED")
        # plaintext to a TLS port, and TLS without trusting the lab CA: no connection
        for kw in ({}, {"tls": True}):
            with self.subTest(**kw), self.assertRaises(sf.SegfillError) as cm:
                sf.connect(addr, token=alice, timeout=5, **kw)
            self.assertEqual(cm.exception.code, "UNAVAILABLE")
        # the C++ CLI with the same files
        if harness.SEGFILL_CLI:
            r = run([harness.SEGFILL_CLI, "status", str(job.id), "--server", addr, "--ca", ca,
                     "--token", alice])
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("completed", r.stdout.lower())
        self.assertEqual(d.stop(), 0, d.log())


class BackupTest(DeployTestCase):
    def test_backup_of_live_db_then_restore(self):
        d = self.daemon("live").start()
        with sf.connect(d.address) as c:
            done = c.submit_many(harness.small_scene(0.2), overrides=[{"numerics.seed": 500 + k}
                                                                      for k in range(3)])
            c.wait(done, timeout=90)
            self.assertTrue(all(j.ok for j in done))
            shas = {r.bed_sha256 for r in c.results(done)}
            failed = c.submit(harness.failing_scene())
            c.wait([failed], timeout=60)
            running = c.submit(harness.small_scene(1000, never_rest=True, seed=501))
            queued = c.submit_many(harness.small_scene(1000, never_rest=True), overrides=[
                {"numerics.seed": 600 + k} for k in range(3)])
            # the backup while the daemon runs and jobs are running
            out = os.path.join(self.tmp, "backups")
            r = run([os.path.join(DEPLOY, "segfill-backup.sh"), "--db", d.db, "--out", out,
                     "--keep", "2", "--beds", os.path.join(d.data_dir, "beds"),
                     "--segfilld", harness.SEGFILLD])
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("integrity ok", r.stdout)
            ids = sorted(j.id for j in done + [failed, running] + queued)
        self.assertEqual(d.stop(), 0, d.log())
        backups = sorted(f for f in os.listdir(out) if f.endswith(".db"))
        self.assertEqual(len(backups), 1, backups)
        self.assertEqual({f[:-4] for f in os.listdir(os.path.join(out, "beds"))}, shas)

        # restore: a fresh place, the backup as the database
        restored = os.path.join(self.tmp, "restored")
        os.makedirs(restored)
        db = os.path.join(restored, "segfill.db")
        shutil.copy(os.path.join(out, backups[0]), db)
        con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
        self.assertEqual(con.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        self.assertEqual(sorted(i for (i,) in con.execute("SELECT id FROM jobs")), ids)
        self.assertEqual(con.execute("SELECT count(*) FROM results").fetchone()[0], 3)
        con.close()
        # a daemon on the restored database serves every job and result
        shutil.copytree(os.path.join(out, "beds"), os.path.join(restored, "data", "beds"))
        d2 = self.daemon("restored", workers=0, db=db)
        d2.data_dir = os.path.join(restored, "data")
        d2.args[d2.args.index("--data-dir") + 1] = d2.data_dir
        d2.start()
        with sf.connect(d2.address) as c:
            listed = sorted(j.id for j in c.list_jobs())
            self.assertEqual(listed, ids)
            rows = c.results([c.get(j.id) for j in done], wait=False)
            self.assertTrue(all(r.ok for r in rows))
            self.assertEqual([r.bed_sha256 for r in rows],
                             [c.result(c.get(j.id)).bed_sha256 for j in done])
            self.assertEqual(c.get(failed.id).state, "failed")
        self.assertEqual(d2.stop(), 0, d2.log())


if __name__ == "__main__":
    unittest.main()
