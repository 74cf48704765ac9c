#!/usr/bin/env python3
"""Optuna ask/tell: the alpha that gives a target I_seg of size class 5.

    python3 client/python/examples/optuna_alpha.py --quick --target 60 --trials 12

Each round asks --parallel trials (alpha log-uniform), submits them as one
batch, and tells each as its job ends (as_completed): the objective is
|I_seg_5 - target|. A failed or cancelled run is told as a failed trial.
"""

import optuna

from _common import MATERIALS, base_scene, connect, error_code, iseg, parser, sf


def main():
    p = parser(__doc__)
    p.add_argument("--target", type=float, default=60.0, help="wanted I_seg of the class, %%")
    p.add_argument("--size-class", type=int, default=5,
                   help="the class (1-based, 1 = finest) whose I_seg is matched")
    p.add_argument("--trials", type=int, default=12)
    p.add_argument("--parallel", type=int, default=2, help="trials in flight (≈ daemon workers)")
    p.add_argument("--material", default="glass_beads", choices=list(MATERIALS))
    p.add_argument("--alpha", nargs=2, type=float, default=[1e-6, 1e-4], metavar=("LO", "HI"))
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=args.seed))
    base = base_scene(args.material, args)
    key = sf.segregation_key(args.size_class)
    rows = []
    trial_of = {}
    with connect(args) as c:
        asked = 0
        while asked < args.trials:
            trials = [study.ask() for _ in range(min(args.parallel, args.trials - asked))]
            asked += len(trials)
            alphas = [t.suggest_float("alpha", args.alpha[0], args.alpha[1], log=True) for t in trials]
            jobs = c.submit_many(base, overrides=[{"materials[0].alpha": a} for a in alphas],
                                 labels={"study": "optuna-alpha"}, force=args.force, invalid="record")
            by_job = {id(j): t for j, t in zip(jobs, trials)}
            for job in c.as_completed(jobs):
                trial = by_job[id(job)]
                row = c.result(job)
                i5 = iseg(row, args.size_class)
                if row.ok and i5 is not None:
                    study.tell(trial, abs(i5 - args.target))
                else:
                    study.tell(trial, state=optuna.trial.TrialState.FAIL)
                trial_of[id(row)] = trial.number
                rows.append(row)
                if not args.quiet:
                    print("trial %d: alpha %.3e -> %s %s" % (
                        trial.number, trial.params["alpha"], key,
                        "-" if i5 is None else "%.2f %%" % i5),
                        flush=True)
    rows.sort(key=lambda r: trial_of[id(r)])
    print(sf.format_table(rows, [
        ("trial", lambda r: trial_of[id(r)]), ("job", "job_id"),
        ("alpha s^2", lambda r: r.overrides["materials[0].alpha"]),
        ("state", "state"),
        ("%s %%" % key, lambda r: iseg(r, args.size_class)),
        ("|I_seg - target|", lambda r: None if iseg(r, args.size_class) is None
         else abs(iseg(r, args.size_class) - args.target)),
        ("error", error_code),
    ]))
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    if not done:
        print("no trial completed")
        return 3
    best = study.best_trial
    print("best: alpha = %.4e s^2 (trial %d), |%s - %g| = %.3f" % (
        best.params["alpha"], best.number, key, args.target, best.value))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
