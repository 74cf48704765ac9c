#!/usr/bin/env python3
"""Runs the accuracy/cost grid (bench/accuracy/run_study.sh is the one command).

Each run is `segfilld run` of the study scene (make_scene.py) on one thread.
Before anything runs, every candidate is probed for its resolved time step
(a 0.5 ms run) and its CPU time predicted from it; the runs that fit the CPU
budget are chosen by priority (tiers below) and then run cheapest first, the
reference's predicted time kept in reserve. A run whose resolved time step,
stiffness and tolerance equal an earlier run's (e.g. where the collision cap
binds, rayleigh_fraction 0.2 and 0.35 give the same step) is bitwise the same
run and is not repeated: its row points at the earlier one.

Results: OUT/plan.json (every candidate, its probe dt, predicted CPU, chosen
or cut and why), OUT/runs/NAME/{summary.json,cpu.json}, OUT/rebound.json
(rebound.py, after the runs).

Environment: SEGFILLD (the binary), STUDY_OUT (default bench/accuracy/out),
JOBS (runs side by side, default 1), STUDY_CPU_BUDGET (CPU s for the runs,
default 3300; on a rerun, what is left of it: finished runs are reused and
cost nothing), STUDY_DEADLINE (HH:MM UTC today or epoch s: no run starts that
is predicted to end after it), STUDY_WAIT_CMD (a shell command: while it exits
non-zero, e.g. while another benchmark holds the machine, no run starts and a
running one is paused; its paused time is left out of its wall time), STUDY_DRY=1 (probe and print the plan only).
"""
import concurrent.futures as cf
import datetime
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import rebound  # noqa: E402

MATERIALS = ["glass-beads", "ise-sand", "alumina"]
GRID_FRACTION = 0.2  # the standard and fine presets' rayleigh_fraction
STIFFNESS = [0.001, 0.01, 0.1]
TOLERANCES = [0.3, 0.1, 0.03]
FRACTIONS = [0.05, 0.1, 0.2, 0.35]  # swept at the draft setting
# f 0.099: f 0.1 with a 1 % smaller step (the Rayleigh limit binds there), the
# same physics: how far two runs of the same seed drift apart by chaos alone
CONTROL = (0.099, 0.1)
DRAFT = (0.35, 0.001, 0.3)  # engine/accuracy.cc PresetValues(ACCURACY_DRAFT)
SEEDS = [1, 2, 3]  # at the draft setting: the run-to-run noise
FULL_GRID_MATERIAL = "glass-beads"  # gets the whole grid, the reference included
REFERENCE = (FULL_GRID_MATERIAL, GRID_FRACTION, 0.1, 0.03, 1)  # the finest setting

# Prediction before any run, from the previous study (2026-12-14): a run
# simulates about 2.43 s (feed 1.6 s + fall 0.23 s + 0.6 s to rest, the
# engine's estimate; measured 2.1-2.7 s), on average 66 % of its particles are
# free (released), at about 3.5e6 particle-steps per CPU s on one thread.
# Completed runs replace these by their medians.
PRIOR_SIM_TIME = 2.43  # s
PRIOR_FREE_FRACTION = 0.66
PRIOR_PSS_CPU = 3.5e6  # particle-steps per CPU s
PROBE_CPU_RESERVE = 60.0  # CPU s kept for probes and rebound runs


def name(material, f, s, tol, seed):
    return "%s_f%g_s%g_t%g_seed%d" % (material, f, s, tol, seed)


def candidates():
    """(tier, run) in priority order: the seeds of every material, the whole
    grid of one material (with the reference), then the grid of the others and
    the fraction sweep of all (cheapest first when they are chosen)."""
    out = []
    for m in MATERIALS:
        for seed in SEEDS:
            out.append((1, (m,) + DRAFT + (seed,)))
    for s in STIFFNESS:
        for tol in TOLERANCES:
            out.append((2, (FULL_GRID_MATERIAL, GRID_FRACTION, s, tol, 1)))
    for m in MATERIALS:
        if m != FULL_GRID_MATERIAL:
            for s in STIFFNESS:
                for tol in TOLERANCES:
                    out.append((3, (m, GRID_FRACTION, s, tol, 1)))
        for f in FRACTIONS + [CONTROL[0]]:
            out.append((3, (m, f, DRAFT[1], DRAFT[2], 1)))
    return out


