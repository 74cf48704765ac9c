#!/usr/bin/env python3
"""Table and plot of the accuracy/cost study (study.py's OUT folder).

usage: analyze.py OUT
Writes OUT/table.md, OUT/results.json and OUT/accuracy-cost.svg.

The reference of each material is its finest completed run: the stiffest
scaling, then the smallest time step. Deviations are |X - X_ref| of every
class's I_seg (percentage points) and of every a_ij, of seed 1; the noise is
the spread of the same quantities over the seeds at the seed setting (the
draft preset): the largest and the mean pairwise |difference| (what a
deviation of one run from another must beat) and the standard deviation.
The tolerance table compares each tolerance with the finest one run at the
same material, stiffness and seed.
"""
import json
import math
import os
import statistics
import sys

MATERIALS = ["glass-beads", "ise-sand", "alumina"]
SEED_SETTING = (0.35, 0.001, 0.3)  # study.py DRAFT
CONTROL = (0.099, 0.1)  # study.py: the same physics, a 1 % smaller step
TOL_COLORS = {0.3: "#d62728", 0.1: "#ff7f0e", 0.03: "#1f77b4"}
MAT_LETTER = {"glass-beads": "G", "ise-sand": "S", "alumina": "A"}


def parse(name):
    m, f, s, t, seed = name.split("_")
    return {"material": m, "f": float(f[1:]), "s": float(s[1:]), "tol": float(t[1:]), "seed": int(seed[4:])}


def load(out):
    with open(os.path.join(out, "plan.json")) as fh:
        plan = json.load(fh)
    try:
        with open(os.path.join(out, "rebound.json")) as fh:
            rebound = json.load(fh)
    except OSError:
        rebound = {}
    e_of = {n: v for v in rebound.values() for n in v["runs"]}
    runs = {}
    for name in plan["runs"]:
        src = plan["aliases"].get(name, name)
        d = os.path.join(out, "runs", src)
        try:
            with open(os.path.join(d, "cpu.json")) as fh:
                cpu = json.load(fh)
        except OSError:
            continue
        row = {"name": name, "same_as": src if src != name else "", "cpu": cpu, "rebound": e_of.get(src)}
        row.update(parse(name))
        if cpu["rc"] == 0:
            with open(os.path.join(d, "summary.json")) as fh:
                rep = json.load(fh)
            row["summary"] = rep["summary"]
            row["iseg"] = [c.get("segregation_index") for c in rep["segregation"]["classes"]]
            row["a"] = [p.get("a") for p in rep["segregation"]["percolation"]]
        else:
            with open(os.path.join(d, "stderr.txt")) as fh:
                row["error"] = fh.read().strip().splitlines()[-1:]
        runs[name] = row
    return plan, runs


def diffs(x, y):
    return [abs(a - b) for a, b in zip(x, y) if a is not None and b is not None]


def mean(v):
    return statistics.mean(v) if v else None


def seed_noise(seeds):
    di, da, si, sa = [], [], [], []
    for i in range(len(seeds)):
        for j in range(i + 1, len(seeds)):
            di += diffs(seeds[i]["iseg"], seeds[j]["iseg"])
            da += diffs(seeds[i]["a"], seeds[j]["a"])
    for key, acc in (("iseg", si), ("a", sa)):
        for k in range(len(seeds[0][key]) if seeds else 0):
            v = [s[key][k] for s in seeds if s[key][k] is not None]
            if len(v) >= 2:
                acc.append(statistics.stdev(v))
    return {"seeds": len(seeds), "iseg_max_pair": max(di, default=None), "iseg_mean_pair": mean(di),
            "a_max_pair": max(da, default=None), "a_mean_pair": mean(da),
            "iseg_std_max": max(si, default=None), "a_std_max": max(sa, default=None),
            "iseg_std_mean": mean(si), "a_std_mean": mean(sa),
            "sim_time": [s["summary"]["simulated_time"] for s in seeds]}


