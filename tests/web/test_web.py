"""The web page (segfilld serve --http) in a real browser: Debian's chromium,
headless, through chromedriver and selenium, against the real daemon on
loopback with real jobs submitted by the Python client.

Environment (tests/web/CMakeLists.txt): SEGFILLD, SEGFILL_CLI,
SEGFILL_SOURCE_DIR, and SEGFILL_WEB_SCREENSHOTS (where the screenshots go;
docs/web-*.png are copies of them).
"""

import hashlib
import json
import os
import shutil
import socket
import sqlite3
import ssl
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.error
import urllib.parse
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "client", "python"))

import harness  # noqa: E402
import segfill_client as sf  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
SCREENSHOTS = os.environ.get("SEGFILL_WEB_SCREENSHOTS") or os.path.join(
    tempfile.gettempdir(), "segfill-web-screenshots")
WINDOW = (1440, 900)

try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as EC
    from selenium.webdriver.support.ui import WebDriverWait
    HAVE_SELENIUM = True
except ImportError:
    HAVE_SELENIUM = False


def browser_missing():
    if not HAVE_SELENIUM:
        return "python3-selenium is not installed (scripts/install-python-deps.sh)"
    for path in (CHROMIUM, CHROMEDRIVER):
        if not os.access(path, os.X_OK):
            return "%s is missing (chromium, chromium-driver: scripts/install-python-deps.sh)" % path
    return None