def scene_args(run, path):
    m, f, s, tol, seed = run
    return [sys.executable, os.path.join(HERE, "make_scene.py"), m, str(f), str(s), str(tol), str(seed), path]


def probe(segfilld, out, run):
    """The resolved time step (s), particle count and impact speed (m/s)."""
    d = os.path.join(out, "probe", name(*run))
    summary = os.path.join(d, "summary.json")
    if not os.path.exists(summary):
        os.makedirs(d, exist_ok=True)
        scene = os.path.join(d, "input.json")
        subprocess.run(scene_args(run, scene) + ["--probe"], check=True)
        subprocess.run([segfilld, "run", scene, "--out", d, "--threads", "1"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(summary) as fh:
        s = json.load(fh)["summary"]
    with open(os.path.join(d, "scene.json")) as fh:
        v = json.load(fh)["numerics"]["max_impact_speed"]
    # at 0.5 ms the chute has released none: its particles are the unreleased ones
    n = int(s["particles"]) + int(s.get("particles_unreleased", 0))
    if n <= 0 or s["time_step"] <= 0:
        raise RuntimeError("probe %s: no particles or no time step" % d)
    return {"dt": s["time_step"], "particles": n, "impact_speed": v}


class Model:
    """CPU and wall seconds of a run from its time step, calibrated by the
    runs completed so far."""

    def __init__(self):
        self.done = []  # (particle-steps, steps, particles, simulated s, cpu s, wall s)

    def add(self, cpu):
        if cpu["rc"] == 0 and cpu.get("particle_steps"):
            self.done.append((cpu["particle_steps"], cpu["steps"], cpu["particles"], cpu["simulated_time"],
                              cpu["cpu_s"], cpu["wall_s"]))

    def cpu(self, p):
        """Predicted CPU s of a run with the probe's time step and particles."""
        if self.done:
            sim = statistics.median(d[3] for d in self.done)
            free = statistics.median(d[0] / d[1] / d[2] for d in self.done)
            # the throughput grows as the step shrinks (rebuilds spread over more
            # steps): the median of the three runs nearest in log dt
            near = sorted(self.done, key=lambda d: abs(math.log(d[3] / d[1] / p["dt"])))[:3]
            pss = statistics.median(d[0] / d[4] for d in near)
        else:
            sim, free, pss = PRIOR_SIM_TIME, PRIOR_FREE_FRACTION, PRIOR_PSS_CPU
        return sim / p["dt"] * free * p["particles"] / pss

    def wall_per_cpu(self):
        return max(1.0, statistics.median(d[5] / d[4] for d in self.done)) if self.done else 1.05


def must_wait():
    """True while STUDY_WAIT_CMD exits non-zero."""
    wait = os.environ.get("STUDY_WAIT_CMD")
    return bool(wait) and subprocess.run(wait, shell=True).returncode != 0


def deadline_epoch():
    v = os.environ.get("STUDY_DEADLINE")
    if not v:
        return None
    if ":" not in v:
        return float(v)
    hh, mm = (int(x) for x in v.split(":"))
    now = datetime.datetime.now(datetime.timezone.utc)
    return now.replace(hour=hh, minute=mm, second=0, microsecond=0).timestamp()


def execute(segfilld, out, run):
    d = os.path.join(out, "runs", name(*run))
    if os.path.exists(os.path.join(d, "cpu.json")):
        with open(os.path.join(d, "cpu.json")) as fh:
            return json.load(fh), True
    os.makedirs(d, exist_ok=True)
    scene = os.path.join(d, "input.json")
    subprocess.run(scene_args(run, scene), check=True)
    t0 = time.monotonic()
    # CPU time of this run alone: a wrapper process reports its one child's usage.
    # A process group of its own, so that it can be paused (SIGSTOP/SIGCONT) while STUDY_WAIT_CMD fails.
    proc = subprocess.Popen([sys.executable, "-c", (
        "import resource,subprocess,sys,json;"
        "r=subprocess.run(sys.argv[1:],stdout=subprocess.DEVNULL,stderr=open(sys.argv[5]+'/stderr.txt','w'));"
        "u=resource.getrusage(resource.RUSAGE_CHILDREN);"
        "print(json.dumps({'rc':r.returncode,'cpu_s':u.ru_utime+u.ru_stime,'max_rss_kib':u.ru_maxrss}))"),
        segfilld, "run", scene, "--out", d, "--threads", "1"], stdout=subprocess.PIPE, text=True,
        start_new_session=True)
    paused, since = 0.0, None
    while proc.poll() is None:
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            if not must_wait():
                if since is not None:
                    os.killpg(proc.pid, signal.SIGCONT)
                    paused += time.monotonic() - since
                    since = None
            elif since is None:
                os.killpg(proc.pid, signal.SIGSTOP)
                since = time.monotonic()
    stdout = proc.stdout.read()
    if proc.returncode != 0:
        raise RuntimeError("the CPU-time wrapper of %s failed" % d)
    info = json.loads(stdout)
    info["wall_s"] = time.monotonic() - t0 - paused
    info["paused_s"] = paused
    m, f, s, tol, seed = run
    info.update({"material": m, "rayleigh_fraction": f, "stiffness_scale": s, "restitution_tolerance": tol,
                 "seed": seed})
    if info["rc"] == 0:
        with open(os.path.join(d, "summary.json")) as fh:
            sm = json.load(fh)["summary"]
        info.update(particle_steps=sm["particle_steps_per_second"] * sm["wall_time"],
                    simulated_time=sm["simulated_time"], particles=int(sm["particles"]), time_step=sm["time_step"],
                    steps=int(sm["steps"]))
    with open(os.path.join(d, "cpu.json"), "w") as fh:
        json.dump(info, fh, indent=1)
    return info, False


def main():
    segfilld = os.environ["SEGFILLD"]
    out = os.environ.get("STUDY_OUT", os.path.join(HERE, "out"))
    jobs = int(os.environ.get("JOBS", "1"))
    budget = float(os.environ.get("STUDY_CPU_BUDGET", "3300"))
    deadline = deadline_epoch()
    os.makedirs(out, exist_ok=True)
    cands, seen = [], set()
    for tier, r in candidates():  # a setting listed twice keeps its first (higher) tier
        if r not in seen:
            seen.add(r)
            cands.append((tier, r))
    probes = {}
    for _, r in cands:
        if name(*r) not in probes:
            probes[name(*r)] = probe(segfilld, out, r)
    # same (material, seed, stiffness, tolerance, resolved dt) = the same run
    index, aliases, unique = {}, {}, []
    for tier, r in cands:
        n = name(*r)
        key = (r[0], r[4], r[2], r[3], probes[n]["dt"])
        if key in index:
            aliases[n] = name(*index[key])
        else:
            index[key] = r
            unique.append((tier, r))
    model = Model()
    for _, r in unique:  # reruns: calibrate on what is there
        p = os.path.join(out, "runs", name(*r), "cpu.json")
        if os.path.exists(p):
            with open(p) as fh:
                model.add(json.load(fh))
    pred = {name(*r): model.cpu(probes[name(*r)]) for _, r in unique}

    # choose by tier (within a tier cheapest first) while the predicted CPU fits
    left = budget - PROBE_CPU_RESERVE
    if deadline is not None:
        left = min(left, (deadline - time.time()) / model.wall_per_cpu() - PROBE_CPU_RESERVE)
    chosen, cut = [], {}
    done = {n for n in pred if os.path.exists(os.path.join(out, "runs", n, "cpu.json"))}
    for tier, r in sorted(unique, key=lambda tr: (tr[0], pred[name(*tr[1])])):
        n = name(*r)
        if n in done:  # a rerun: finished runs cost nothing now
            chosen.append(r)
        elif pred[n] <= left:
            chosen.append(r)
            left -= pred[n]
        else:
            cut[n] = "predicted %.0f CPU s, %.0f left in the budget" % (pred[n], left)
    order = sorted(chosen, key=lambda r: pred[name(*r)])

    def save(extra=None):
        plan = {"runs": [name(*r) for _, r in cands], "aliases": aliases, "budget_cpu_s": budget,
                "deadline": deadline, "reference": name(*REFERENCE),
                "candidates": {name(*r): dict(probes[name(*r)], tier=t, predicted_cpu_s=pred.get(name(*r)),
                                              chosen=r in chosen, cut=cut.get(name(*r), ""),
                                              same_as=aliases.get(name(*r), ""))
                               for t, r in cands}}
        plan.update(extra or {})
        with open(os.path.join(out, "plan.json"), "w") as fh:
            json.dump(plan, fh, indent=1)

    save()
    print("%d candidates, %d distinct, %d chosen (%d done before; predicted %.0f CPU s of %.0f), %d cut" % (
        len(cands), len(unique), len(chosen), len(done), sum(pred[name(*r)] for r in chosen if name(*r) not in done),
        budget, len(cut)))
    print("%-40s %4s %9s %10s %s" % ("run", "tier", "dt (us)", "pred CPU s", "plan"))
    for t, r in cands:
        n = name(*r)
        what = ("= " + aliases[n]) if n in aliases else ("run #%d" % (order.index(r) + 1) if r in chosen
                                                           else "CUT: " + cut[n])
        print("%-40s %4d %9.3f %10s %s" % (n, t, probes[n]["dt"] * 1e6,
                                            "" if n in aliases else "%.0f" % pred[n], what), flush=True)

    if os.environ.get("STUDY_DRY") == "1":
        return

    lock = threading.Lock()
    spent = [0.0]
    in_flight = {}
    runtime_cut = {}
    ref = name(*REFERENCE)
    pending_ref = [ref in (name(*r) for r in order)]

    def fits(n):
        """Whether run n may start now (budget and deadline, the reference's time kept)."""
        with lock:
            p = model.cpu(probes[n])
            reserve = 0.0 if (n == ref or not pending_ref[0]) else model.cpu(probes[ref])
            committed = spent[0] + sum(in_flight.values())
            if committed + p + reserve > budget - PROBE_CPU_RESERVE / 2:
                return False, "at its start %.0f CPU s spent or running, predicted %.0f, reserve %.0f" % (
                    committed, p, reserve)
            if deadline is not None and time.time() + (p + reserve) * model.wall_per_cpu() > deadline:
                return False, "predicted to end after the deadline (%.0f s with the reserve)" % (
                    (p + reserve) * model.wall_per_cpu())
            in_flight[n] = p
            if n == ref:
                pending_ref[0] = False
            return True, ""

    def work(r):
        n = name(*r)
        while must_wait():
            time.sleep(30)
        ok, why = fits(n)
        if not ok:
            return r, None, why
        info, cached = execute(segfilld, out, r)
        with lock:
            in_flight.pop(n, None)
            spent[0] += 0.0 if cached else info["cpu_s"]
            model.add(info)
        return r, info, "cached" if cached else ""

    with cf.ThreadPoolExecutor(max_workers=jobs) as pool:
        futs = [pool.submit(work, r) for r in order]
        for fut in futs:
            r, info, why = fut.result()
            n = name(*r)
            if info is None:
                runtime_cut[n] = why
                print(time.strftime("%H:%M:%S"), n, "CUT:", why, flush=True)
            else:
                print(time.strftime("%H:%M:%S"), n, "rc=%d cpu=%.1fs (predicted %.0f) wall=%.1fs %s" % (
                    info["rc"], info["cpu_s"], pred[n], info["wall_s"], why), flush=True)
    total = 0.0
    for _, r in unique:
        p = os.path.join(out, "runs", name(*r), "cpu.json")
        if os.path.exists(p):
            with open(p) as fh:
                total += json.load(fh)["cpu_s"]
    save({"cut_at_runtime": runtime_cut, "spent_cpu_s": spent[0], "runs_cpu_s_total": total})
    rebound.measure(segfilld, out)


if __name__ == "__main__":
    main()
