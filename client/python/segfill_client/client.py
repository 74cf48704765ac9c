"""A client of segfilld's FillingService for scripted designs of experiments.

    import segfill_client as sf
    with sf.connect("localhost:50051") as c:
        base = sf.load_scene("scenes/demo-glass-beads.json")
        jobs = c.submit_many(base, overrides=[{"chute.feed_velocity": v} for v in (0.3, 0.5)])
        rows = c.results(jobs, progress=True)      # waits (WatchJob streams); submission order
        df = sf.to_dataframe(rows)                 # I_seg_k, a_i_j[first-last], n_k, ...

A job that fails in the engine, is cancelled, or (with invalid="record") is
refused at submission is a result with ok False and an `error`, not an
exception. RPC problems (unreachable server, bad token) raise SegfillError.
"""

from __future__ import annotations

import getpass
import hashlib
import os
import queue
import shlex
import socket
import sys
import tempfile
import threading
import time
import uuid
from typing import (Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence,
                    Tuple, Union)

import grpc
from google.protobuf import json_format

from ._stubs import scene_pb2, service_pb2, service_pb2_grpc
from ._version import __version__
from .data import (COMPLETED, FINAL_STATES, INVALID, Artifact, FieldViolation, Job, JobError,
                   JobResult, Progress, WaitProgress, plain)
from .scene import SceneError, apply_overrides, load_scene, to_proto

ALL_COMPLETED = "all"
FIRST_COMPLETED = "any"

CLIENT_VERSION = "segfill-client (python) " + __version__
_DEFAULT_MAX_MESSAGE = 64 * 1024 * 1024
_DETAILS_KEY = "grpc-status-details-bin"

JobRef = Union[Job, JobResult, int]
ProgressCallback = Callable[[WaitProgress], None]


class SegfillError(Exception):
    """An RPC that failed: code (e.g. "INVALID_ARGUMENT"), message, violations."""

    def __init__(self, code: str, message: str, violations: Sequence[FieldViolation] = ()) -> None:
        super().__init__("%s: %s" % (code, message))
        self.code = code
        self.message = message
        # FieldViolation("jobs[2].scene.materials[0].density", "must be > 0")
        self.violations: List[FieldViolation] = list(violations)


class ArtifactError(SegfillError):
    """A fetched file that does not match its listing (size or SHA-256)."""

    def __init__(self, message: str) -> None:
        super().__init__("DATA_LOSS", message)


def _error_from_rpc(err: grpc.RpcError) -> SegfillError:
    code = err.code().name if hasattr(err, "code") and err.code() else "UNKNOWN"
    message = err.details() if hasattr(err, "details") else str(err)
    violations: List[FieldViolation] = []
    try:
        for key, value in err.trailing_metadata() or ():
            if key == _DETAILS_KEY:
                fv = service_pb2.FieldViolations.FromString(value)
                violations = [FieldViolation(v.field, v.reason) for v in fv.violations]
    except Exception:  # no trailers (e.g. connection refused) or other details
        pass
    return SegfillError(code, message or "", violations)


def _job_id(job: JobRef) -> int:
    if isinstance(job, JobResult):
        job = job.job
    if isinstance(job, Job):
        if job.id is None:
            raise ValueError("%r was never queued (state %s)" % (job, job.state))
        return job.id
    return int(job)


def _whoami() -> str:
    try:
        return getpass.getuser()
    except Exception:
        return ""


def client_info() -> "service_pb2.ClientInfo":
    """What this client tells the daemon about itself with every submission."""
    return service_pb2.ClientInfo(version=CLIENT_VERSION, command_line=shlex.join(sys.argv),
                                  host=socket.gethostname(), os_user=_whoami())


def print_progress(p: WaitProgress, stream: Any = None) -> None:
    """One progress line: rewritten in place on a terminal (stderr by default)."""
    stream = stream or sys.stderr
    line = ("[segfill] %d/%d done (%d completed, %d failed, %d cancelled, %d refused), "
            "%d running, %d queued, %3.0f %%" % (
                p.done, p.total, p.completed, p.failed, p.cancelled, p.invalid, p.running,
                p.queued, 100.0 * p.fraction))
    if p.eta_seconds:
        line += ", eta %.0f s" % p.eta_seconds
    if stream.isatty():
        stream.write("\r" + line + ("\n" if p.done == p.total else ""))
    else:
        stream.write(line + "\n")
    stream.flush()


