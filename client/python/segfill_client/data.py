"""Typed plain data of the API: jobs, progress, results, artifacts.

Numbers are Python numbers (int64 as int), enum values plain lowercase words
("completed", "row"), unset optional values None. The key names of the
per-class and percolation values are those of the CLI and the database:

    I_seg_{k}                 I_seg of size class k (1-based, 1 = finest), %
    a_{i}_{j}[{first}-{last}] percolation index a_ij over positions first..last
    n_{k}                     particles of class k in the analysed bed
    low_count_{k}             class k has fewer than min_class_count particles
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Tuple

from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message

# Job states as plain words; "invalid" is a submission the server refused.
QUEUED = "queued"
RUNNING = "running"
COMPLETED = "completed"
FAILED = "failed"
CANCELLED = "cancelled"
INVALID = "invalid"
FINAL_STATES: Tuple[str, ...] = (COMPLETED, FAILED, CANCELLED, INVALID)


def segregation_key(k: int) -> str:
    """The name of I_seg of size class k (1-based): "I_seg_3"."""
    return "I_seg_%d" % k


def percolation_key(i: int, j: int, first: int, last: int) -> str:
    """The name of a_ij over positions first..last: "a_2_1[1-7]"."""
    return "a_%d_%d[%d-%d]" % (i, j, first, last)


def count_key(k: int) -> str:
    """The name of the particle count of size class k (1-based): "n_3"."""
    return "n_%d" % k


def low_count_key(k: int) -> str:
    """The name of the low-count flag of size class k (1-based): "low_count_3"."""
    return "low_count_%d" % k


_CAMEL = re.compile(r"(?<!^)(?=[A-Z])")


def enum_word(enum_type: Any, value: int) -> str:
    """An enum value as a plain word: JOB_STATE_COMPLETED -> "completed"."""
    name = enum_type.values_by_number[value].name if value in enum_type.values_by_number else str(value)
    prefix = _CAMEL.sub("_", enum_type.name).upper() + "_"
    if name.startswith(prefix):
        name = name[len(prefix):]
    return name.lower()


def _scalar(fd: FieldDescriptor, value: Any) -> Any:
    if fd.type == FieldDescriptor.TYPE_ENUM:
        return enum_word(fd.enum_type, value)
    if fd.type == FieldDescriptor.TYPE_MESSAGE:
        return plain(value)
    return value


def plain(message: Message) -> Dict[str, Any]:
    """A message as a dict of every field: numbers as numbers, enums as words,
    unset optional fields and messages as None, maps as dicts."""
    out: Dict[str, Any] = {}
    for fd in message.DESCRIPTOR.fields:
        value = getattr(message, fd.name)
        if fd.label == FieldDescriptor.LABEL_REPEATED:
            if fd.message_type is not None and fd.message_type.GetOptions().map_entry:
                vfd = fd.message_type.fields_by_name["value"]
                out[fd.name] = {k: _scalar(vfd, v) for k, v in value.items()}
            else:
                out[fd.name] = [_scalar(fd, v) for v in value]
        elif fd.has_presence and not message.HasField(fd.name):
            out[fd.name] = None
        else:
            out[fd.name] = _scalar(fd, value)
    return out


@dataclass(frozen=True)
class FieldViolation:
    """One reason a scene or request was refused: field path and reason."""

    field: str
    reason: str


@dataclass(frozen=True)
class JobError:
    """Why a job did not complete: the engine's RunError, "cancelled", or
    "invalid_scene" with the violations of a refused submission."""

    code: str
    message: str
    step: int = 0
    particle: int = -1
    quantity: str = ""
    violations: Tuple[FieldViolation, ...] = ()


@dataclass(frozen=True)
class Progress:
    """Where a job stands (JobProgress): fraction of the expected simulated
    time in [0, 1], phase "queued", "feeding", "settling" or "finished"."""

    job_id: int = 0
    state: str = QUEUED
    phase: str = ""
    fraction: float = 0.0
    simulated_time: float = 0.0  # s
    particles_released: int = 0
    particles_total: int = 0
    steps_per_second: float = 0.0
    eta_seconds: float = 0.0  # wall s
    step: int = 0

    @classmethod
    def from_proto(cls, p: Message) -> "Progress":
        from ._stubs import service_pb2

        return cls(job_id=p.job_id, state=enum_word(service_pb2.JobState.DESCRIPTOR, p.state),
                   phase=p.phase, fraction=p.fraction, simulated_time=p.simulated_time,
                   particles_released=p.particles_released, particles_total=p.particles_total,
                   steps_per_second=p.steps_per_second, eta_seconds=p.eta_seconds, step=p.step)


@dataclass(frozen=True)
class ClientInfo:
    """The client that submitted a job, as it described itself."""

    version: str = ""
    command_line: str = ""
    host: str = ""
    os_user: str = ""


@dataclass(frozen=True)
class Provenance:
    """What produced a job's result; parent_job_id 0 = none known."""

    engine_version: str = ""
    engine_commit: str = ""
    host: str = ""
    parent_job_id: int = 0


