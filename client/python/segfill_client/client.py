"""A client of segfilld's FillingService for scripted designs of experiments.

    import segfill_client as sf
    with sf.connect("localhost:50051") as c:
        base = sf.load_scene("scenes/demo-glass-beads.json")
        jobs = c.submit_many(base, overrides=[{"chute.feed_velocity": v} for v in (0.3, 0.5)])
        for r in c.results(jobs, progress=True):      # waits; submission order
            print(r["overrides"], r["state"], r["i_seg"].get("Dp5"), r["error"])

Everything returned is plain Python data (dicts, lists, numbers, strings); a
job that fails in the engine, is cancelled, or (with invalid="record") is
refused at submission is a row with ok False and an `error` dict, not an
exception. RPC problems (unreachable server, bad token) raise SegfillError.
"""

import getpass
import os
import sys
import threading
import time
import uuid

import grpc
from google.protobuf import json_format

from . import _stubs
from .scene import SceneError, apply_overrides, load_scene, to_proto

_stubs.load()
from segfill.v1 import service_pb2, service_pb2_grpc  # noqa: E402

ALL_COMPLETED = "all"
FIRST_COMPLETED = "any"

FINAL_STATES = ("COMPLETED", "FAILED", "CANCELLED", "INVALID")
_DEFAULT_MAX_MESSAGE = 64 * 1024 * 1024
_DETAILS_KEY = "grpc-status-details-bin"


class SegfillError(Exception):
    """An RPC that failed: code (e.g. 'INVALID_ARGUMENT'), message, violations."""

    def __init__(self, code, message, violations=()):
        super().__init__("%s: %s" % (code, message))
        self.code = code
        self.message = message
        # [{"field": "jobs[2].scene.materials[0].density", "reason": "must be > 0"}]
        self.violations = list(violations)


def _error_from_rpc(err):
    code = err.code().name if hasattr(err, "code") and err.code() else "UNKNOWN"
    message = err.details() if hasattr(err, "details") else str(err)
    violations = []
    try:
        for key, value in err.trailing_metadata() or ():
            if key == _DETAILS_KEY:
                fv = service_pb2.FieldViolations.FromString(value)
                violations = [{"field": v.field, "reason": v.reason} for v in fv.violations]
    except Exception:  # no trailers (e.g. connection refused) or other details
        pass
    return SegfillError(code, message or "", violations)


def _state_name(value):
    return service_pb2.JobState.Name(value).replace("JOB_STATE_", "")


def _to_dict(message):
    return json_format.MessageToDict(message, preserving_proto_field_name=True)


def _error_dict(err):
    if err is None:
        return None
    return {
        "code": err.code,
        "message": err.message,
        "step": err.step,
        "particle": err.particle,
        "quantity": err.quantity,
    }


def _progress_dict(p):
    return {
        "state": _state_name(p.state),
        "fraction": p.fraction,
        "simulated_time": p.simulated_time,
        "particles_released": p.particles_released,
        "particles_total": p.particles_total,
        "steps_per_second": p.steps_per_second,
        "eta_seconds": p.eta_seconds,
        "step": p.step,
    }


class Job:
    """A submitted job (or one refused at submission, state INVALID).

    index: its position in the submission; overrides: the overrides it was
    submitted with; state, progress, error: as of the last refresh.
    """

    def __init__(self, index, overrides=None, labels=None, name=""):
        self.index = index
        self.id = None
        self.name = name
        self.labels = dict(labels or {})
        self.overrides = dict(overrides or {})
        self.state = "QUEUED"
        self.progress = {}
        self.error = None
        self.cached = False
        self.duplicate_request = False
        self.attempts = 0

    @property
    def done(self):
        return self.state in FINAL_STATES

    @property
    def ok(self):
        return self.state == "COMPLETED"

    def _update(self, job):
        self.id = job.id
        self.name = job.name
        self.labels = dict(job.labels)
        self.state = _state_name(job.state)
        self.progress = _progress_dict(job.progress)
        self.error = _error_dict(job.error) if job.HasField("error") else None
        self.attempts = job.attempts
        if self.state == "FAILED" and self.error is None:
            self.error = {"code": "failed", "message": "the job failed"}
        if self.state == "CANCELLED" and self.error is None:
            self.error = {"code": "cancelled", "message": "the job was cancelled"}

    def as_dict(self):
        return {
            "index": self.index,
            "job_id": self.id,
            "name": self.name,
            "labels": dict(self.labels),
            "overrides": dict(self.overrides),
            "state": self.state,
            "ok": self.ok,
            "cached": self.cached,
            "progress": dict(self.progress),
            "error": self.error,
        }

    def __repr__(self):
        return "Job(index=%d, id=%s, state=%s)" % (self.index, self.id, self.state)