class _Throttled:
    """A progress display that shows a change at most every `interval` s,
    and always when a job ends."""

    def __init__(self, show: ProgressCallback, interval: float) -> None:
        self.show = show
        self.interval = interval
        self.last = -1e9
        self.done = -1

    def __call__(self, p: WaitProgress) -> None:
        now = time.monotonic()
        if p.done != self.done or now - self.last >= self.interval:
            self.show(p)
            self.last = now
            self.done = p.done


class _Watchers:
    """One WatchJob stream per job, each on its own thread, into one queue.

    Events: (job, Progress) for a message, (job, None) when the job ended and
    was refreshed, (job, SegfillError) for a stream that failed. A stream
    that breaks with UNAVAILABLE (a daemon restart) is opened again.
    """

    def __init__(self, client: "Client", reconnect_s: float = 1.0) -> None:
        self.client = client
        self.events: "queue.Queue[Tuple[Job, Union[Progress, SegfillError, None]]]" = queue.Queue()
        self.stopped = threading.Event()
        self.reconnect_s = reconnect_s
        self._calls: Dict[int, Any] = {}
        self._lock = threading.Lock()

    def start(self, job: Job) -> None:
        threading.Thread(target=self._run, args=(job,), daemon=True,
                         name="segfill-watch-%s" % job.id).start()

    def _run(self, job: Job) -> None:
        assert job.id is not None
        while not self.stopped.is_set():
            try:
                call = self.client._stub.WatchJob(service_pb2.WatchJobRequest(job_id=job.id),
                                                  metadata=self.client._metadata)
                with self._lock:
                    self._calls[id(job)] = call
                if self.stopped.is_set():
                    call.cancel()
                final = False
                for message in call:
                    p = Progress.from_proto(message)
                    self.events.put((job, p))
                    if p.state in FINAL_STATES:
                        final = True
                        break
                if final or not self.stopped.is_set():
                    # the stream ends when the job does: its error, finish time, ...
                    self.events.put((job, self.client._get_job(job.id)))
                return
            except grpc.RpcError as e:
                if self.stopped.is_set():
                    return
                if e.code() == grpc.StatusCode.UNAVAILABLE:
                    time.sleep(self.reconnect_s)
                    continue
                self.events.put((job, _error_from_rpc(e)))
                return
            except SegfillError as e:
                if not self.stopped.is_set():
                    self.events.put((job, e))
                return
            finally:
                with self._lock:
                    self._calls.pop(id(job), None)

    def stop(self) -> None:
        self.stopped.set()
        with self._lock:
            calls = list(self._calls.values())
        for call in calls:
            call.cancel()


