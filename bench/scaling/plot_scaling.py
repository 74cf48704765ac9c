#!/usr/bin/env python3
"""Scaling curves of the engine (issue 6): python3 stdlib only, SVG by hand.

    plot_scaling.py [scaling.csv] [scaling.svg]

Left: cost per particle-step vs particle count (log x), with the +-25 % band
around the 20,000-sphere value. Right: cost per particle-step and per contact
for the size ratios, with the factor-2 band around the 2:1 value. Each case is
the faster of its repeats. Also prints the tables of bench/scaling/RESULTS.md.
"""
import csv
import math
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "scaling.csv")
dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "scaling.svg")

best = {}
order = []
for r in csv.DictReader(open(src)):
    key = (r["group"], r["label"])
    if key not in best:
        order.append(key)
    if key not in best or float(r["ns_per_particle_step"]) < float(best[key]["ns_per_particle_step"]):
        best[key] = r
size = sorted((best[k] for k in order if k[0] == "size"), key=lambda r: int(r["particles"]))
ratio = sorted((best[k] for k in order if k[0] == "ratio"), key=lambda r: float(r["d_max_mm"]))
f = lambda r, k: float(r[k])


def esc(s):
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


body = []


def line(x1, y1, x2, y2, stroke="#222", w=1.0, dash=""):
    d = f' stroke-dasharray="{dash}"' if dash else ""
    body.append(f'<line x1="{x1:.1f}" y1="{y1:.1f}" x2="{x2:.1f}" y2="{y2:.1f}" stroke="{stroke}" stroke-width="{w}"{d}/>')


def rect(x, y, w, h, fill, stroke="none", op=1.0):
    body.append(f'<rect x="{x:.1f}" y="{y:.1f}" width="{w:.1f}" height="{h:.1f}" fill="{fill}" stroke="{stroke}" fill-opacity="{op}"/>')


def text(x, y, s, size=12, anchor="start", rotate=0, fill="#222", bold=False):
    t = f' transform="rotate({rotate} {x:.1f} {y:.1f})"' if rotate else ""
    b = ' font-weight="bold"' if bold else ""
    body.append(f'<text x="{x:.1f}" y="{y:.1f}" font-family="sans-serif" font-size="{size}" text-anchor="{anchor}" fill="{fill}"{b}{t}>{esc(s)}</text>')


def polyline(pts, stroke, w=1.8, dash=""):
    d = f' stroke-dasharray="{dash}"' if dash else ""
    p = " ".join(f"{x:.1f},{y:.1f}" for x, y in pts)
    body.append(f'<polyline points="{p}" fill="none" stroke="{stroke}" stroke-width="{w}"{d}/>')


def marker(k, x, y, r, fill):
    if k == 0:
        body.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r}" fill="{fill}"/>')
    else:
        body.append(f'<rect x="{x - r:.1f}" y="{y - r:.1f}" width="{2 * r}" height="{2 * r}" fill="{fill}"/>')


class Frame:
    def __init__(self, left, top, width, height, xlo, xhi, ylo, yhi, logx=False):
        self.l, self.t, self.w, self.h = left, top, width, height
        self.xlo, self.xhi, self.ylo, self.yhi, self.logx = xlo, xhi, ylo, yhi, logx

    def X(self, v):
        if self.logx:
            return self.l + (math.log10(v) - math.log10(self.xlo)) / (math.log10(self.xhi) - math.log10(self.xlo)) * self.w
        return self.l + (v - self.xlo) / (self.xhi - self.xlo) * self.w

    def Y(self, v):
        return self.t + self.h - (v - self.ylo) / (self.yhi - self.ylo) * self.h

    def draw(self, xticks, yticks, xlabel, ylabel, title):
        for v, s in yticks:
            line(self.l, self.Y(v), self.l + self.w, self.Y(v), "#ddd")
            text(self.l - 6, self.Y(v) + 4, s, 11, "end")
        for v, s in xticks:
            line(self.X(v), self.t + self.h, self.X(v), self.t + self.h + 4)
            text(self.X(v), self.t + self.h + 17, s, 11, "middle")
        rect(self.l, self.t, self.w, self.h, "none", "#222")
        text(self.l + self.w / 2, self.t + self.h + 36, xlabel, 12, "middle")
        text(self.l - 44, self.t + self.h / 2, ylabel, 12, "middle", -90)
        text(self.l, self.t - 10, title, 13, "start", bold=True)


# a panel per group in the CSV: particle count (left), size ratio (right)
W, H = (980 if size and ratio else 520), 440
blue, red, grey = "#1f5fa8", "#c0392b", "#888"

if size:
    # left: particle count
    ref = min(size, key=lambda r: abs(int(r["particles"]) - 20000))
    c20 = f(ref, "ns_per_particle_step")
    ys = [f(r, "ns_per_particle_step") for r in size] + [1.25 * c20, 0.75 * c20]
    ytop = math.ceil(max(ys) * 1.1 / 100) * 100
    fl = Frame(70, 50, 360, 300, 3000, 300000, 0, ytop, logx=True)
    rect(fl.l, fl.Y(1.25 * c20), fl.w, fl.Y(0.75 * c20) - fl.Y(1.25 * c20), "#2e8b57", op=0.15)
    line(fl.l, fl.Y(c20), fl.l + fl.w, fl.Y(c20), "#2e8b57", 1, "4 3")
    xt = [(v, s) for v, s in [(5000, "5k"), (10000, "10k"), (20000, "20k"), (50000, "50k"), (100000, "100k"), (200000, "200k")]]
    step = 100 if ytop <= 1000 else 200
    fl.draw(xt, [(v, str(v)) for v in range(0, int(ytop) + 1, step)], "particles (log scale)", "ns per particle-step (1 thread)",
            "Cost per particle-step vs N (4-8 mm settled bed)")
    pts = [(fl.X(int(r["particles"])), fl.Y(f(r, "ns_per_particle_step"))) for r in size]
    polyline(pts, blue)
    for (x, y), r in zip(pts, size):
        marker(0, x, y, 4, blue)
        text(x, y - 9, f'{f(r, "ns_per_particle_step"):.0f}', 10, "middle", fill=blue)
    text(fl.l + 6, fl.Y(1.25 * c20) - 4, "±25 % of the 20k value", 10, fill="#2e8b57")
    # contacts per particle on a right-hand note
    for r in size:
        text(fl.X(int(r["particles"])), fl.t + fl.h - 6, f'{f(r, "rebuilds"):.0f}', 9, "middle", fill=grey)
    text(fl.l + fl.w - 4, fl.t + fl.h - 18, "rebuilds in the run", 9, "end", fill=grey)

