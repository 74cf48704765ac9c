#!/usr/bin/env python3
"""Full factorial: material x feed velocity, I_seg of every size class.

    python3 client/python/examples/full_factorial.py --quick --plot isEG.png

Each material is its demo scene (scenes/demo-*.json: material, pair and wall
coefficients, alpha); the feed velocity overrides chute.feed_velocity. With
--plot, I_seg of each size class against the feed velocity, one line per
material, into a PNG.
"""

import itertools

from _common import MATERIALS, base_scene, classes, connect, error_code, iseg, parser, sf


def main():
    p = parser(__doc__)
    p.add_argument("--materials", nargs="+", default=list(MATERIALS), choices=list(MATERIALS))
    p.add_argument("--velocities", nargs="+", type=float, default=[0.3, 0.5, 1.0],
                   help="chute.feed_velocity values, m/s")
    p.add_argument("--plot", metavar="PNG", help="plot I_seg against the feed velocity")
    args = p.parse_args()

    design = list(itertools.product(args.materials, args.velocities))
    scenes = [base_scene(m, args) for m, _ in design]
    overrides = [{"chute.feed_velocity": v} for _, v in design]
    labels = [{"material": m, "feed_velocity": repr(v), "study": "full-factorial"} for m, v in design]
    with connect(args) as c:
        jobs = c.submit_many(scenes, overrides=overrides, labels=labels, force=args.force,
                             invalid="record")
        rows = c.results(jobs, progress=not args.quiet)
    ks = classes(rows)
    cols = [("job", "job_id"), ("material", lambda r: r.labels.get("material")),
            ("v_feed m/s", lambda r: r.overrides["chute.feed_velocity"]), ("state", "state")]
    cols += [("%s %%" % sf.segregation_key(k), (lambda r, k=k: iseg(r, k))) for k in ks]
    cols += [("particles", "bed_particles"), ("error", error_code)]
    print(sf.format_table(rows, cols))
    low = sorted({k for r in rows for k in r.low_count_classes})
    if low:
        print("low count (fewer than %d particles, I_seg is noise): %s" % (
            max(r.min_class_count for r in rows), ", ".join("class %d" % k for k in low)))

    if args.plot:
        plot(rows, args.materials, ks, args.plot)
        print("plot:", args.plot)
    return 0 if all(r.ok for r in rows) else 3


def plot(rows, materials, classes, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(classes), figsize=(3.2 * len(classes), 3.6), sharey=True)
    axes = [axes] if len(classes) == 1 else list(axes)
    markers = "osD^v<>"
    for ax, k in zip(axes, classes):
        counts = []
        for n, m in enumerate(materials):
            mine = [r for r in rows if r.labels.get("material") == m]
            pts = sorted((r.overrides["chute.feed_velocity"], iseg(r, k)) for r in mine
                         if iseg(r, k) is not None)
            counts += [c.count for r in mine for c in r.classes if c.k == k]
            if pts:
                ax.plot([x for x, _ in pts], [y for _, y in pts], marker=markers[n % len(markers)],
                        linestyle="-", alpha=0.8, label=m, markerfacecolor="none" if n else None)
        bounds = [(c.d_low, c.d_high) for r in rows for c in r.classes if c.k == k]
        title = "class %d" % k
        if bounds:
            title += " (%g-%g mm)" % (1e3 * bounds[0][0], 1e3 * bounds[0][1])
        if counts:
            lo, hi = min(counts), max(counts)
            title += "\n%d particles" % lo if lo == hi else "\n%d-%d particles" % (lo, hi)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("feed velocity (m/s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("I_seg (%)")
    axes[-1].legend(fontsize=8)
    failed = sorted({"%s at %g m/s" % (r.labels.get("material"), r.overrides["chute.feed_velocity"])
                     for r in rows if not r.ok})
    title = "Segregation index against feed velocity"
    if failed:
        title += "\nno result (failed or cancelled): " + ", ".join(failed)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    raise SystemExit(main())