def class_name(k):
    """The paper's name of the k-th size class (0-based): Dp1, Dp2, ..."""
    return "Dp%d" % (k + 1)


def result_dict(job, result):
    """Plain data of a Result: I_seg per class, a_ij, the run summary."""
    seg = result.segregation
    classes = []
    i_seg = {}
    for k, c in enumerate(seg.classes):
        value = c.segregation_index if c.HasField("segregation_index") else None
        i_seg[class_name(k)] = value
        classes.append({
            "name": class_name(k),
            "d_low": c.d_low,
            "d_high": c.d_high,
            "count": c.count,
            "segregation_index": value,
            "mean_concentration": list(c.mean_concentration),
            "rows_used": c.rows_used,
            "counts": list(c.counts),
        })
    percolation = {}
    for p in seg.percolation:
        percolation["a_%d%d[%d-%d]" % (p.i, p.j, p.first, p.last)] = p.a if p.HasField("a") else None
    row = job.as_dict()
    row.update({
        "i_seg": i_seg,
        "percolation": percolation,
        "classes": classes,
        "segregation": {
            "x_sections": seg.x_sections,
            "z_sections": seg.z_sections,
            "x_min": seg.x_min,
            "x_max": seg.x_max,
            "z_bottom": seg.z_bottom,
            "z_top": seg.z_top,
            "normalization": seg.normalization,
            "percolation": [_to_dict(p) for p in seg.percolation],
        },
        "summary": _to_dict(result.summary),
        "bed_sha256": result.bed_sha256,
        "bed_file": result.bed_file,
        "bed_particles": result.bed_particles,
    })
    return row


def print_progress(p, stream=None):
    """The default progress display: one line, rewritten in place on a tty."""
    stream = stream or sys.stderr
    line = "[segfill] %d/%d done (%d completed, %d failed, %d cancelled, %d refused), %d running, %d queued, %3.0f %%" % (
        p["done"], p["total"], p["completed"], p["failed"], p["cancelled"], p["invalid"],
        p["running"], p["queued"], 100.0 * p["fraction"])
    if p["eta_seconds"]:
        line += ", eta %.0f s" % p["eta_seconds"]
    if stream.isatty():
        stream.write("\r" + line + ("\n" if p["done"] == p["total"] else ""))
    else:
        stream.write(line + "\n")
    stream.flush()


def _summary(jobs):
    counts = {s.lower(): 0 for s in ("QUEUED", "RUNNING") + FINAL_STATES}
    fraction = 0.0
    eta = 0.0
    for j in jobs:
        counts[j.state.lower()] = counts.get(j.state.lower(), 0) + 1
        fraction += 1.0 if j.done else float(j.progress.get("fraction", 0.0))
        if j.state == "RUNNING":
            eta = max(eta, float(j.progress.get("eta_seconds", 0.0)))
    total = len(jobs)
    return dict(counts, total=total, done=sum(j.done for j in jobs),
                fraction=fraction / total if total else 1.0, eta_seconds=eta,
                jobs=[j.as_dict() for j in jobs])