@dataclass(frozen=True)
class Artifact:
    """One file of a job's run: path relative to the job's artifact folder."""

    path: str
    kind: str
    size_bytes: int
    sha256: str
    content_type: str

    @classmethod
    def from_proto(cls, a: Message) -> "Artifact":
        return cls(path=a.path, kind=a.kind, size_bytes=a.size_bytes, sha256=a.sha256,
                   content_type=a.content_type)


@dataclass(frozen=True)
class SizeClass:
    """One size class of the analysed bed; k is 1-based (1 = finest)."""

    k: int
    d_low: float  # m
    d_high: float  # m
    count: int
    segregation_index: Optional[float]  # I_seg, %; None for an empty class
    low_count: bool
    rows_used: int
    mean_concentration: Tuple[float, ...]  # Cbar_k(x) per column, %
    counts: Tuple[int, ...]  # n_k(x, z), row-major [x * z_sections + z]

    @property
    def key(self) -> str:
        return segregation_key(self.k)


@dataclass(frozen=True)
class Percolation:
    """One percolation index a_ij over positions first..last (1-based)."""

    i: int
    j: int
    first: int
    last: int
    a: Optional[float]  # None when fewer than two positions are usable (reason)
    points: int
    reason: str
    low_count: bool

    @property
    def key(self) -> str:
        return percolation_key(self.i, self.j, self.first, self.last)


@dataclass(eq=False)
class Job:
    """A submission (or one refused at submission, state "invalid").

    index: its position in the submission (-1 for a job read by id);
    overrides: the overrides it was submitted with. The rest is as of the
    last refresh from the server. A submission the cache answered has
    result_job_id set: its state, progress and result are that job's.
    """

    index: int = -1
    id: Optional[int] = None
    name: str = ""
    labels: Dict[str, str] = field(default_factory=dict)
    overrides: Dict[str, Any] = field(default_factory=dict)
    state: str = QUEUED
    progress: Progress = field(default_factory=Progress)
    error: Optional[JobError] = None
    cached: bool = False
    duplicate_request: bool = False
    attempts: int = 0
    owner: str = ""
    priority: int = 0
    note: str = ""
    result_job_id: int = 0
    scene_sha256: str = ""
    cache_key: str = ""
    engine_version: str = ""
    client_request_id: str = ""
    submitted_at_ms: int = 0  # Unix time, ms
    started_at_ms: int = 0
    finished_at_ms: int = 0
    forced: bool = False
    client: ClientInfo = field(default_factory=ClientInfo)
    provenance: Provenance = field(default_factory=Provenance)

    @property
    def done(self) -> bool:
        return self.state in FINAL_STATES

    @property
    def ok(self) -> bool:
        return self.state == COMPLETED

    @property
    def run_job_id(self) -> Optional[int]:
        """The job whose run is this submission's result."""
        return self.result_job_id or self.id

    def _update(self, job: Message) -> None:
        from ._stubs import service_pb2

        self.id = job.id
        self.name = job.name
        self.labels = dict(job.labels)
        self.state = enum_word(service_pb2.JobState.DESCRIPTOR, job.state)
        self.progress = Progress.from_proto(job.progress)
        self.attempts = job.attempts
        self.owner = job.owner
        self.priority = job.priority
        self.note = job.note
        self.result_job_id = job.result_job_id
        self.scene_sha256 = job.scene_sha256
        self.cache_key = job.cache_key
        self.engine_version = job.engine_version
        self.client_request_id = job.client_request_id
        self.submitted_at_ms = job.submitted_at_ms
        self.started_at_ms = job.started_at_ms
        self.finished_at_ms = job.finished_at_ms
        self.forced = job.forced
        c = job.client
        self.client = ClientInfo(c.version, c.command_line, c.host, c.os_user)
        p = job.provenance
        self.provenance = Provenance(p.engine_version, p.engine_commit, p.host, p.parent_job_id)
        self.error = None
        if job.HasField("error"):
            e = job.error
            self.error = JobError(e.code, e.message, e.step, e.particle, e.quantity)
        if self.state == FAILED and self.error is None:
            self.error = JobError("failed", "the job failed")
        if self.state == CANCELLED and self.error is None:
            self.error = JobError("cancelled", "the job was cancelled")

    @classmethod
    def from_proto(cls, job: Message, index: int = -1) -> "Job":
        out = cls(index=index)
        out._update(job)
        return out

    def __repr__(self) -> str:
        return "Job(index=%d, id=%s, state=%s)" % (self.index, self.id, self.state)