def main(out):
    plan, runs = load(out)
    rows, noise, tol_rows = [], {}, []
    for m in MATERIALS:
        mine = [r for r in runs.values() if r["material"] == m and "summary" in r]
        if not mine:
            continue
        ref = max((r for r in mine if r["seed"] == 1),
                  key=lambda r: (r["s"], -r["summary"]["time_step"], r["same_as"] == ""))
        seeds = [r for r in mine if (r["f"], r["s"], r["tol"]) == SEED_SETTING]
        noise[m] = dict(seed_noise(seeds), reference=ref["name"])
        pair = [r for f in CONTROL for r in mine
                if (r["f"], r["s"], r["tol"], r["seed"]) == (f, SEED_SETTING[1], SEED_SETTING[2], 1)]
        if len(pair) == 2:  # same seed, same physics: chaos alone
            dI, dA = diffs(pair[0]["iseg"], pair[1]["iseg"]), diffs(pair[0]["a"], pair[1]["a"])
            noise[m].update(chaos_iseg_mean=mean(dI), chaos_iseg_max=max(dI, default=None),
                            chaos_a_mean=mean(dA), chaos_a_max=max(dA, default=None))
        for r in sorted(mine, key=lambda r: (r["s"], -r["tol"], r["f"])):
            if r["seed"] != 1:
                continue
            s = r["summary"]
            ps = s["particle_steps_per_second"] * s["wall_time"]
            dI, dA = diffs(r["iseg"], ref["iseg"]), diffs(r["a"], ref["a"])
            e = r["rebound"]
            rows.append({
                "material": m, "f": r["f"], "s": r["s"], "tol": r["tol"], "same_as": r["same_as"],
                "time_step": s["time_step"], "steps": int(s["steps"]), "particles": int(s["particles"]),
                "simulated_time": s["simulated_time"], "wall_s": s["wall_time"], "cpu_s": r["cpu"]["cpu_s"],
                "particle_steps": ps, "pss_wall": s["particle_steps_per_second"],
                "pss_cpu": ps / r["cpu"]["cpu_s"] if r["cpu"]["cpu_s"] > 0 else 0.0,
                "max_overlap": s["max_overlap_ratio"], "end": s["end_reason"],
                "rebound_e": e["mean"] if e else None, "rebound_e_min": e["min"] if e else None,
                "rebound_e_input": e["input"] if e else None,
                "iseg": r["iseg"], "a": r["a"],
                "d_iseg_max": max(dI, default=None), "d_iseg_mean": mean(dI),
                "d_a_max": max(dA, default=None), "d_a_mean": mean(dA),
                "reference": r["name"] == ref["name"]})
        # each tolerance against the finest one at the same (f, stiffness), seed 1
        by = {}
        for r in mine:
            if r["seed"] == 1:
                by.setdefault((r["f"], r["s"]), {})[r["tol"]] = r
        for (f, s), t in sorted(by.items(), key=lambda kv: (kv[0][1], kv[0][0])):
            fine = min(t)
            for tol in sorted(t, reverse=True):
                if tol == fine:
                    continue
                a, b = t[tol], t[fine]
                dI, dA = diffs(a["iseg"], b["iseg"]), diffs(a["a"], b["a"])
                tol_rows.append({"material": m, "f": f, "s": s, "tol": tol, "vs_tol": fine,
                                 "d_iseg_mean": mean(dI), "d_iseg_max": max(dI, default=None),
                                 "d_a_mean": mean(dA), "d_a_max": max(dA, default=None),
                                 "d_sim_time": a["summary"]["simulated_time"] - b["summary"]["simulated_time"],
                                 "overlap": a["summary"]["max_overlap_ratio"],
                                 "overlap_fine": b["summary"]["max_overlap_ratio"]})
    failed = [{"name": r["name"], "error": r["error"]} for r in runs.values() if "error" in r]
    cut = {n: c["cut"] for n, c in plan.get("candidates", {}).items() if c.get("cut")}
    cut.update({n: "at run time: " + why for n, why in plan.get("cut_at_runtime", {}).items()})
    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump({"rows": rows, "noise": noise, "tolerance": tol_rows, "failed": failed, "cut": cut,
                   "spent_cpu_s": plan.get("spent_cpu_s")}, fh, indent=1)
    write_table(out, rows, noise, tol_rows, failed, cut)
    plot(out, rows, noise)


def g(v, fmt):
    return "–" if v is None else fmt % v


