"""segfill_client: scripted designs of experiments against segfilld.

    import segfill_client as sf
    c = sf.connect("localhost:50051")                  # token=, tls=/ca= off loopback
    base = sf.load_scene("scenes/demo-glass-beads.json")
    jobs = c.submit_many(base, overrides=[{"materials[0].alpha": a} for a in (1e-6, 4e-6)])
    results = c.results(jobs, progress=True)           # waits on WatchJob streams
    df = sf.to_dataframe(results)                      # I_seg_k, a_i_j[first-last], n_k, ...
    c.fetch(jobs[0], "out/")                           # bed.csv, summary.json, scene.json, VTK

Install with `pip install --no-build-isolation --no-deps ./client/python`
(client/python/README.md); the gRPC stubs are generated into the package
(segfill.v1) when it is built.
"""

from ._version import __version__
from .client import (ALL_COMPLETED, CLIENT_VERSION, FIRST_COMPLETED, ArtifactError, Client,
                     SegfillError, client_info, connect, print_progress)
from .data import (CANCELLED, COMPLETED, FAILED, FINAL_STATES, INVALID, QUEUED, RUNNING, Artifact,
                   ClientInfo, FieldViolation, Job, JobError, JobResult, Percolation, Progress,
                   Provenance, SizeClass, WaitProgress, count_key, low_count_key, percolation_key,
                   plain, segregation_key)
from .frame import summarize, to_dataframe, value_columns
from .scene import SceneError, apply_overrides, get_path, load_scene, parse_path, set_path, to_proto
from .table import format_table

__all__ = [
    "ALL_COMPLETED", "Artifact", "ArtifactError", "CANCELLED", "CLIENT_VERSION", "COMPLETED",
    "Client", "ClientInfo", "FAILED", "FINAL_STATES", "FIRST_COMPLETED", "FieldViolation",
    "INVALID", "Job", "JobError", "JobResult", "Percolation", "Progress", "Provenance", "QUEUED",
    "RUNNING", "SceneError", "SegfillError", "SizeClass", "WaitProgress", "__version__",
    "apply_overrides", "client_info", "connect", "count_key", "format_table", "get_path",
    "load_scene", "low_count_key", "parse_path", "percolation_key", "plain", "print_progress",
    "segregation_key", "set_path", "summarize", "to_dataframe", "to_proto", "value_columns",
]