@dataclass(eq=False)
class JobResult:
    """The result of one job: its analysis and run statistics, or (ok False)
    the error. values() flattens it to the I_seg_k, a_i_j[first-last], n_k and
    low_count_k keys."""

    job: Job
    classes: List[SizeClass] = field(default_factory=list)
    percolation: List[Percolation] = field(default_factory=list)
    x_sections: int = 0
    z_sections: int = 0
    x_min: float = 0.0  # m
    x_max: float = 0.0  # m
    z_bottom: float = 0.0  # m
    z_top: float = 0.0  # m
    normalization: str = ""
    min_class_count: int = 0
    summary: Optional[Dict[str, Any]] = None  # RunSummary, plain
    estimate: Optional[Dict[str, Any]] = None  # JobEstimate with the actual cost, plain
    bed_sha256: Optional[str] = None
    bed_file: Optional[str] = None
    bed_particles: int = 0
    run_job_id: Optional[int] = None
    artifacts: List[Artifact] = field(default_factory=list)

    # the job's fields, for convenience
    @property
    def job_id(self) -> Optional[int]:
        return self.job.id

    @property
    def index(self) -> int:
        return self.job.index

    @property
    def name(self) -> str:
        return self.job.name

    @property
    def labels(self) -> Dict[str, str]:
        return self.job.labels

    @property
    def overrides(self) -> Dict[str, Any]:
        return self.job.overrides

    @property
    def state(self) -> str:
        return self.job.state

    @property
    def ok(self) -> bool:
        return self.job.ok

    @property
    def cached(self) -> bool:
        return self.job.cached or bool(self.job.result_job_id)

    @property
    def error(self) -> Optional[JobError]:
        return self.job.error

    @property
    def i_seg(self) -> Dict[str, Optional[float]]:
        """{"I_seg_1": %, ...}; None for an empty class."""
        return {c.key: c.segregation_index for c in self.classes}

    @property
    def a(self) -> Dict[str, Optional[float]]:
        """{"a_2_1[1-7]": a, ...}; None where a fit was impossible."""
        return {p.key: p.a for p in self.percolation}

    @property
    def counts(self) -> Dict[str, int]:
        """{"n_1": particles, ...}."""
        return {count_key(c.k): c.count for c in self.classes}

    @property
    def low_count_classes(self) -> List[int]:
        """The 1-based classes with fewer than min_class_count particles."""
        return [c.k for c in self.classes if c.low_count]

    def values(self) -> Dict[str, Any]:
        """Every I_seg_k, a_i_j[first-last], n_k and low_count_k, in that order."""
        out: Dict[str, Any] = dict(self.i_seg)
        out.update(self.a)
        out.update(self.counts)
        out.update({low_count_key(c.k): c.low_count for c in self.classes})
        return out

    @classmethod
    def from_proto(cls, job: Job, result: Message) -> "JobResult":
        seg = result.segregation
        classes = [SizeClass(k=k + 1, d_low=c.d_low, d_high=c.d_high, count=c.count,
                             segregation_index=c.segregation_index if c.HasField("segregation_index")
                             else None,
                             low_count=c.low_count, rows_used=c.rows_used,
                             mean_concentration=tuple(c.mean_concentration), counts=tuple(c.counts))
                   for k, c in enumerate(seg.classes)]
        perc = [Percolation(i=p.i, j=p.j, first=p.first, last=p.last,
                            a=p.a if p.HasField("a") else None, points=p.points, reason=p.reason,
                            low_count=p.low_count)
                for p in seg.percolation]
        return cls(job=job, classes=classes, percolation=perc, x_sections=seg.x_sections,
                   z_sections=seg.z_sections, x_min=seg.x_min, x_max=seg.x_max,
                   z_bottom=seg.z_bottom, z_top=seg.z_top, normalization=seg.normalization,
                   min_class_count=seg.min_class_count, summary=plain(result.summary),
                   estimate=plain(result.estimate) if result.HasField("estimate") else None,
                   bed_sha256=result.bed_sha256, bed_file=result.bed_file,
                   bed_particles=result.bed_particles,
                   run_job_id=result.run_job_id or job.run_job_id,
                   artifacts=[Artifact.from_proto(a) for a in result.artifacts])

    def as_dict(self) -> Dict[str, Any]:
        """Plain nested data (for JSON): the job, the values and the summary."""
        from dataclasses import asdict

        out: Dict[str, Any] = {
            "index": self.index, "job_id": self.job_id, "name": self.name,
            "labels": dict(self.labels), "overrides": dict(self.overrides), "state": self.state,
            "ok": self.ok, "cached": self.cached,
            "error": asdict(self.error) if self.error else None,
        }
        out.update(self.values())
        out.update({"min_class_count": self.min_class_count, "summary": self.summary,
                    "bed_sha256": self.bed_sha256, "bed_particles": self.bed_particles,
                    "run_job_id": self.run_job_id})
        return out

    def __repr__(self) -> str:
        return "JobResult(job_id=%s, state=%s)" % (self.job_id, self.state)