if ratio:
    # right: size ratio
    fr_ys = [f(r, "ns_per_particle_step") for r in ratio] + [f(r, "ns_per_contact_step") for r in ratio]
    c2 = f(ratio[0], "ns_per_particle_step") if ratio else 1
    ytop2 = math.ceil(max(fr_ys + [2 * c2]) * 1.1 / 100) * 100
    fr = Frame(570 if size else 70, 50, 360, 300, 0.5, len(ratio) + 0.5, 0, ytop2)
    rect(fr.l, fr.Y(2 * c2), fr.w, fr.Y(c2 / 2) - fr.Y(2 * c2), "#2e8b57", op=0.12)
    line(fr.l, fr.Y(c2), fr.l + fr.w, fr.Y(c2), "#2e8b57", 1, "4 3")
    step2 = 100 if ytop2 <= 1000 else 200
    fr.draw([(i + 1, f'{f(r, "d_max_mm") / f(r, "d_min_mm"):.0f}:1') for i, r in enumerate(ratio)],
            [(v, str(v)) for v in range(0, int(ytop2) + 1, step2)],
            f"size ratio d_max:d_min (d uniform, d_min = 4 mm, N = {ratio[0]['particles'] if ratio else '?'})", "ns per step",
            "Cost vs size ratio")
    text(fr.l + fr.w - 6, fr.Y(2 * c2) + 14, "factor 2 around 2:1 (per particle-step)", 10, "end", fill="#2e8b57")
    for key, col, k, lab in [("ns_per_particle_step", blue, 0, "per particle-step"), ("ns_per_contact_step", red, 1, "per contact (touching pair)")]:
        pts = [(fr.X(i + 1), fr.Y(f(r, key))) for i, r in enumerate(ratio)]
        polyline(pts, col)
        for (x, y), r in zip(pts, ratio):
            marker(k, x, y, 4, col)
            text(x, y - 9, f"{f(r, key):.0f}", 10, "middle", fill=col)  # above the point, as on the left
    for i, r in enumerate(ratio):
        text(fr.X(i + 1), fr.t + fr.h - 6, f'{f(r, "contacts_per_particle"):.2f} c/p', 9, "middle", fill=grey)
    # legend, in the frame's top left corner (above the factor-2 band, clear of the points)
    for i, (col, k, lab) in enumerate([(blue, 0, "ns per particle-step"), (red, 1, "ns per touching contact-step")]):
        marker(k, fr.l + 14, fr.t + 14 + 16 * i, 4, col)
        text(fr.l + 24, fr.t + 18 + 16 * i, lab, 11)
commit = (size or ratio)[0]["commit"]
text(20, H - 28, f"bench/scaling/run_scaling.sh, commit {commit}; each point the faster of its repeats;", 10, fill=grey)
text(20, H - 14, "one thread, nice -20; c/p = touching contacts per particle (half list)", 10, fill=grey)

svg = f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}">\n<rect width="100%" height="100%" fill="white"/>\n' + "\n".join(body) + "\n</svg>\n"
open(dst, "w").write(svg)

# tables
if size:
    print("| bed | particles | box (m) | candidate pairs/particle | contacts/particle | wall contacts/particle | rebuilds | ns per particle-step | ratio to 20k | ns per contact-step |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in size:
        print(f'| {r["label"]} | {int(r["particles"]):,} | {f(r, "box_x_m"):.3f} × {f(r, "box_y_m"):.3f} | {f(r, "candidate_pairs_per_particle"):.2f} | '
              f'{f(r, "contacts_per_particle"):.2f} | {f(r, "wall_contacts_per_particle"):.3f} | {r["rebuilds"]} | '
              f'{f(r, "ns_per_particle_step"):.0f} | {f(r, "ns_per_particle_step") / c20:.2f} | {f(r, "ns_per_contact_step"):.0f} |')
if ratio:
    print()
    print("| size ratio | d (mm) | particles | column (m) | candidate pairs/particle | contacts/particle | rebuilds | ns per particle-step | ratio to 2:1 | ns per contact-step | ratio to 2:1 |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in ratio:
        print(f'| {f(r, "d_max_mm") / f(r, "d_min_mm"):.0f}:1 | {f(r, "d_min_mm"):.0f}–{f(r, "d_max_mm"):.0f} | {int(r["particles"]):,} | {f(r, "box_x_m"):.3f} | '
              f'{f(r, "candidate_pairs_per_particle"):.2f} | {f(r, "contacts_per_particle"):.2f} | {r["rebuilds"]} | {f(r, "ns_per_particle_step"):.0f} | '
              f'{f(r, "ns_per_particle_step") / c2:.2f} | {f(r, "ns_per_contact_step"):.0f} | '
              f'{f(r, "ns_per_contact_step") / f(ratio[0], "ns_per_contact_step"):.2f} |')
