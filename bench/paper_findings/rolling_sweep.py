#!/usr/bin/env python3
"""Tabulate a rolling-resistance sweep (bench/paper_findings/f4-*.json).

Reads every fetched job directory under RESULTS_DIR (segfill fetch N --out
RESULTS_DIR/N: scene.json and summary.json), groups the jobs by their
rolling setting (model, alpha, EPSD rolling friction) and prints, per
setting, the mean and sample standard deviation over seeds of I_seg per
size class and of the percolation indices a(1,2) over cross-sections 1-7
and a(3,4), a(4,5) over 7-9 (segfill result's a_i_j[first-last]).

Usage: rolling_sweep.py RESULTS_DIR
"""
import collections
import json
import os
import statistics
import sys

INDICES = ["a_1_2[1-7]", "a_3_4[7-9]", "a_4_5[7-9]"]


def setting(scene):
    material = scene["materials"][0]
    model = scene.get("rolling", {}).get("model", "ROLLING_PAPER")
    if model == "ROLLING_EPSD":
        return f"EPSD, mu_r {material.get('epsd_rolling_friction', 0):g}"
    return f"paper, alpha {material.get('alpha', 0):g} s^2"


def mean_sd(values):
    if len(values) < 2:
        return f"{values[0]:.3g}"
    return f"{statistics.mean(values):.3g} ± {statistics.stdev(values):.2g}"


def main():
    root = sys.argv[1]
    rows = collections.defaultdict(lambda: collections.defaultdict(list))
    for job in sorted(os.listdir(root), key=lambda s: int(s) if s.isdigit() else s):
        with open(os.path.join(root, job, "scene.json")) as f:
            scene = json.load(f)
        with open(os.path.join(root, job, "summary.json")) as f:
            summary = json.load(f)
        row = rows[setting(scene)]
        for k, c in enumerate(summary["segregation"]["classes"], start=1):
            row[f"I_seg_{k}"].append(c["segregation_index"])
        for p in summary["segregation"]["percolation"]:
            key = f"a_{p['i']}_{p['j']}[{p['first']}-{p['last']}]"
            if key in INDICES and p.get("a") is not None:
                row[key].append(p["a"])
        row["seeds"].append(scene["numerics"]["seed"])
        row["overlap"].append(summary["summary"]["max_overlap_ratio"])
    columns = [f"I_seg_{k}" for k in range(1, 6)] + INDICES
    print("| setting | seeds | " + " | ".join(columns) + " | largest overlap / d |")
    print("|---" * (len(columns) + 3) + "|")
    for name, row in rows.items():
        cells = [mean_sd(row[c]) for c in columns]
        print(f"| {name} | {len(row['seeds'])} | " + " | ".join(cells) +
              f" | {100 * max(row['overlap']):.0f} % |")


if __name__ == "__main__":
    main()
