#!/usr/bin/env python3
"""Prints the study rows for engine/accuracy.cc (kStudy) from OUT/results.json:
per (rayleigh_fraction, stiffness_scale, restitution_tolerance), the mean over
the materials run at it of the mean |dI_seg| and |da| from each material's
finest run, the largest overlap ratio, and the seed noise (std over seeds,
mean over classes / indices and materials)."""
import json
import statistics
import sys

res = json.load(open(sys.argv[1]))
noise_i = statistics.mean(n["iseg_std_mean"] for n in res["noise"].values())
noise_a = statistics.mean(n["a_std_mean"] for n in res["noise"].values())
groups = {}
for r in res["rows"]:
    groups.setdefault((r["f"], r["s"], r["tol"]), []).append(r)
for (f, s, tol), rows in sorted(groups.items(), key=lambda kv: (-kv[0][1], kv[0][2], kv[0][0])):
    di = statistics.mean(r["d_iseg_mean"] for r in rows)
    da = statistics.mean(r["d_a_mean"] for r in rows)
    ov = max(r["max_overlap"] for r in rows)
    refs = sum(1 for r in rows if r["reference"])
    print("    {%g, %g, %g, %.2f, %.3f, %.3f, %d, %d},  // %s" % (
        f, s, tol, di, da, ov, len(rows), refs, ", ".join(sorted(r["material"] for r in rows))))
print("// noise: iseg %.2f a %.3f" % (noise_i, noise_a))
