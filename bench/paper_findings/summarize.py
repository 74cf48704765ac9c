#!/usr/bin/env python3
"""Summarise the paper-findings study (bench/paper_findings/run_study.sh).

For every run directory MATERIAL-seedN under OUT_DIR reads summary.json (the
engine's segregation analysis: I_seg per class, a_ij per range) and bed.csv
(the angle of repose of the free surface), then prints per material the mean
and spread over seeds and the paper's qualitative findings as checks.

Angle of repose: the bed's top surface (highest particle top per x bin, 12
bins), least-squares line over the bins between 15 % and 85 % of the
container width (the chute feeds at x = 0..0.03 m, the pile falls towards
x_max); the angle is atan of minus the slope.
With --segregation FILE the indices come from FILE in each run directory, a
`segfill analyze BED --json` output (e.g. with --normalization total), in
place of summary.json's analysis.
Column composition: the number share of each size class among the particles
of each x column (bed.csv, the analysis's columns and class edges), which no
column's height enters, unlike the C-bar of either normalisation.
Usage: summarize.py OUT_DIR [--segregation FILE] [--json]
"""
import csv
import glob
import json
import math
import os
import statistics
import sys

MATERIALS = ["glass-beads", "ise-sand", "alumina"]
# the pairs tabulated: the neighbours and the extreme pair (1,5) of F3
PAIRS = [(1, 2), (2, 3), (3, 4), (4, 5), (1, 5)]
# what "almost 0" is taken to mean for a2 (F4); the paper gives no number
ALMOST_ZERO = 0.05


def angle_of_repose(bed_csv, x_max):
    bins = 12
    top = [None] * bins
    with open(bed_csv) as f:
        for row in csv.DictReader(f):
            x, z, d = float(row["x"]), float(row["z"]), float(row["d"])
            k = min(bins - 1, max(0, int(x / x_max * bins)))
            h = z + 0.5 * d
            top[k] = h if top[k] is None else max(top[k], h)
    pts = [((k + 0.5) * x_max / bins, top[k]) for k in range(bins)
           if top[k] is not None and 0.15 <= (k + 0.5) / bins <= 0.85]
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    mz = sum(p[1] for p in pts) / n
    slope = sum((p[0] - mx) * (p[1] - mz) for p in pts) / sum((p[0] - mx) ** 2 for p in pts)
    return math.degrees(math.atan(-slope))


def column_composition(bed_csv, seg):
    """% of each column's particles in each class: [column][class]"""
    edges = [c["d_high"] for c in seg["classes"]][:-1]
    columns, x_min, x_max = seg["x_sections"], seg["x_min"], seg["x_max"]
    n = [[0] * (len(edges) + 1) for _ in range(columns)]
    with open(bed_csv) as f:
        for row in csv.DictReader(f):
            x, d = float(row["x"]), float(row["d"])
            k = min(columns - 1, max(0, int((x - x_min) / (x_max - x_min) * columns)))
            n[k][sum(1 for e in edges if d >= e)] += 1
    return [[100.0 * c / max(1, sum(col)) for c in col] for col in n]


def read_run(d, segregation_file=None):
    with open(os.path.join(d, "summary.json")) as f:
        rep = json.load(f)
    seg = rep["segregation"]
    if segregation_file:
        with open(os.path.join(d, segregation_file)) as f:
            seg = json.load(f)
    out = {"iseg": {}, "a1": {}, "a2": {}, "c_first": {}, "c_last": {}}
    for k, c in enumerate(seg["classes"], start=1):
        if "segregation_index" in c:
            out["iseg"][k] = c["segregation_index"]
        mc = c.get("mean_concentration", [])
        if mc:
            out["c_first"][k] = mc[0]
            out["c_last"][k] = mc[-1]
    for p in seg["percolation"]:
        if "a" not in p:
            continue
        key = (p["i"], p["j"])
        (out["a1"] if p["first"] == 1 else out["a2"])[key] = p["a"]
    out["angle"] = angle_of_repose(os.path.join(d, "bed.csv"), seg["x_max"])
    share = column_composition(os.path.join(d, "bed.csv"), seg)
    out["share_first"] = {k: share[0][k - 1] for k in range(1, len(share[0]) + 1)}
    out["share_last"] = {k: share[-1][k - 1] for k in range(1, len(share[0]) + 1)}
    out["particles"] = float(rep["summary"]["particles"])
    out["energy_error"] = rep["summary"]["energy"]["relative_error"]
    out["at_rest"] = 1.0 if rep["summary"]["end_reason"] == "at_rest" else 0.0
    out["simulated_time"] = float(rep["summary"]["simulated_time"])
    return out


def stats(values):
    values = [v for v in values if v is not None]
    if not values:
        return None, None, 0
    m = statistics.mean(values)
    s = statistics.stdev(values) if len(values) > 1 else 0.0
    return m, s, len(values)


def fmt(m, s):
    return "   n/a   " if m is None else f"{m:7.2f}±{s:4.2f}"