def write_table(out, rows, noise, tol_rows, failed, cut):
    lines = ["| material | f | E scale | tol | dt (µs) | steps | CPU s | wall s | particle-steps/CPU s "
             "| e rebound (min) | max overlap/d | t_end (s) | max ΔI_seg (pp) | mean ΔI_seg | max Δa | mean Δa |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tag = " (ref)" if r["reference"] else ""
        if r["same_as"]:
            o = parse(r["same_as"])
            tag = " (= f %g)" % o["f"] if o["tol"] == r["tol"] else " (= f %g, tol %g)" % (o["f"], o["tol"])
        lines.append("| %s | %g%s | 1/%d | %g | %.3g | %d | %.1f | %.1f | %.3g | %s (%s) | %.3f | %.2f | %s | %s | %s "
                     "| %s |" % (
                         r["material"], r["f"], tag, round(1 / r["s"]), r["tol"], r["time_step"] * 1e6, r["steps"],
                         r["cpu_s"], r["wall_s"], r["pss_cpu"], g(r["rebound_e"], "%.4f"),
                         g(r["rebound_e_min"], "%.4f"), r["max_overlap"], r["simulated_time"],
                         g(r["d_iseg_max"], "%.2f"), g(r["d_iseg_mean"], "%.2f"), g(r["d_a_max"], "%.3f"),
                         g(r["d_a_mean"], "%.3f")))
    lines += ["", "| material | seeds | mean pairwise ΔI_seg (pp) | max pairwise ΔI_seg | mean std I_seg "
              "| max std I_seg | mean pairwise Δa | max pairwise Δa | mean std a | max std a | t_end (s) "
              "| same seed, dt −1 %: mean ΔI_seg (max) | mean Δa (max) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for m, n in noise.items():
        lines.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s (%s) | %s (%s) |" % (
            m, n["seeds"], g(n["iseg_mean_pair"], "%.2f"), g(n["iseg_max_pair"], "%.2f"),
            g(n["iseg_std_mean"], "%.2f"), g(n["iseg_std_max"], "%.2f"), g(n["a_mean_pair"], "%.3f"),
            g(n["a_max_pair"], "%.3f"), g(n["a_std_mean"], "%.3f"), g(n["a_std_max"], "%.3f"),
            ", ".join("%.2f" % t for t in n["sim_time"]), g(n.get("chaos_iseg_mean"), "%.2f"),
            g(n.get("chaos_iseg_max"), "%.2f"), g(n.get("chaos_a_mean"), "%.3f"), g(n.get("chaos_a_max"), "%.3f")))
    if tol_rows:
        lines += ["", "| material | f | E scale | tol vs | mean ΔI_seg (pp) | max ΔI_seg | mean Δa | max Δa "
                  "| Δt_end (s) | max overlap/d |", "|---|---|---|---|---|---|---|---|---|---|"]
        for t in tol_rows:
            lines.append("| %s | %g | 1/%d | %g vs %g | %s | %s | %s | %s | %+.2f | %.3f vs %.3f |" % (
                t["material"], t["f"], round(1 / t["s"]), t["tol"], t["vs_tol"], g(t["d_iseg_mean"], "%.2f"),
                g(t["d_iseg_max"], "%.2f"), g(t["d_a_mean"], "%.3f"), g(t["d_a_max"], "%.3f"), t["d_sim_time"],
                t["overlap"], t["overlap_fine"]))
    if failed:
        lines += ["", "Failed runs: " + "; ".join("%s: %s" % (f["name"], " ".join(f["error"])) for f in failed)]
    if cut:
        lines += ["", "Not run or not finished: " + "; ".join("%s (%s)" % kv for kv in sorted(cut.items()))]
    with open(os.path.join(out, "table.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def nice_step(x):
    """The smallest of 1, 2, 2.5, 5 times a power of ten that is >= x."""
    e = 10 ** math.floor(math.log10(x))
    return next(m * e for m in (1, 2, 2.5, 5, 10) if m * e >= x)


def marker(svg, shape, x, y, color):
    if shape == 0.001:
        svg.append('<circle cx="%.1f" cy="%.1f" r="5" fill="%s"/>' % (x, y, color))
    elif shape == 0.01:
        svg.append('<rect x="%.1f" y="%.1f" width="10" height="10" fill="%s"/>' % (x - 5, y - 5, color))
    else:
        svg.append('<polygon points="%.1f,%.1f %.1f,%.1f %.1f,%.1f %.1f,%.1f" fill="%s"/>' % (
            x, y - 7, x + 7, y, x, y + 7, x - 7, y, color))


def plot(out, rows, noise):
    W, H = 1000, 560
    panels = [("d_iseg_mean", "mean |ΔI_seg| over size classes (percentage points)", "iseg_mean_pair"),
              ("d_a_mean", "mean |Δa_ij| over percolation indices (–)", "a_mean_pair")]
    pts = [r for r in rows if not r["reference"] and not r["same_as"]]
    refs = [r for r in rows if r["reference"]]
    # a run that stands for several settings (same resolved dt) is labelled with all its fractions
    labels = {}
    for r in rows:
        src = r["same_as"] or "%s_f%g_s%g_t%g_seed1" % (r["material"], r["f"], r["s"], r["tol"])
        labels.setdefault(src, []).append("%g" % r["f"])
    cpu = [r["cpu_s"] for r in rows] or [1.0]
    x0, x1 = math.log10(min(cpu) * 0.7), math.log10(max(cpu) * 1.4)
    svg = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" '
           'font-size="12"><rect width="100%%" height="100%%" fill="white"/>' % (W, H)]
    svg.append('<text x="%d" y="20" text-anchor="middle" font-size="14">Deviation from the finest run vs '
               'CPU time (one thread, ~760-particle study bed, seed 1)</text>' % (W / 2))
    pw, ph, top = 400, 330, 60
    for k, (key, label, nkey) in enumerate(panels):
        left = 80 + k * 490
        nv = [n[nkey] for n in noise.values() if n[nkey] is not None]
        vals = [r[key] for r in pts if r[key] is not None] + nv
        ymax = (max(vals, default=1.0) * 1.15) or 1.0
        step = nice_step(ymax / 5)
        ymax = step * math.ceil(ymax / step)

        def X(c):
            return left + (math.log10(c) - x0) / (x1 - x0) * pw

        def Y(v):
            return top + ph - v / ymax * ph

        svg.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="black"/>' % (left, top, pw, ph))
        svg.append('<text x="%d" y="%d" text-anchor="middle">%s</text>' % (left + pw / 2, top - 8, label))
        svg.append('<text x="%d" y="%d" text-anchor="middle">CPU time of the run (s, log scale)</text>' %
                   (left + pw / 2, top + ph + 34))
        for e in range(int(math.floor(x0)), int(math.ceil(x1)) + 1):
            for mul in (1, 2, 5):
                c = mul * 10 ** e
                if x0 <= math.log10(c) <= x1:
                    svg.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ddd"/>' % (X(c), top, X(c), top + ph))
                    svg.append('<text x="%.1f" y="%d" text-anchor="middle">%g</text>' % (X(c), top + ph + 15, c))
        for t in range(0, int(round(ymax / step)) + 1):
            v = step * t
            svg.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#eee"/>' % (left, Y(v), left + pw, Y(v)))
            svg.append('<text x="%d" y="%.1f" text-anchor="end">%g</text>' % (left - 5, Y(v) + 4, round(v, 6)))
        if nv:  # seed noise: the band of the materials, their mean dashed
            svg.append('<rect x="%d" y="%.1f" width="%d" height="%.1f" fill="#000" fill-opacity="0.08"/>' % (
                left, Y(max(nv)), pw, max(1.0, Y(min(nv)) - Y(max(nv)))))
            svg.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#555" stroke-dasharray="6,4"/>' % (
                left, Y(statistics.mean(nv)), left + pw, Y(statistics.mean(nv))))
            svg.append('<text x="%d" y="%.1f" text-anchor="end" fill="#555" font-size="10">seed noise</text>' % (
                left + pw - 4, Y(max(nv)) - 4))
        for r in refs:
            svg.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#888" stroke-dasharray="2,3"/>' % (
                X(r["cpu_s"]), top, X(r["cpu_s"]), top + ph))
            svg.append('<text x="%.1f" y="%d" font-size="9" fill="#555" transform="rotate(-90 %.1f %d)">'
                       'ref %s: 1/%d, tol %g</text>' % (X(r["cpu_s"]) - 3, top + ph - 4, X(r["cpu_s"]) - 3,
                                                         top + ph - 4, MAT_LETTER[r["material"]],
                                                         round(1 / r["s"]), r["tol"]))
        for r in pts:
            if r[key] is None:
                continue
            x, y = X(r["cpu_s"]), Y(r[key])
            marker(svg, r["s"], x, y, TOL_COLORS.get(r["tol"], "#000"))
            nm = "%s_f%g_s%g_t%g_seed1" % (r["material"], r["f"], r["s"], r["tol"])
            fr = labels.get(nm, ["%g" % r["f"]])
            svg.append('<text x="%.1f" y="%.1f" font-size="9">%s%s</text>' % (
                x + 7, y - 4, MAT_LETTER[r["material"]], "" if fr == ["0.2"] else " f" + "/".join(fr)))
    ly = top + ph + 62
    lx = 80
    svg.append('<text x="%d" y="%d">colour: restitution_tolerance</text>' % (lx, ly))
    lx += 190
    for tol, c in TOL_COLORS.items():
        marker(svg, 0.001, lx, ly - 4, c)
        svg.append('<text x="%d" y="%d">%g</text>' % (lx + 9, ly, tol))
        lx += 55
    lx += 30
    svg.append('<text x="%d" y="%d">shape: stiffness_scale</text>' % (lx, ly))
    lx += 145
    for s, lab in ((0.001, "1/1000"), (0.01, "1/100"), (0.1, "1/10")):
        marker(svg, s, lx, ly - 4, "#444")
        svg.append('<text x="%d" y="%d">%s</text>' % (lx + 10, ly, lab))
        lx += 70
    notes = ["labels: material (G glass beads, S Ise sand, A alumina), then f = rayleigh_fraction where it is "
             "not 0.2 (several: the same resolved dt)",
             "grey band and dashed line: mean |difference| between two seeds at the draft setting (range and "
             "mean over the materials)",
             "dotted: the reference runs (deviation 0 by definition, not drawn)"]
    for i, t in enumerate(notes):
        svg.append('<text x="80" y="%d">%s</text>' % (ly + 22 + 17 * i, t))
    svg.append("</svg>")
    with open(os.path.join(out, "accuracy-cost.svg"), "w") as fh:
        fh.write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "out"))