class Client:
    """A connection to segfilld. Use connect(); safe to share between threads."""

    def __init__(self, channel, token=None, user=None, timeout=60.0):
        self._channel = channel
        self._stub = service_pb2_grpc.FillingServiceStub(channel)
        self._metadata = []
        if token:
            self._metadata.append(("authorization", "Bearer " + token))
        user = user or os.environ.get("USER") or _whoami()
        if user:
            self._metadata.append(("x-segfill-user", user))
        self.timeout = timeout
        self._lock = threading.Lock()

    # -- plumbing --------------------------------------------------------
    def _call(self, method, request, timeout=None):
        try:
            return getattr(self._stub, method)(request, metadata=self._metadata,
                                               timeout=timeout or self.timeout)
        except grpc.RpcError as e:
            raise _error_from_rpc(e) from None

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- calls -----------------------------------------------------------
    def server_info(self):
        """Versions, workers, jobs per state, limits, who the server thinks we are."""
        return _to_dict(self._call("GetServerInfo", service_pb2.GetServerInfoRequest()))

    def _request(self, scene, overrides, name, labels, priority, force, request_id):
        s = apply_overrides(load_scene(scene), overrides)
        return service_pb2.SubmitJobRequest(
            scene=to_proto(s), name=name or "", labels={str(k): str(v) for k, v in (labels or {}).items()},
            priority=int(priority), force=bool(force), client_request_id=request_id or uuid.uuid4().hex)

    def submit(self, scene, overrides=None, name=None, labels=None, priority=0, force=False,
               request_id=None):
        """Submits one scene (dict, JSON string or file) with overrides; a Job."""
        return self.submit_many([scene], overrides=[overrides or {}], names=[name], labels=[labels],
                                priority=priority, force=force,
                                request_ids=[request_id] if request_id else None)[0]

    def submit_many(self, scenes, overrides=None, names=None, labels=None, priority=0, force=False,
                    request_ids=None, invalid="raise", batch_size=500, retries=3):
        """Submits many jobs; a list of Job in submission order.

        scenes: one scene used for every entry of `overrides`, or a list of
        scenes (then overrides, if given, is a list of the same length).
        labels: one dict for all, or a list of dicts; by default each job is
        labelled with its overrides. invalid="raise" raises SegfillError
        (with every violation) when a scene is refused; invalid="record"
        submits the others and returns the refused ones as jobs in state
        INVALID with the violations in `error`. Each batch of `batch_size` is
        all-or-none on the server; retried (same request ids, so never twice)
        up to `retries` times when the server is unavailable.
        """
        if isinstance(scenes, (list, tuple)):
            scene_list = list(scenes)
            if overrides is None:
                overrides = [{}] * len(scene_list)
        else:
            if overrides is None:
                overrides = [{}]
            scene_list = [scenes] * len(overrides)
        if len(overrides) != len(scene_list):
            raise ValueError("%d scenes but %d overrides" % (len(scene_list), len(overrides)))
        n = len(scene_list)
        names = list(names) if names is not None else [None] * n
        if labels is None:
            label_list = [{k: _label(v) for k, v in (o or {}).items()} for o in overrides]
        elif isinstance(labels, dict):
            label_list = [labels] * n
        else:
            label_list = list(labels)
        request_ids = list(request_ids) if request_ids else [None] * n
        if invalid not in ("raise", "record"):
            raise ValueError("invalid must be 'raise' or 'record'")

        jobs = [Job(k, overrides[k], label_list[k], names[k] or "") for k in range(n)]
        requests = {}
        for k in range(n):
            try:
                requests[k] = self._request(scene_list[k], overrides[k], names[k], label_list[k],
                                            priority, force, request_ids[k])
            except SceneError as e:
                if invalid == "raise":
                    raise SceneError("job %d: %s" % (k, e)) from None
                self._mark_invalid(jobs[k], str(e), [])
        pending = sorted(requests)
        for start in range(0, len(pending), batch_size):
            self._submit_batch(jobs, requests, pending[start:start + batch_size], invalid, retries)
        return jobs

    @staticmethod
    def _mark_invalid(job, message, violations):
        job.state = "INVALID"
        job.error = {"code": "invalid_scene", "message": message, "violations": violations}

    def _submit_batch(self, jobs, requests, indices, invalid, retries):
        while indices:
            batch = service_pb2.SubmitJobsRequest(jobs=[requests[k] for k in indices])
            for attempt in range(retries + 1):
                try:
                    resp = self._call("SubmitJobs", batch)
                    break
                except SegfillError as e:
                    if e.code in ("UNAVAILABLE", "DEADLINE_EXCEEDED") and attempt < retries:
                        time.sleep(0.5 * 2 ** attempt)
                        continue
                    if e.code != "INVALID_ARGUMENT" or invalid == "raise":
                        raise
                    bad = self._blame(e, indices)
                    if not bad:
                        raise
                    for pos, viol in bad.items():
                        self._mark_invalid(jobs[indices[pos]], e.message.split("\n")[0], viol)
                    indices = [k for pos, k in enumerate(indices) if pos not in bad]
                    resp = None
                    break
            if resp is None:
                continue
            for k, r in zip(indices, resp.jobs):
                jobs[k]._update(r.job)
                jobs[k].cached = r.cached
                jobs[k].duplicate_request = r.duplicate_request
            return

    def _blame(self, err, indices):
        """{position in batch: [violations]} of the refused jobs of a batch."""
        bad = {}
        for v in err.violations:
            field = v["field"]
            if field.startswith("jobs["):
                pos = int(field[5:field.index("]")])
                rest = field[field.index("]") + 2:]
                bad.setdefault(pos, []).append({"field": rest, "reason": v["reason"]})
        if not bad and len(indices) == 1:
            bad[0] = err.violations or [{"field": "", "reason": err.message}]
        return bad

    def get(self, job):
        """Refreshes a Job (or reads one by id) from the server; the Job."""
        if not isinstance(job, Job):
            j = Job(-1)
            j._update(self._call("GetJob", service_pb2.GetJobRequest(job_id=int(job))))
            return j
        if job.id is not None and not job.done:
            job._update(self._call("GetJob", service_pb2.GetJobRequest(job_id=job.id)))
        return job

    def cancel(self, job):
        """Cancels a queued or running job; the Job."""
        job_id = job.id if isinstance(job, Job) else int(job)
        j = self._call("CancelJob", service_pb2.CancelJobRequest(job_id=job_id))
        if isinstance(job, Job):
            job._update(j)
            return job
        out = Job(-1)
        out._update(j)
        return out

    def list_jobs(self, states=(), labels=None, name="", owner="", limit=None):
        """Jobs as dicts, newest first, filtered like `segfill list`."""
        out = []
        token = ""
        while True:
            req = service_pb2.ListJobsRequest(
                states=[service_pb2.JobState.Value("JOB_STATE_" + s.upper()) for s in states],
                labels=labels or {}, name=name, owner=owner, page_size=min(limit or 1000, 1000),
                page_token=token)
            resp = self._call("ListJobs", req)
            for j in resp.jobs:
                d = _to_dict(j)
                d["state"] = _state_name(j.state)
                out.append(d)
            token = resp.next_page_token
            if not token or (limit and len(out) >= limit):
                return out[:limit] if limit else out

    def wait(self, jobs, return_when=ALL_COMPLETED, progress=None, timeout=None, poll_interval=0.5):
        """Waits for all (or any) of `jobs`; (done, pending) lists of Job.

        progress: None, True (a line on stderr) or a callable given a dict
        (total, done, queued, running, completed, failed, cancelled, invalid,
        fraction, eta_seconds, jobs) whenever something changed. Returns
        without raising when `timeout` seconds passed.
        """
        jobs = list(jobs)
        show = print_progress if progress is True else progress
        deadline = None if timeout is None else time.monotonic() + timeout
        last = None
        while True:
            for j in jobs:
                self.get(j)
            done = [j for j in jobs if j.done]
            pending = [j for j in jobs if not j.done]
            if show:
                p = _summary(jobs)
                key = (p["done"], p["running"], int(20 * p["fraction"]))
                if key != last:
                    show(p)
                    last = key
            if not pending or (return_when == FIRST_COMPLETED and done):
                return done, pending
            if deadline is not None and time.monotonic() >= deadline:
                return done, pending
            time.sleep(poll_interval)

    def as_completed(self, jobs, timeout=None, poll_interval=0.5):
        """Yields each Job as it ends (any order); TimeoutError past timeout."""
        pending = list(jobs)
        seen = set()
        deadline = None if timeout is None else time.monotonic() + timeout
        while pending:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            done, pending = self.wait(pending, FIRST_COMPLETED, timeout=left, poll_interval=poll_interval)
            for j in done:
                if id(j) not in seen:
                    seen.add(id(j))
                    yield j
            if pending and deadline is not None and time.monotonic() >= deadline:
                raise TimeoutError("%d job(s) still running" % len(pending))

    def result(self, job):
        """The plain-data row of one finished Job (see results)."""
        if job.ok:
            r = self._call("GetResult", service_pb2.GetResultRequest(job_id=job.id))
            return result_dict(job, r)
        row = job.as_dict()
        row.update({"i_seg": {}, "percolation": {}, "classes": [], "segregation": None,
                    "summary": None, "bed_sha256": None, "bed_file": None, "bed_particles": 0})
        return row

    def results(self, jobs, wait=True, progress=None, timeout=None):
        """Rows (dicts) of `jobs` in submission order, waiting for them first.

        Each row: index, job_id, name, labels, overrides, state, ok, cached,
        error (None, or code/message/... of the failure), i_seg {"Dp1": %, ...}
        (None for an empty class), percolation {"a_21[1-7]": ...}, classes,
        segregation, summary (run statistics), bed_sha256. A job still
        running after `timeout` gives a row with its current state.
        """
        jobs = list(jobs)
        if wait:
            self.wait(jobs, ALL_COMPLETED, progress=progress, timeout=timeout)
        return [self.result(j) for j in jobs]

    def run(self, scenes, overrides=None, progress=True, timeout=None, **submit_args):
        """submit_many + results: the rows of a whole design, in order."""
        submit_args.setdefault("invalid", "record")
        jobs = self.submit_many(scenes, overrides=overrides, **submit_args)
        return self.results(jobs, progress=progress, timeout=timeout)


