"""Results as pandas DataFrames (pandas is imported only here, when asked for).

    df = sf.to_dataframe(c.results(jobs))         # one row per job
    sf.summarize(df, by=["label.material"])       # mean, std, count per group

Columns of to_dataframe, in this order: index, job_id, run_job_id, name,
state, ok, cached, owner, note, error_code; each override path (its value as
submitted); "label.KEY" for each label; I_seg_k (%, float, NaN for an empty
class), a_i_j[first-last] (float, NaN without a fit), n_k (particles, Int64),
low_count_k (boolean); min_class_count, bed_particles, particles, steps,
simulated_time (s), wall_time (s), end_reason, bed_sha256. k, i and j are
1-based size classes (1 = finest). A job without a result (failed,
cancelled, refused, still running) has NA in the result columns.
"""

from __future__ import annotations

import re
from typing import Any, Dict, Iterable, List, Sequence, Tuple, Union

from .data import Job, JobResult, count_key, low_count_key, percolation_key, segregation_key

_PERCOLATION = re.compile(r"^a_(\d+)_(\d+)\[(\d+)-(\d+)\]$")
_CLASS = re.compile(r"^(I_seg|n|low_count)_(\d+)$")


_CLASS_KEY = {"I_seg": segregation_key, "n": count_key, "low_count": low_count_key}


def _class_order(keys: Iterable[str], prefix: str) -> List[str]:
    found = sorted({int(m.group(2)) for k in keys for m in [_CLASS.match(k)]
                    if m and m.group(1) == prefix})
    return [_CLASS_KEY[prefix](k) for k in found]


def _percolation_order(keys: Iterable[str]) -> List[str]:
    found = sorted({tuple(int(g) for g in m.groups()) for k in keys for m in [_PERCOLATION.match(k)]
                    if m})
    return [percolation_key(*t) for t in found]


def _row(item: Union[Job, JobResult]) -> Dict[str, Any]:
    r = item if isinstance(item, JobResult) else JobResult(job=item)
    j = r.job
    row: Dict[str, Any] = {
        "index": j.index, "job_id": j.id, "run_job_id": r.run_job_id or j.run_job_id,
        "name": j.name, "state": j.state, "ok": j.ok, "cached": r.cached, "owner": j.owner,
        "note": j.note, "error_code": j.error.code if j.error else None,
    }
    for path, value in j.overrides.items():
        row[path] = value
    for key, value in j.labels.items():
        row["label." + key] = value
    row.update(r.values())
    s = r.summary or {}
    row.update({
        "min_class_count": r.min_class_count if r.classes else None,
        "bed_particles": r.bed_particles if r.summary is not None else None,
        "particles": s.get("particles"), "steps": s.get("steps"),
        "simulated_time": s.get("simulated_time"), "wall_time": s.get("wall_time"),
        "end_reason": s.get("end_reason"), "bed_sha256": r.bed_sha256 or None,
    })
    return row


_META = ["index", "job_id", "run_job_id", "name", "state", "ok", "cached", "owner", "note",
         "error_code"]
_STATS = ["min_class_count", "bed_particles", "particles", "steps", "simulated_time", "wall_time",
          "end_reason", "bed_sha256"]
_INTS = {"index", "job_id", "run_job_id", "min_class_count", "bed_particles", "particles", "steps"}
_FLOATS = {"simulated_time", "wall_time"}


def to_dataframe(items: Iterable[Union[Job, JobResult]]) -> Any:
    """One row per job (JobResult, or Job for its metadata only): a pandas DataFrame."""
    import pandas as pd

    rows = [_row(x) for x in items]
    keys: List[str] = []
    seen = set()
    for row in rows:
        for k in row:
            if k not in seen:
                seen.add(k)
                keys.append(k)
    overrides = [k for k in keys if k not in _META and k not in _STATS and not k.startswith(
        "label.") and not _CLASS.match(k) and not _PERCOLATION.match(k)]
    labels = sorted(k for k in keys if k.startswith("label."))
    i_seg = _class_order(keys, "I_seg")
    perc = _percolation_order(keys)
    counts = _class_order(keys, "n")
    low = _class_order(keys, "low_count")
    columns = _META + overrides + labels + i_seg + perc + counts + low + _STATS
    df = pd.DataFrame([{c: row.get(c) for c in columns} for row in rows], columns=columns)
    for c in columns:
        if c in _INTS or c in counts:
            df[c] = df[c].astype("Int64")
        elif c in i_seg or c in perc or c in _FLOATS:
            df[c] = df[c].astype("float64")
        elif c in low or c in ("ok", "cached"):
            df[c] = df[c].astype("boolean")
    return df


def value_columns(df: Any) -> List[str]:
    """The I_seg_k and a_i_j[first-last] columns of a to_dataframe frame."""
    return [c for c in df.columns if c.startswith("I_seg_") or _PERCOLATION.match(c)]


def summarize(df: Any, by: Sequence[str] = ()) -> Any:
    """Per group of the columns `by` (all rows when empty): mean, std and
    count of every I_seg_k and a_i_j[first-last] (NaN values left out), the
    mean particle count n_k and how many jobs flagged class k low_count.
    Columns are (name, statistic) pairs; a "jobs" column counts the rows."""
    import pandas as pd

    values = value_columns(df)
    counts = [c for c in df.columns if _CLASS.match(c) and c.startswith("n_")]
    low = [c for c in df.columns if c.startswith("low_count_")]
    data = df.copy()
    keys: List[str] = list(by)
    if not keys:
        data["group"] = "all"
        keys = ["group"]
    for c in low:
        data[c] = data[c].astype("Int64")
    agg: Dict[str, Tuple[str, ...]] = {}
    for c in values:
        agg[c] = ("mean", "std", "count")
    for c in counts:
        agg[c] = ("mean",)
    for c in low:
        agg[c] = ("sum",)
    grouped = data.groupby(keys, dropna=False, sort=True)
    out = grouped.agg({c: list(v) for c, v in agg.items()}) if agg else pd.DataFrame(
        index=grouped.size().index)
    out[("jobs", "count")] = grouped.size()
    return out