@dataclass(frozen=True)
class WaitProgress:
    """What wait() gives its progress callback on every change: counts per
    state, the mean fraction done and the longest eta of the running jobs;
    job and progress are the job that changed and its message (None for the
    first and last call)."""

    total: int
    done: int
    queued: int
    running: int
    completed: int
    failed: int
    cancelled: int
    invalid: int
    fraction: float
    eta_seconds: float  # wall s
    jobs: Tuple[Job, ...]
    job: Optional[Job] = None
    progress: Optional[Progress] = None

    @classmethod
    def of(cls, jobs: "List[Job] | Tuple[Job, ...]", job: Optional[Job] = None,
           progress: Optional[Progress] = None) -> "WaitProgress":
        counts: Mapping[str, int] = {s: sum(1 for j in jobs if j.state == s)
                                     for s in (QUEUED, RUNNING) + FINAL_STATES}
        fraction = sum(1.0 if j.done else float(j.progress.fraction) for j in jobs)
        eta = max((j.progress.eta_seconds for j in jobs if j.state == RUNNING), default=0.0)
        total = len(jobs)
        return cls(total=total, done=sum(1 for j in jobs if j.done), queued=counts[QUEUED],
                   running=counts[RUNNING], completed=counts[COMPLETED], failed=counts[FAILED],
                   cancelled=counts[CANCELLED], invalid=counts[INVALID],
                   fraction=fraction / total if total else 1.0, eta_seconds=eta,
                   jobs=tuple(jobs), job=job, progress=progress)