def _label(value):
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _whoami():
    try:
        return getpass.getuser()
    except Exception:
        return None


def connect(address=None, token=None, tls=None, ca=None, server_name=None, user=None,
            timeout=60.0, check=True, max_message_bytes=_DEFAULT_MAX_MESSAGE):
    """Connects to segfilld; a Client.

    address: HOST:PORT (default $SEGFILL_SERVER, else localhost:50051).
    token: bearer token (default $SEGFILL_TOKEN); required when the server
    has a tokens file. tls: True for TLS with the system roots, or give `ca`
    (a PEM file, default $SEGFILL_CA) to trust that certificate; server_name
    overrides the name checked against the certificate. check: call
    GetServerInfo now, so a wrong address or token fails here.
    """
    address = address or os.environ.get("SEGFILL_SERVER") or "localhost:50051"
    token = token if token is not None else os.environ.get("SEGFILL_TOKEN")
    ca = ca if ca is not None else os.environ.get("SEGFILL_CA")
    options = [
        ("grpc.max_receive_message_length", max_message_bytes),
        ("grpc.max_send_message_length", max_message_bytes),
        # the server permits pings every 10 s or more
        ("grpc.keepalive_time_ms", 30000),
        ("grpc.keepalive_timeout_ms", 10000),
    ]
    if server_name:
        options.append(("grpc.ssl_target_name_override", server_name))
    if tls or ca:
        root = None
        if ca:
            with open(ca, "rb") as f:
                root = f.read()
        channel = grpc.secure_channel(address, grpc.ssl_channel_credentials(root_certificates=root),
                                      options=options)
    else:
        channel = grpc.insecure_channel(address, options=options)
    client = Client(channel, token=token, user=user, timeout=timeout)
    if check:
        try:
            client.info = client.server_info()
        except SegfillError:
            client.close()
            raise
    return client
