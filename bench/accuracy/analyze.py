#!/usr/bin/env python3
"""Table and plot of the accuracy/cost study (study.py's OUT folder).

usage: analyze.py OUT
Writes OUT/table.md, OUT/results.json and OUT/accuracy-cost.svg.

The reference of each material is its finest completed run: the stiffest
scaling, then the smallest time step. Deviations are |X - X_ref| of every
class's I_seg (percentage points) and of every a_ij, of seed 1; the noise is
the spread of the same quantities over the seeds at the seed setting
(largest pairwise |difference| and the standard deviation).
"""
import json
import math
import os
import statistics
import sys

MATERIALS = ["glass-beads", "ise-sand", "alumina"]
COLORS = {"glass-beads": "#1f77b4", "ise-sand": "#d62728", "alumina": "#2ca02c"}


def load(out):
    with open(os.path.join(out, "plan.json")) as fh:
        plan = json.load(fh)
    runs = {}
    for name in plan["runs"]:
        src = plan["aliases"].get(name, name)
        d = os.path.join(out, "runs", src)
        try:
            with open(os.path.join(d, "cpu.json")) as fh:
                cpu = json.load(fh)
        except OSError:
            continue
        row = {"name": name, "same_as": src if src != name else "", "cpu": cpu}
        m, f, s, seed = name.split("_")
        row.update(material=m, f=float(f[1:]), s=float(s[1:]), seed=int(seed[4:]))
        if cpu["rc"] == 0:
            with open(os.path.join(d, "summary.json")) as fh:
                rep = json.load(fh)
            row["summary"] = rep["summary"]
            row["iseg"] = [c.get("segregation_index") for c in rep["segregation"]["classes"]]
            row["a"] = [p.get("a") for p in rep["segregation"]["percolation"]]
            row["a_names"] = ["a%d%d[%d-%d]" % (p["i"], p["j"], p["first"], p["last"])
                              for p in rep["segregation"]["percolation"]]
        else:
            with open(os.path.join(d, "stderr.txt")) as fh:
                row["error"] = fh.read().strip().splitlines()[-1:]
        runs[name] = row
    return runs


def diffs(x, y):
    return [abs(a - b) for a, b in zip(x, y) if a is not None and b is not None]