def free_port(host="127.0.0.1"):
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def bed_scene(seed, max_time=0.4, n=144, never_rest=False, name="bed"):
    """n explicit glass particles of 3, 5 and 7 mm (drawn by seed) on an 8 mm grid in a
    10 x 2 x 10 cm box: a small bed with three classes of about 48 particles."""
    s = harness.small_scene(max_time, never_rest=never_rest, seed=seed)
    sizes = (0.003, 0.005, 0.007)
    s["particles"] = [{"position": {"x": 0.006 + 0.0079 * (k % 12), "y": 0.01,
                                    "z": 0.006 + 0.0079 * (k // 12)},
                       "diameter": sizes[(k * 7 + seed * 13 + (k // 12) * seed) % 3],
                       "material": "glass"} for k in range(n)]
    s["name"] = name
    return s


def chute_scene(seed, chute_height=0.25):
    """The demo glass-bead filling with a short chute: about 270 particles per 0.25 m of
    chute, about a second of wall time; seeds of it differ."""
    with open(os.path.join(harness.SOURCE_DIR, "scenes", "demo-glass-beads.json")) as f:
        s = json.load(f)
    s["chute"]["height"] = chute_height
    s["numerics"]["seed"] = seed
    s["numerics"]["accuracy"] = "ACCURACY_DRAFT"  # what the demo's explicit settings are
    s["name"] = "mini-chute"
    return s


@unittest.skipIf(browser_missing(), browser_missing() or "")
class WebPageTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not harness.SEGFILLD:
            raise unittest.SkipTest("no segfilld binary (set SEGFILLD)")
        cls.tmp = tempfile.mkdtemp(prefix="segfill-web-")
        cls.http_port = free_port()
        cls.daemon = harness.Daemon(os.path.join(cls.tmp, "d"), workers=2,
                                    extra=["--http", "127.0.0.1:%d" % cls.http_port,
                                           "--calibrate", "1"]).start()
        cls.base = "http://127.0.0.1:%d" % cls.http_port
        cls.client = sf.connect(cls.daemon.address)
        # one other study first (its throughput estimates the rest), then three seeds of one
        # setting (compare: mean ± sd)
        cls.other = cls.client.submit(bed_scene(4, max_time=0.3, n=96), name="explicit bed",
                                      labels={"study": "other"})
        cls.client.wait_all([cls.other], timeout=120)
        cls.seeds = [cls.client.submit(chute_scene(seed), name="glass beads, seed %d" % seed,
                                       labels={"study": "web", "seed": seed})
                     for seed in (1, 2, 3)]
        cls.client.wait_all(cls.seeds, timeout=240)
        options = webdriver.ChromeOptions()
        options.binary_location = CHROMIUM
        for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                    "--window-size=%d,%d" % WINDOW, "--hide-scrollbars", "--force-device-scale-factor=1"):
            options.add_argument(arg)
        cls.driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
        cls.driver.set_window_size(*WINDOW)
        os.makedirs(SCREENSHOTS, exist_ok=True)

    @classmethod
    def tearDownClass(cls):
        cls.driver.quit()
        cls.client.close()
        code = cls.daemon.stop()
        if code != 0:
            print(cls.daemon.log(), file=sys.stderr)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def open(self, path, wait_for):
        self.driver.get(self.base + path)
        return WebDriverWait(self.driver, 20).until(
            EC.presence_of_element_located((By.CSS_SELECTOR, wait_for)))

    def rows(self):
        return self.driver.find_elements(By.CSS_SELECTOR, "#jobs tbody tr[data-id]")

    def row_ids(self):
        """The jobs table's ids in order, read at once (the table re-renders as jobs change)."""
        return self.driver.execute_script(
            "return [...document.querySelectorAll('#jobs tbody tr[data-id]')].map(r => Number(r.dataset.id));")

    def shot(self, name):
        time.sleep(0.3)  # fonts and SVG laid out
        self.assertTrue(self.driver.save_screenshot(os.path.join(SCREENSHOTS, name)))

    def test_jobs_table_lists_and_filters_by_label(self):
        self.open("/", "#jobs tbody tr[data-id]")
        ids = set(self.row_ids())
        self.assertTrue({j.id for j in self.seeds + [self.other]} <= ids, ids)
        label = self.driver.find_element(By.ID, "f-label")
        label.clear()
        label.send_keys("study=web")
        self.driver.find_element(By.ID, "f-apply").click()
        WebDriverWait(self.driver, 10).until(
            lambda d: set(self.row_ids()) == {j.id for j in self.seeds})
        self.assertIn("label=study%3Dweb", self.driver.current_url)
        self.assertIn("3 jobs", self.driver.find_element(By.ID, "page-info").text)
        # sort by particles, ascending: the 96-particle bed first
        self.open("/?sort=particles&order=asc", "#jobs tbody tr[data-id]")
        self.assertEqual(self.row_ids()[0], self.other.id)

    def test_running_job_progress_advances_without_reload(self):
        job = self.client.submit(bed_scene(7, max_time=30, n=96, never_rest=True),
                                 name="long bed (never rests)", labels={"study": "live"})
        try:
            deadline = time.monotonic() + 60
            while self.client.get(job).state != "running":
                self.assertLess(time.monotonic(), deadline, "the job did not start")
                time.sleep(0.2)
            self.open("/", "#jobs tbody tr[data-id='%d'][data-state='running']" % job.id)
            self.driver.execute_script("window.__notReloaded = true;")
            cell = "#jobs tbody tr[data-id='%d'] td.progress" % job.id

            def fraction():
                return float(self.driver.execute_script(
                    "return document.querySelector(arguments[0]).dataset.fraction;", cell))

            first = fraction()
            WebDriverWait(self.driver, 20, poll_frequency=0.3).until(lambda d: fraction() > first + 0.005)
            self.assertTrue(self.driver.execute_script("return window.__notReloaded === true;"))
            self.shot("web-jobs.png")
            # the job page follows it too
            self.open("/job/%d" % job.id, "#progress")
            self.driver.execute_script("window.__notReloaded = true;")
            progress = "return document.getElementById('progress').dataset.fraction;"
            p0 = float(self.driver.execute_script(progress))
            WebDriverWait(self.driver, 20, poll_frequency=0.3).until(
                lambda d: float(d.execute_script(progress)) > p0)
            self.assertTrue(self.driver.execute_script("return window.__notReloaded === true;"))
        finally:
            self.client.cancel(job)

    def test_job_page_iseg_matches_cli(self):
        job = self.seeds[0]
        out = subprocess.run([harness.SEGFILL_CLI, "result", str(job.id), "--json",
                              "--server", self.daemon.address],
                             check=True, capture_output=True, text=True).stdout
        classes = json.loads(out)["segregation"]["classes"]
        self.open("/job/%d" % job.id, "#iseg tbody tr")
        rows = self.driver.find_elements(By.CSS_SELECTOR, "#iseg tbody tr")
        self.assertEqual(len(rows), len(classes))
        for row, c in zip(rows, classes):
            self.assertEqual(row.get_attribute("data-key"), c["key"])
            cells = row.find_elements(By.TAG_NAME, "td")
            self.assertEqual(int(cells[2].text), c["count"])
            self.assertEqual(cells[3].text == "low count", c["low_count"])
            shown = cells[4].text
            if c["segregation_index"] is None:
                self.assertEqual(shown, "–")
            else:
                self.assertEqual(shown, "%.2f" % c["segregation_index"])
        self.assertGreaterEqual(len(self.driver.find_elements(By.CSS_SELECTOR, "#figures svg")), 4)
        self.assertTrue(self.driver.find_elements(By.CSS_SELECTOR, "#aij tbody tr"))
        self.shot("web-job.png")
        self.driver.execute_script("document.getElementById('figures').scrollIntoView();")
        self.shot("web-job-figures.png")

    def test_job_page_shows_the_runs_warnings(self):
        # a bed that never counts as at rest ends on its max_time: the run says so
        job = self.client.submit(bed_scene(6, max_time=0.05, never_rest=True, name="unsettled bed"),
                                 labels={"study": "warnings"})
        self.client.wait_all([job], timeout=120)
        result = self.client.result(job)
        warnings = list((result.summary or {}).get("warnings", []))
        self.assertTrue(any("before the bed came to rest" in w for w in warnings), warnings)
        self.open("/job/%d" % job.id, "#warnings li")
        shown = [li.text for li in self.driver.find_elements(By.CSS_SELECTOR, "#warnings li")]
        self.assertEqual(shown, warnings)
        # a run without warnings has no such section
        for seed in self.seeds:
            if not (self.client.result(seed).summary or {}).get("warnings"):
                self.open("/job/%d" % seed.id, "#iseg tbody tr")
                self.assertFalse(self.driver.find_elements(By.CSS_SELECTOR, "#warnings"))
                break

    def test_download_returns_the_bed_the_database_holds(self):
        job = self.seeds[1]
        self.open("/job/%d" % job.id, "#downloads tr[data-kind='bed'] a")
        href = self.driver.find_element(By.CSS_SELECTOR, "#downloads tr[data-kind='bed'] a").get_attribute("href")
        with urllib.request.urlopen(href, timeout=20) as r:
            body = r.read()
            header_sha = r.headers["X-Content-SHA256"]
        db = sqlite3.connect("file:%s?mode=ro" % self.daemon.db, uri=True)
        (stored,) = db.execute("SELECT bed_sha256 FROM results WHERE job_id = ?", (job.id,)).fetchone()
        (listed,) = db.execute("SELECT sha256 FROM artifacts WHERE job_id = ? AND kind = 'bed'",
                               (job.id,)).fetchone()
        db.close()
        self.assertEqual(hashlib.sha256(body).hexdigest(), stored)
        self.assertEqual(stored, listed)
        self.assertEqual(header_sha, stored)
        self.assertTrue(body.startswith(b"x,") or b"," in body.splitlines()[0])

    def test_compare_shows_two_jobs(self):
        self.open("/", "#jobs tbody tr[data-id]")
        for job in self.seeds[:2]:
            self.driver.execute_script(
                "document.querySelector(arguments[0]).click();",
                "#jobs tr[data-id='%d'] input[type=checkbox]" % job.id)
        self.driver.find_element(By.ID, "compare-selected").click()
        WebDriverWait(self.driver, 20).until(
            EC.presence_of_element_located((By.CSS_SELECTOR, "#compare-jobs th[data-id]")))
        shown = [int(th.get_attribute("data-id")) for th in
                 self.driver.find_elements(By.CSS_SELECTOR, "#compare-jobs th[data-id]")]
        self.assertEqual(sorted(shown), sorted(j.id for j in self.seeds[:2]))
        self.assertEqual(len(self.driver.find_elements(By.CSS_SELECTOR, ".figure svg")), 2)
        # a label: the three seeds of one setting, with mean ± sd
        self.open("/compare?label=" + urllib.parse.quote("study=web"), "#compare-groups")
        self.assertEqual(len(self.driver.find_elements(By.CSS_SELECTOR, "#compare-jobs th[data-id]")), 3)
        self.assertIn("±", self.driver.find_element(By.ID, "compare-groups").text)
        self.shot("web-compare.png")

    def test_api_is_json(self):
        with urllib.request.urlopen(self.base + "/api/jobs?page_size=2&sort=id&order=asc") as r:
            d = json.load(r)
        self.assertEqual(d["page_size"], 2)
        self.assertEqual(len(d["jobs"]), 2)
        self.assertGreaterEqual(d["total"], 4)
        self.assertEqual([j["id"] for j in d["jobs"]], [self.other.id, self.seeds[0].id])
        # a label's '=' may come unencoded
        for label in ("study=web", "study%3Dweb"):
            with urllib.request.urlopen(self.base + "/api/jobs?label=" + label) as r:
                self.assertEqual(json.load(r)["total"], 3, label)
        with urllib.request.urlopen(self.base + "/api/jobs/%d" % self.seeds[0].id) as r:
            d = json.load(r)
        self.assertEqual(d["job"]["state"], "completed")
        self.assertEqual(d["scene"]["name"], "mini-chute")
        with self.assertRaises(urllib.error.HTTPError) as cm:
            urllib.request.urlopen(self.base + "/api/jobs/999999")
        self.assertEqual(cm.exception.code, 404)


def host_ipv4():
    try:
        out = subprocess.run(["hostname", "-I"], capture_output=True, text=True, timeout=5).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    for addr in out.split():
        if "." in addr and not addr.startswith("127."):
            return addr
    return None


@unittest.skipIf(not host_ipv4(), "no non-loopback IPv4 address (hostname -I)")
class OffLoopbackTest(unittest.TestCase):
    """--http 0.0.0.0 with TLS and a tokens file, asked on the host's own address."""

    def test_refused_without_token(self):
        if not harness.SEGFILLD:
            self.skipTest("no segfilld binary (set SEGFILLD)")
        tmp = tempfile.mkdtemp(prefix="segfill-web-tls-")
        try:
            key, cert, tokens = (os.path.join(tmp, n) for n in ("server.key", "server.crt", "tokens"))
            subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
                            "-subj", "/CN=segfill-test", "-keyout", key, "-out", cert],
                           check=True, capture_output=True)
            token = "t" * 40
            with open(tokens, "w") as f:
                f.write("%s alice user\n" % token)
            os.chmod(tokens, 0o600)
            port = free_port("0.0.0.0")
            d = harness.Daemon(os.path.join(tmp, "d"), listen="0.0.0.0:0", workers=0,
                               extra=["--http", "0.0.0.0:%d" % port, "--tls-cert", cert,
                                      "--tls-key", key, "--tokens", tokens]).start()
            try:
                base = "https://%s:%d" % (host_ipv4(), port)
                ctx = ssl.create_default_context()
                ctx.check_hostname = False
                ctx.verify_mode = ssl.CERT_NONE
                no_redirect = urllib.request.build_opener(
                    urllib.request.HTTPSHandler(context=ctx), NoRedirect())

                def status(path, headers=None, data=None):
                    req = urllib.request.Request(base + path, headers=headers or {}, data=data)
                    try:
                        with no_redirect.open(req, timeout=10) as r:
                            return r.status, dict(r.headers), r.read()
                    except urllib.error.HTTPError as e:
                        return e.code, dict(e.headers), e.read()

                code, _, body = status("/api/jobs")
                self.assertEqual(code, 401, body)
                code, _, _ = status("/download/1/bed.csv")
                self.assertEqual(code, 401)
                code, headers, _ = status("/")
                self.assertIn(code, (302, 303))
                self.assertTrue(headers["Location"].endswith("/login"))
                code, _, _ = status("/api/jobs", {"Authorization": "Bearer " + "x" * 40})
                self.assertEqual(code, 401)
                code, _, body = status("/api/jobs", {"Authorization": "Bearer " + token})
                self.assertEqual(code, 200, body)
                # the login form sets an HttpOnly, Secure cookie that then lets pages through
                code, headers, _ = status("/login", data=urllib.parse.urlencode({"token": token}).encode())
                self.assertEqual(code, 303)
                cookie = headers["Set-Cookie"]
                self.assertIn("HttpOnly", cookie)
                self.assertIn("Secure", cookie)
                code, _, _ = status("/", {"Cookie": cookie.split(";")[0]})
                self.assertEqual(code, 200)
                # plain HTTP is not served
                with self.assertRaises((urllib.error.URLError, ConnectionError, OSError)):
                    urllib.request.urlopen("http://%s:%d/api/jobs" % (host_ipv4(), port), timeout=5).read()
            finally:
                self.assertEqual(d.stop(), 0, d.log())
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


class NoRedirect(urllib.request.HTTPRedirectHandler):
    def redirect_request(self, req, fp, code, msg, headers, newurl):
        return None