class Client:
    """A connection to segfilld. Use connect(); safe to share between threads."""

    def __init__(self, channel: grpc.Channel, token: Optional[str] = None,
                 user: Optional[str] = None, timeout: float = 60.0) -> None:
        self._channel = channel
        self._stub = service_pb2_grpc.FillingServiceStub(channel)
        self._metadata: List[Tuple[str, str]] = []
        if token:
            self._metadata.append(("authorization", "Bearer " + token))
        user = user or os.environ.get("USER") or _whoami()
        if user:
            self._metadata.append(("x-segfill-user", user))
        self.timeout = timeout
        self.info: Dict[str, Any] = {}
        # at most this many WatchJob streams at once; other jobs are polled
        self.max_streams = 64
        self.poll_interval = 2.0  # s, for jobs without a stream

    # -- plumbing --------------------------------------------------------
    def _call(self, method: str, request: Any, timeout: Optional[float] = None) -> Any:
        try:
            return getattr(self._stub, method)(request, metadata=self._metadata,
                                               timeout=timeout or self.timeout)
        except grpc.RpcError as e:
            raise _error_from_rpc(e) from None

    def _get_job(self, job_id: int) -> Any:
        return self._call("GetJob", service_pb2.GetJobRequest(job_id=job_id))

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- calls -----------------------------------------------------------
    def server_info(self) -> Dict[str, Any]:
        """Versions, workers, jobs per state, limits, who the server thinks we are."""
        return plain(self._call("GetServerInfo", service_pb2.GetServerInfoRequest()))

    def estimate(self, scene: Any, overrides: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
        """What the scene would cost on this daemon (JobEstimate, plain); queues nothing."""
        s = apply_overrides(load_scene(scene), overrides)
        return plain(self._call("EstimateJob", service_pb2.EstimateJobRequest(scene=to_proto(s))))

    def _request(self, scene: Any, overrides: Optional[Mapping[str, Any]], name: Optional[str],
                 labels: Optional[Mapping[str, Any]], priority: int, force: bool,
                 request_id: Optional[str], info: Any) -> Any:
        if isinstance(scene, scene_pb2.Scene):
            proto = scene
            if overrides:
                proto = to_proto(apply_overrides(_scene_dict(scene), overrides))
        else:
            proto = to_proto(apply_overrides(load_scene(scene), overrides))
        return service_pb2.SubmitJobRequest(
            scene=proto, name=name or "", labels={str(k): str(v) for k, v in (labels or {}).items()},
            priority=int(priority), force=bool(force),
            client_request_id=request_id or uuid.uuid4().hex, client=info)

    def submit(self, scene: Any, overrides: Optional[Mapping[str, Any]] = None,
               name: Optional[str] = None, labels: Optional[Mapping[str, Any]] = None,
               priority: int = 0, force: bool = False, request_id: Optional[str] = None) -> Job:
        """Submits one scene (dict, JSON string, file or Scene) with overrides; a Job."""
        return self.submit_many([scene], overrides=[overrides or {}], names=[name],
                                labels=[labels] if labels is not None else None,
                                priority=priority, force=force,
                                request_ids=[request_id] if request_id else None)[0]

    def submit_many(self, scenes: Any, overrides: Optional[Sequence[Mapping[str, Any]]] = None,
                    names: Optional[Sequence[Optional[str]]] = None,
                    labels: Union[None, Mapping[str, Any], Sequence[Optional[Mapping[str, Any]]]] = None,
                    priority: int = 0, force: bool = False,
                    request_ids: Optional[Sequence[str]] = None, invalid: str = "raise",
                    batch_size: int = 500, retries: int = 3) -> List[Job]:
        """Submits many jobs; a list of Job in submission order.

        scenes: one scene used for every entry of `overrides`, or a list of
        scenes (then overrides, if given, is a list of the same length).
        labels: one dict for all, or a list of dicts; by default each job is
        labelled with its overrides. invalid="raise" raises SegfillError
        (with every violation) when a scene is refused; invalid="record"
        submits the others and returns the refused ones as jobs in state
        "invalid" with the violations in `error`. Each batch of `batch_size`
        is all-or-none on the server; retried (same request ids, so never
        twice) up to `retries` times when the server is unavailable.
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
        name_list = list(names) if names is not None else [None] * n
        if labels is None:
            label_list: List[Mapping[str, Any]] = [
                {k: _label(v) for k, v in (o or {}).items()} for o in overrides]
        elif isinstance(labels, Mapping):
            label_list = [labels] * n
        else:
            label_list = [dict(lab or {}) for lab in labels]
        if len(name_list) != n or len(label_list) != n:
            raise ValueError("names and labels must have one entry per scene")
        ids = list(request_ids) if request_ids is not None else [uuid.uuid4().hex for _ in range(n)]
        info = client_info()
        jobs = [Job(index=k, overrides=dict(overrides[k] or {}),
                    labels={str(a): str(b) for a, b in label_list[k].items()},
                    name=name_list[k] or "") for k in range(n)]
        requests = [self._request(scene_list[k], overrides[k], name_list[k], label_list[k],
                                  priority, force, ids[k], info) for k in range(n)]
        for start in range(0, n, batch_size):
            self._submit_batch(jobs, requests, list(range(start, min(n, start + batch_size))),
                               invalid, retries)
        return jobs

    def _mark_invalid(self, job: Job, message: str, violations: Sequence[FieldViolation]) -> None:
        job.state = INVALID
        job.error = JobError("invalid_scene", message, violations=tuple(violations))

    def _submit_batch(self, jobs: List[Job], requests: List[Any], indices: List[int], invalid: str,
                      retries: int) -> None:
        while indices:
            batch = service_pb2.SubmitJobsRequest(jobs=[requests[k] for k in indices])
            resp = None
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
                    break
            if resp is None:
                continue
            for k, r in zip(indices, resp.jobs):
                jobs[k]._update(r.job)
                jobs[k].cached = r.cached
                jobs[k].duplicate_request = r.duplicate_request
            return

    @staticmethod
    def _blame(err: SegfillError, indices: List[int]) -> Dict[int, List[FieldViolation]]:
        """{position in batch: [violations]} of the refused jobs of a batch."""
        bad: Dict[int, List[FieldViolation]] = {}
        for v in err.violations:
            if v.field.startswith("jobs["):
                pos = int(v.field[5:v.field.index("]")])
                rest = v.field[v.field.index("]") + 2:]
                bad.setdefault(pos, []).append(FieldViolation(rest, v.reason))
        if not bad and len(indices) == 1:
            bad[0] = err.violations or [FieldViolation("", err.message)]
        return bad

    def get(self, job: JobRef) -> Job:
        """Refreshes a Job (or reads one by id) from the server; the Job."""
        if isinstance(job, JobResult):
            job = job.job
        if not isinstance(job, Job):
            return Job.from_proto(self._get_job(int(job)))
        if job.id is not None and not job.done:
            job._update(self._get_job(job.id))
        return job

    def cancel(self, job: JobRef) -> Job:
        """Cancels a queued or running job; the Job."""
        j = self._call("CancelJob", service_pb2.CancelJobRequest(job_id=_job_id(job)))
        if isinstance(job, Job):
            job._update(j)
            return job
        return Job.from_proto(j)

    def list_jobs(self, states: Iterable[str] = (), labels: Optional[Mapping[str, str]] = None,
                  name: str = "", owner: str = "", limit: Optional[int] = None) -> List[Job]:
        """Jobs (submissions), newest first, filtered like `segfill list`.

        states: plain words ("completed", "running", ...); labels: all must
        match. The result can be passed to results() and wait().
        """
        out: List[Job] = []
        token = ""
        state_values = [service_pb2.JobState.Value("JOB_STATE_" + s.upper()) for s in states]
        while True:
            req = service_pb2.ListJobsRequest(
                states=state_values, labels=dict(labels or {}), name=name, owner=owner,
                page_size=min(limit or 1000, 1000), page_token=token)
            resp = self._call("ListJobs", req)
            out.extend(Job.from_proto(j) for j in resp.jobs)
            token = resp.next_page_token
            if not token or (limit and len(out) >= limit):
                return out[:limit] if limit else out

    def label(self, job: JobRef, set: Optional[Mapping[str, Any]] = None,
              remove: Iterable[str] = (), note: Optional[str] = None) -> Job:
        """Sets and removes labels of a job (a submission), and sets its note
        ("" clears it; None leaves it); the job afterwards. Its owner or an admin."""
        req = service_pb2.UpdateJobRequest(
            job_id=_job_id(job), set_labels={str(k): str(v) for k, v in (set or {}).items()},
            remove_labels=[str(k) for k in remove])
        if note is not None:
            req.note = note
        j = self._call("UpdateJob", req)
        if isinstance(job, Job):
            job._update(j)
            return job
        return Job.from_proto(j)

    # -- waiting ---------------------------------------------------------
    def watch(self, job: JobRef, timeout: Optional[float] = None) -> Iterator[Progress]:
        """The progress messages of one job until it ends (WatchJob)."""
        try:
            for message in self._stub.WatchJob(service_pb2.WatchJobRequest(job_id=_job_id(job)),
                                               metadata=self._metadata, timeout=timeout):
                yield Progress.from_proto(message)
        except grpc.RpcError as e:
            raise _error_from_rpc(e) from None

    def wait(self, jobs: Iterable[Job], return_when: str = ALL_COMPLETED,
             progress: Union[None, bool, ProgressCallback] = None,
             timeout: Optional[float] = None) -> Tuple[List[Job], List[Job]]:
        """Waits for all (or any) of `jobs`; (done, pending) lists of Job.

        Each pending job's progress arrives on its own WatchJob stream (at
        most max_streams at once, the others are polled). progress: None,
        True (a line on stderr) or a callable given a WaitProgress on every
        change, and once at the start and the end. Returns without raising
        when `timeout` seconds passed.
        """
        ours = list(jobs)
        if progress is True:
            show: Optional[ProgressCallback] = _Throttled(
                print_progress, 0.2 if sys.stderr.isatty() else 5.0)
        else:
            show = progress or None
        deadline = None if timeout is None else time.monotonic() + timeout

        def finished() -> bool:
            done = sum(1 for j in ours if j.done)
            return done == len(ours) or (return_when == FIRST_COMPLETED and done > 0)

        if show:
            show(WaitProgress.of(ours))
        watchers = _Watchers(self)
        waiting = [j for j in ours if not j.done and j.id is not None]
        streamed: Dict[int, Job] = {}
        last_poll = time.monotonic()
        try:
            while not finished():
                while waiting and len(streamed) < self.max_streams:
                    j = waiting.pop(0)
                    streamed[id(j)] = j
                    watchers.start(j)
                now = time.monotonic()
                if deadline is not None and now >= deadline:
                    break
                if waiting and now - last_poll >= self.poll_interval:
                    for j in waiting:
                        self.get(j)
                    waiting = [j for j in waiting if not j.done]
                    last_poll = now
                    if show:
                        show(WaitProgress.of(ours))
                    continue
                wait_s = self.poll_interval if waiting else 1.0
                if deadline is not None:
                    wait_s = min(wait_s, deadline - now)
                try:
                    job, event = watchers.events.get(timeout=max(0.0, wait_s))
                except queue.Empty:
                    continue
                if isinstance(event, SegfillError):
                    raise event
                if isinstance(event, Progress):
                    job.progress = event
                    if not job.done:
                        job.state = event.state if event.state not in FINAL_STATES else job.state
                else:
                    job._update(event)
                    streamed.pop(id(job), None)
                    if not job.done:  # a stream that ended early: watch again
                        waiting.append(job)
                if show:
                    show(WaitProgress.of(ours, job, event if isinstance(event, Progress) else None))
        finally:
            watchers.stop()
        if show and (finished() or deadline is None):
            show(WaitProgress.of(ours))
        return [j for j in ours if j.done], [j for j in ours if not j.done]

    def wait_all(self, jobs: Iterable[Job], progress: Union[None, bool, ProgressCallback] = None,
                 timeout: Optional[float] = None) -> List[Job]:
        """Waits until every job ended; the jobs. TimeoutError past `timeout` s."""
        done, pending = self.wait(jobs, ALL_COMPLETED, progress=progress, timeout=timeout)
        if pending:
            raise TimeoutError("%d job(s) not done after %s s: %s" % (
                len(pending), timeout, ", ".join(str(j.id) for j in pending[:10])))
        return done

    def as_completed(self, jobs: Iterable[Job], timeout: Optional[float] = None) -> Iterator[Job]:
        """Yields each Job as it ends (any order); TimeoutError past timeout."""
        pending = list(jobs)
        seen = set()
        deadline = None if timeout is None else time.monotonic() + timeout
        while pending:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            done, pending = self.wait(pending, FIRST_COMPLETED, timeout=left)
            for j in done:
                if id(j) not in seen:
                    seen.add(id(j))
                    yield j
            if pending and deadline is not None and time.monotonic() >= deadline:
                raise TimeoutError("%d job(s) still running" % len(pending))

    # -- results ---------------------------------------------------------
    def result(self, job: JobRef) -> JobResult:
        """The result of one job (refreshed from the server when not final)."""
        j = job.job if isinstance(job, JobResult) else job
        if not isinstance(j, Job):
            j = self.get(j)
        elif j.id is not None and not j.done:
            self.get(j)
        if j.ok:
            assert j.id is not None
            r = self._call("GetResult", service_pb2.GetResultRequest(job_id=j.id))
            return JobResult.from_proto(j, r)
        return JobResult(job=j)

    def results(self, jobs: Iterable[JobRef], wait: bool = True,
                progress: Union[None, bool, ProgressCallback] = None,
                timeout: Optional[float] = None) -> List[JobResult]:
        """The results of `jobs` (Job, as from submit_many or list_jobs, or
        ids) in their order, waiting for them first. A job still running
        after `timeout` gives a result with its current state, ok False."""
        items = [j.job if isinstance(j, JobResult) else j for j in jobs]
        as_jobs = [j if isinstance(j, Job) else self.get(j) for j in items]
        if wait:
            self.wait(as_jobs, ALL_COMPLETED, progress=progress, timeout=timeout)
        return [self.result(j) for j in as_jobs]

    def run(self, scenes: Any, overrides: Optional[Sequence[Mapping[str, Any]]] = None,
            progress: Union[None, bool, ProgressCallback] = True, timeout: Optional[float] = None,
            **submit_args: Any) -> List[JobResult]:
        """submit_many + results: the results of a whole design, in order."""
        submit_args.setdefault("invalid", "record")
        jobs = self.submit_many(scenes, overrides=overrides, **submit_args)
        return self.results(jobs, progress=progress, timeout=timeout)

    def table(self, labels: Optional[Mapping[str, str]] = None, by: Sequence[str] = (),
              name: str = "", owner: str = "") -> Any:
        """Mean, standard deviation and count of every I_seg_k and a_ij per
        group of `by` (label names as "label.KEY", or other to_dataframe
        columns) over the completed jobs with `labels`: a pandas DataFrame."""
        from .frame import summarize, to_dataframe

        jobs = self.list_jobs(states=[COMPLETED], labels=labels, name=name, owner=owner)
        return summarize(to_dataframe(self.results(jobs, wait=False)), by)

    # -- artifacts -------------------------------------------------------
    def artifacts(self, job: JobRef) -> List[Artifact]:
        """The files of a job's run (bed, summary, scene, VTK, ...), sorted by path."""
        resp = self._call("ListArtifacts", service_pb2.ListArtifactsRequest(job_id=_job_id(job)))
        return [Artifact.from_proto(a) for a in resp.artifacts]

    def _stream(self, job_id: int, path: str, write: Callable[[bytes], Any]) -> Artifact:
        """Streams one file into `write`, checking its size and SHA-256."""
        digest = hashlib.sha256()
        artifact: Optional[Artifact] = None
        size = 0
        try:
            for chunk in self._stub.FetchArtifact(
                    service_pb2.FetchArtifactRequest(job_id=job_id, path=path),
                    metadata=self._metadata, timeout=None):
                if artifact is None:
                    if not chunk.HasField("artifact"):
                        raise ArtifactError("%s of job %d: the first chunk has no Artifact"
                                            % (path, job_id))
                    artifact = Artifact.from_proto(chunk.artifact)
                if chunk.offset != size:
                    raise ArtifactError("%s of job %d: chunk at offset %d, expected %d"
                                        % (path, job_id, chunk.offset, size))
                digest.update(chunk.data)
                write(chunk.data)
                size += len(chunk.data)
        except grpc.RpcError as e:
            raise _error_from_rpc(e) from None
        if artifact is None:
            raise ArtifactError("%s of job %d: no data" % (path, job_id))
        if size != artifact.size_bytes:
            raise ArtifactError("%s of job %d: %d bytes, the server listed %d"
                                % (path, job_id, size, artifact.size_bytes))
        if digest.hexdigest() != artifact.sha256:
            raise ArtifactError("%s of job %d: SHA-256 %s, the server listed %s"
                                % (path, job_id, digest.hexdigest(), artifact.sha256))
        return artifact

    def fetch_bytes(self, job: JobRef, path: str) -> bytes:
        """One file of a job's run, in memory, checked against its SHA-256."""
        parts: List[bytes] = []
        self._stream(_job_id(job), path, parts.append)
        return b"".join(parts)

    def fetch(self, job: JobRef, out_dir: Union[str, "os.PathLike[str]"],
              paths: Optional[Iterable[str]] = None) -> List[str]:
        """Downloads files of a job's run into out_dir (its subfolders kept);
        the local paths. paths: Artifact paths (default: every file). Each
        file is written to a temporary file next to it, checked against its
        SHA-256 and size while written, then renamed into place; a file that
        does not match raises ArtifactError and leaves nothing behind."""
        job_id = _job_id(job)
        wanted = list(paths) if paths is not None else [a.path for a in self.artifacts(job_id)]
        root = os.path.abspath(os.fspath(out_dir))
        written = []
        for path in wanted:
            target = os.path.normpath(os.path.join(root, *path.split("/")))
            if os.path.isabs(path) or not target.startswith(root + os.sep):
                raise ValueError("artifact path %r leaves %s" % (path, root))
            os.makedirs(os.path.dirname(target), exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(target) + ".",
                                       suffix=".part", dir=os.path.dirname(target))
            try:
                with os.fdopen(fd, "wb") as f:
                    self._stream(job_id, path, f.write)
                    f.flush()
                    os.fsync(f.fileno())
                os.chmod(tmp, 0o644 & ~_umask())
                os.replace(tmp, target)
            except BaseException:
                try:
                    os.unlink(tmp)
                except OSError:
                    pass
                raise
            written.append(target)
        return written

    def scene(self, job: JobRef) -> "scene_pb2.Scene":
        """The scene a job ran (its scene.json artifact, canonical JSON)."""
        job_id = _job_id(job)
        paths = [a.path for a in self.artifacts(job_id) if a.kind == "scene"]
        path = "scene.json" if "scene.json" in paths or not paths else paths[0]
        text = self.fetch_bytes(job_id, path).decode("utf-8")
        try:
            return json_format.Parse(text, scene_pb2.Scene())
        except json_format.ParseError as e:
            raise SceneError("%s of job %d is not a segfill.v1.Scene: %s" % (path, job_id, e)) from None

    def resubmit(self, job: JobRef, changes: Optional[Mapping[str, Any]] = None,
                 name: Optional[str] = None, labels: Optional[Mapping[str, Any]] = None,
                 priority: int = 0, force: bool = False) -> Job:
        """Submits a job's scene again with `changes` ({path: value}, paths as
        in overrides: "chute.feed_velocity", "materials[0].alpha"); the new
        Job. name and labels default to the original's."""
        original = self.get(job.job if isinstance(job, JobResult) else job)
        scene = apply_overrides(_scene_dict(self.scene(original)), changes)
        return self.submit(scene, name=name if name is not None else original.name or None,
                           labels=labels if labels is not None else dict(original.labels),
                           priority=priority, force=force)


