#!/usr/bin/env python3
"""Latin hypercube over alpha (rolling) and sliding friction, scipy.stats.qmc.

    python3 client/python/examples/latin_hypercube.py --quick -n 8

alpha (materials[0].alpha, s^2/rad^2) is sampled on a log scale, the
particle-particle sliding friction (pairs[0].sliding_friction) linearly.
"""

import math

from scipy.stats import qmc

from _common import MATERIALS, base_scene, classes, connect, error_code, iseg, parser, sf


def main():
    p = parser(__doc__)
    p.add_argument("-n", type=int, default=8, help="points of the hypercube")
    p.add_argument("--material", default="glass_beads", choices=list(MATERIALS))
    p.add_argument("--alpha", nargs=2, type=float, default=[1e-6, 1e-4], metavar=("LO", "HI"))
    p.add_argument("--friction", nargs=2, type=float, default=[0.1, 0.6], metavar=("LO", "HI"))
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()

    unit = qmc.LatinHypercube(d=2, seed=args.seed).random(args.n)
    pts = qmc.scale(unit, [math.log10(args.alpha[0]), args.friction[0]],
                    [math.log10(args.alpha[1]), args.friction[1]])
    overrides = [{"materials[0].alpha": float(10 ** la), "pairs[0].sliding_friction": float(mu)}
                 for la, mu in pts]
    with connect(args) as c:
        rows = c.run(base_scene(args.material, args), overrides=overrides,
                     force=args.force, progress=not args.quiet)
    rows.sort(key=lambda r: r.overrides["materials[0].alpha"])
    print(sf.format_table(rows, [
        ("job", "job_id"),
        ("alpha s^2", lambda r: r.overrides["materials[0].alpha"]),
        ("mu_slide", lambda r: r.overrides["pairs[0].sliding_friction"]),
        ("state", "state"),
    ] + [("%s %%" % sf.segregation_key(k), (lambda r, k=k: iseg(r, k))) for k in classes(rows)] + [
        ("end", lambda r: (r.summary or {}).get("end_reason")),
        ("error", error_code),
    ]))
    return 0 if all(r.ok for r in rows) else 3


if __name__ == "__main__":
    raise SystemExit(main())