def main(out):
    runs = load(out)
    rows = []
    noise = {}
    for m in MATERIALS:
        mine = [r for r in runs.values() if r["material"] == m and "summary" in r]
        if not mine:
            continue
        ref = max((r for r in mine if r["seed"] == 1),
                  key=lambda r: (r["s"], -r["summary"]["time_step"], r["same_as"] == ""))
        seeds = [r for r in mine if r["f"] == 0.2 and r["s"] == 0.001]
        di, da, si, sa = [], [], [], []
        for i in range(len(seeds)):
            for j in range(i + 1, len(seeds)):
                di += diffs(seeds[i]["iseg"], seeds[j]["iseg"])
                da += diffs(seeds[i]["a"], seeds[j]["a"])
        if len(seeds) >= 2:
            for k in range(len(seeds[0]["iseg"])):
                v = [s["iseg"][k] for s in seeds if s["iseg"][k] is not None]
                if len(v) >= 2:
                    si.append(statistics.stdev(v))
            for k in range(len(seeds[0]["a"])):
                v = [s["a"][k] for s in seeds if s["a"][k] is not None]
                if len(v) >= 2:
                    sa.append(statistics.stdev(v))
        noise[m] = {"seeds": len(seeds), "iseg_max_pair": max(di, default=None),
                    "a_max_pair": max(da, default=None), "iseg_std_max": max(si, default=None),
                    "a_std_max": max(sa, default=None),
                    "iseg_std_mean": statistics.mean(si) if si else None,
                    "a_std_mean": statistics.mean(sa) if sa else None, "reference": ref["name"]}
        for r in sorted(mine, key=lambda r: (r["s"], r["f"], r["seed"])):
            if r["seed"] != 1:
                continue
            s = r["summary"]
            ps = s["particle_steps_per_second"] * s["wall_time"]
            dI = diffs(r["iseg"], ref["iseg"])
            dA = diffs(r["a"], ref["a"])
            rows.append({
                "material": m, "f": r["f"], "s": r["s"], "same_as": r["same_as"],
                "time_step": s["time_step"], "steps": int(s["steps"]), "particles": int(s["particles"]),
                "simulated_time": s["simulated_time"], "wall_s": s["wall_time"], "cpu_s": r["cpu"]["cpu_s"],
                "particle_steps": ps, "pss_wall": s["particle_steps_per_second"],
                "pss_cpu": ps / r["cpu"]["cpu_s"] if r["cpu"]["cpu_s"] > 0 else 0.0,
                "max_overlap": s["max_overlap_ratio"], "end": s["end_reason"],
                "iseg": r["iseg"], "a": r["a"],
                "d_iseg_max": max(dI, default=None), "d_iseg_mean": statistics.mean(dI) if dI else None,
                "d_a_max": max(dA, default=None), "d_a_mean": statistics.mean(dA) if dA else None,
                "reference": r["name"] == ref["name"]})
    failed = [{"name": r["name"], "error": r["error"]} for r in runs.values() if "error" in r]
    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump({"rows": rows, "noise": noise, "failed": failed}, fh, indent=1)

    def g(v, fmt):
        return "–" if v is None else fmt % v

    lines = ["| material | f | E scale | dt (µs) | steps | CPU s | wall s | particle-steps/CPU s | max overlap/d "
             "| max ΔI_seg (pp) | mean ΔI_seg | max Δa | mean Δa |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        tag = " (ref)" if r["reference"] else (" (= f %s)" % r["same_as"].split("_")[1][1:] if r["same_as"] else "")
        lines.append("| %s | %g%s | 1/%d | %.2f | %d | %.1f | %.1f | %.3g | %.3f | %s | %s | %s | %s |" % (
            r["material"], r["f"], tag, round(1 / r["s"]), r["time_step"] * 1e6, r["steps"], r["cpu_s"], r["wall_s"],
            r["pss_cpu"], r["max_overlap"], g(r["d_iseg_max"], "%.2f"), g(r["d_iseg_mean"], "%.2f"),
            g(r["d_a_max"], "%.3f"), g(r["d_a_mean"], "%.3f")))
    lines += ["", "| material | seeds | max pairwise ΔI_seg (pp) | max std I_seg | mean std I_seg | "
              "max pairwise Δa | max std a | mean std a |", "|---|---|---|---|---|---|---|---|"]
    for m, n in noise.items():
        lines.append("| %s | %d | %s | %s | %s | %s | %s | %s |" % (
            m, n["seeds"], g(n["iseg_max_pair"], "%.2f"), g(n["iseg_std_max"], "%.2f"), g(n["iseg_std_mean"], "%.2f"),
            g(n["a_max_pair"], "%.3f"), g(n["a_std_max"], "%.3f"), g(n["a_std_mean"], "%.3f")))
    if failed:
        lines += ["", "Failed runs: " + "; ".join("%s: %s" % (f["name"], " ".join(f["error"])) for f in failed)]
    with open(os.path.join(out, "table.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot(out, rows, noise)


def plot(out, rows, noise):
    W, H = 900, 440
    panels = [("d_iseg_mean", "mean |ΔI_seg| over classes (pp)", "iseg_std_mean"),
              ("d_a_mean", "mean |Δa_ij| over indices", "a_std_mean")]
    pts = [r for r in rows if not r["reference"] and not r["same_as"]]
    # a run that stands for several fractions (same resolved dt) is labelled with all of them
    labels = {}
    for r in rows:
        src = r["same_as"] or "%s_f%g_s%g_seed1" % (r["material"], r["f"], r["s"])
        labels.setdefault(src, []).append("%g" % r["f"])
    cpu = [r["cpu_s"] for r in rows] or [1.0]
    x0, x1 = math.log10(min(cpu) * 0.8), math.log10(max(cpu) * 1.25)
    svg = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" '
           'font-size="12"><rect width="100%%" height="100%%" fill="white"/>' % (W, H)]
    pw, ph, top = 360, 300, 50
    for k, (key, label, nkey) in enumerate(panels):
        left = 70 + k * 440
        vals = [r[key] for r in pts if r[key] is not None] + [n[nkey] for n in noise.values() if n[nkey]]
        ymax = max(vals, default=1.0) * 1.15 or 1.0

        def X(c):
            return left + (math.log10(c) - x0) / (x1 - x0) * pw

        def Y(v):
            return top + ph - v / ymax * ph

        svg.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="black"/>' % (left, top, pw, ph))
        svg.append('<text x="%d" y="%d" text-anchor="middle">%s</text>' % (left + pw / 2, top - 10, label))
        svg.append('<text x="%d" y="%d" text-anchor="middle">CPU seconds of the run (log)</text>' %
                   (left + pw / 2, top + ph + 35))
        for e in range(int(math.floor(x0)), int(math.ceil(x1)) + 1):
            for mul in (1, 2, 3, 5):
                c = mul * 10 ** e
                if x0 <= math.log10(c) <= x1:
                    svg.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ddd"/>' % (X(c), top, X(c), top + ph))
                    svg.append('<text x="%.1f" y="%d" text-anchor="middle">%g</text>' % (X(c), top + ph + 15, c))
        for t in range(0, 6):
            v = ymax * t / 5
            svg.append('<text x="%d" y="%.1f" text-anchor="end">%.2g</text>' % (left - 5, Y(v) + 4, v))
        for m, n in noise.items():
            if n[nkey]:
                svg.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="%s" stroke-dasharray="6,4"/>' % (
                    left, Y(n[nkey]), left + pw, Y(n[nkey]), COLORS[m]))
        for r in pts:
            if r[key] is None:
                continue
            shape = {0.001: "circle", 0.01: "rect", 0.1: "diamond"}.get(r["s"], "circle")
            x, y, c = X(r["cpu_s"]), Y(r[key]), COLORS[r["material"]]
            if shape == "circle":
                svg.append('<circle cx="%.1f" cy="%.1f" r="5" fill="%s"/>' % (x, y, c))
            elif shape == "rect":
                svg.append('<rect x="%.1f" y="%.1f" width="10" height="10" fill="%s"/>' % (x - 5, y - 5, c))
            else:
                svg.append('<polygon points="%.1f,%.1f %.1f,%.1f %.1f,%.1f %.1f,%.1f" fill="%s"/>' % (
                    x, y - 7, x + 7, y, x, y + 7, x - 7, y, c))
            key_name = "%s_f%g_s%g_seed1" % (r["material"], r["f"], r["s"])
            svg.append('<text x="%.1f" y="%.1f" font-size="9">f%s</text>' % (
                x + 7, y - 5, "/".join(labels.get(key_name, ["%g" % r["f"]]))))
    ly = H - 40
    lx = 70
    for m in MATERIALS:
        svg.append('<circle cx="%d" cy="%d" r="5" fill="%s"/><text x="%d" y="%d">%s</text>' % (
            lx, ly, COLORS[m], lx + 10, ly + 4, m))
        lx += 110
    svg.append('<text x="70" y="%d">circle E/1000, square E/100, diamond E/10; dashed: std over seeds at '
               '(0.2, E/1000); labels: rayleigh_fraction; reference not drawn</text>' % (ly + 22))
    svg.append("</svg>")
    with open(os.path.join(out, "accuracy-cost.svg"), "w") as fh:
        fh.write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "out"))