def _scene_dict(scene: "scene_pb2.Scene") -> Dict[str, Any]:
    return json_format.MessageToDict(scene, preserving_proto_field_name=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _label(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def connect(address: Optional[str] = None, token: Optional[str] = None, tls: Optional[bool] = None,
            ca: Optional[str] = None, server_name: Optional[str] = None, user: Optional[str] = None,
            timeout: float = 60.0, check: bool = True,
            max_message_bytes: int = _DEFAULT_MAX_MESSAGE) -> Client:
    """Connects to segfilld; a Client.

    address: HOST:PORT (default $SEGFILL_SERVER, else localhost:50051).
    token: bearer token (default $SEGFILL_TOKEN); required when the server
    has a tokens file. tls: True for TLS with the system roots, or give `ca`
    (a PEM file, default $SEGFILL_CA) to trust that certificate; server_name
    overrides the name checked against the certificate. check: call
    GetServerInfo now, so a wrong address or token fails here.
    """
    address = address or os.environ.get("SEGFILL_SERVER") or "localhost:50051"
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError("server address %r: expected HOST:PORT, e.g. localhost:50051" % address)
    token = token if token is not None else os.environ.get("SEGFILL_TOKEN")
    ca = ca if ca is not None else os.environ.get("SEGFILL_CA")
    options: List[Tuple[str, Any]] = [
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


__all__ = [
    "ALL_COMPLETED", "ArtifactError", "CLIENT_VERSION", "Client", "FIRST_COMPLETED", "JobRef",
    "ProgressCallback", "SegfillError", "client_info", "connect", "print_progress",
]