def main():
    out_dir = sys.argv[1]
    segregation_file = None
    if "--segregation" in sys.argv:
        segregation_file = sys.argv[sys.argv.index("--segregation") + 1]
    runs = {m: [read_run(d, segregation_file) for d in sorted(glob.glob(os.path.join(out_dir, m + "-seed*")))
                if os.path.isfile(os.path.join(d, "summary.json"))] for m in MATERIALS}
    table = {}
    for m in MATERIALS:
        r = runs[m]
        row = {"runs": len(r)}
        for k in range(1, 6):
            row[f"iseg{k}"] = stats([x["iseg"].get(k) for x in r])
            row[f"cfirst{k}"] = stats([x["c_first"].get(k) for x in r])
            row[f"clast{k}"] = stats([x["c_last"].get(k) for x in r])
            row[f"sharefirst{k}"] = stats([x["share_first"].get(k) for x in r])
            row[f"sharelast{k}"] = stats([x["share_last"].get(k) for x in r])
        for pair in PAIRS:
            row[f"a1{pair}"] = stats([x["a1"].get(pair) for x in r])
            row[f"a2{pair}"] = stats([x["a2"].get(pair) for x in r])
        row["angle"] = stats([x["angle"] for x in r])
        row["energy_error"] = stats([x["energy_error"] for x in r])
        row["particles"] = stats([x["particles"] for x in r])
        # the share of runs that came to rest (the rest: max_time) and when
        row["at_rest"] = stats([x["at_rest"] for x in r])
        row["simulated_time"] = stats([x["simulated_time"] for x in r])
        table[m] = row
    if "--json" in sys.argv:
        print(json.dumps(table, indent=1, default=str))
        return
    print("mean ± std over seeds (runs: " + ", ".join(f"{m} {table[m]['runs']}" for m in MATERIALS) + ")")
    keys = [f"iseg{k}" for k in range(1, 6)] + [f"cfirst{k}" for k in (1, 5)] + [f"clast{k}" for k in (1, 5)]
    keys += [f"sharefirst{k}" for k in (1, 5)] + [f"sharelast{k}" for k in (1, 5)]
    keys += [f"a1{p}" for p in PAIRS]
    keys += [f"a2{p}" for p in PAIRS] + ["angle", "energy_error", "particles", "at_rest", "simulated_time"]
    print(f"{'':16}" + "".join(f"{m:>16}" for m in MATERIALS))
    for key in keys:
        print(f"{key:16}" + "".join(f"{fmt(*table[m][key][:2]):>16}" for m in MATERIALS))

    def mean(m, key):
        return table[m][key][0]

    def order(key):
        v = [mean(m, key) for m in MATERIALS]
        return None not in v and v[0] < v[1] < v[2]

    def known(m, *keys):
        return all(mean(m, k) is not None for k in keys)

    def spread(key):
        """the range of the materials' means of key (None: a material lacks it)"""
        v = [mean(m, key) for m in MATERIALS]
        return None if None in v else max(v) - min(v)

    print("\nthe paper's findings (docs/validation.md, 'The paper's findings'):")
    irregular = MATERIALS[1:]
    checks = [
        ("F1  Dp1 richer below the chute than at the far end (all materials)",
         all(known(m, "cfirst1", "clast1") and mean(m, "cfirst1") > mean(m, "clast1")
             for m in MATERIALS)),
        ("F1  Dp5 richer at the far end than below the chute (irregular particles)",
         all(known(m, "cfirst5", "clast5") and mean(m, "clast5") > mean(m, "cfirst5")
             for m in irregular)),
        ("F1  Dp5's share of the far-end column above its share below the chute (all materials)",
         all(known(m, "sharefirst5", "sharelast5") and mean(m, "sharelast5") > mean(m, "sharefirst5")
             for m in MATERIALS)),
        ("F1  that share at the far end larger for the irregular particles than for glass beads",
         all(known(m, "sharelast5") for m in MATERIALS) and
         all(mean(m, "sharelast5") > mean("glass-beads", "sharelast5") for m in irregular)),
        ("F2  I_seg(Dp1) grows glass < sand < alumina", order("iseg1")),
        ("F2  I_seg(Dp5) grows glass < sand < alumina", order("iseg5")),
        ("F2  I_seg(Dp3), I_seg(Dp4) differ less between materials than Dp1 and Dp5",
         spread("iseg3") is not None and spread("iseg4") is not None and
         max(spread("iseg3"), spread("iseg4")) < min(spread("iseg1") or 0, spread("iseg5") or 0)),
        ("F3  a1(1,2) > a1(2,3) (all materials)",
         all(known(m, "a1(1, 2)", "a1(2, 3)") and mean(m, "a1(1, 2)") > mean(m, "a1(2, 3)")
             for m in MATERIALS)),
        ("F3  a1(1,5) larger for the irregular particles than for glass beads",
         all(known(m, "a1(1, 5)") for m in MATERIALS) and
         all(mean(m, "a1(1, 5)") > mean("glass-beads", "a1(1, 5)") for m in irregular)),
        ("F4  a2(4,5) of glass beads below those of the irregular particles",
         all(known(m, "a2(4, 5)") for m in MATERIALS) and
         all(mean(m, "a2(4, 5)") > mean("glass-beads", "a2(4, 5)") for m in irregular)),
        (f"F4  a2 of glass beads 'almost 0': |a2(i,j)| < {ALMOST_ZERO} for every pair",
         all(mean("glass-beads", f"a2{p}") is not None and
             abs(mean("glass-beads", f"a2{p}")) < ALMOST_ZERO for p in PAIRS)),
        ("F5  a2 > a1 for the coarse pairs (3,4) and (4,5) of the irregular particles",
         all(known(m, f"a1{p}", f"a2{p}") and mean(m, f"a2{p}") > mean(m, f"a1{p}")
             for m in irregular for p in [(3, 4), (4, 5)])),
        ("    angle of repose grows with alpha", order("angle")),
    ]
    for text, ok in checks:
        print(f"  {'holds ' if ok else 'FAILS '} {text}")


if __name__ == "__main__":
    main()
