#!/usr/bin/env python3
"""Runs the accuracy/cost grid (bench/accuracy/run_study.sh is the one command).

Each run is `segfilld run` of the study scene (make_scene.py) on one thread;
JOBS runs go side by side. A run whose resolved time step and stiffness equal
an earlier run's (e.g. when the collision cap binds, rayleigh_fraction 0.2 and
0.35 give the same step) is bitwise the same run and is not repeated: its row
points at the earlier one. Results: OUT/runs/NAME/{summary.json,cpu.json}.
"""
import concurrent.futures as cf
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))

MATERIALS = ["glass-beads", "ise-sand", "alumina"]
FRACTIONS = [0.05, 0.1, 0.2, 0.35]
STIFFNESS = [0.001, 0.01]
SEEDS_AT = (0.2, 0.001)  # the setting run with every seed
SEEDS = [1, 2, 3]
STIFF_EXTRA = [(0.35, 0.1), (0.2, 0.1)]  # 1/10, last (the most expensive)


def name(material, f, s, seed):
    return "%s_f%g_s%g_seed%d" % (material, f, s, seed)


def plan():
    """Cheap runs first, so a study cut short still has its seeds."""
    runs = []
    for m in MATERIALS:
        for seed in SEEDS:
            runs.append((m, SEEDS_AT[0], SEEDS_AT[1], seed))
    for s in STIFFNESS:
        for f in sorted(FRACTIONS, reverse=True):
            for m in MATERIALS:
                if (f, s) != SEEDS_AT:
                    runs.append((m, f, s, 1))
    if os.environ.get("STUDY_STIFF", "1") == "1":
        for f, s in STIFF_EXTRA:
            for m in MATERIALS:
                runs.append((m, f, s, 1))
    return runs


def probe_dt(segfilld, out, run):
    m, f, s, seed = run
    d = os.path.join(out, "probe", name(*run))
    os.makedirs(d, exist_ok=True)
    scene = os.path.join(d, "scene.json")
    subprocess.run([sys.executable, os.path.join(HERE, "make_scene.py"), m, str(f), str(s), str(seed), scene,
                    "--probe"], check=True)
    subprocess.run([segfilld, "run", scene, "--out", d, "--threads", "1"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(d, "summary.json")) as fh:
        return json.load(fh)["summary"]["time_step"]


def execute(segfilld, out, run):
    d = os.path.join(out, "runs", name(*run))
    if os.path.exists(os.path.join(d, "cpu.json")):
        return run, "cached"
    os.makedirs(d, exist_ok=True)
    m, f, s, seed = run
    scene = os.path.join(d, "input.json")
    subprocess.run([sys.executable, os.path.join(HERE, "make_scene.py"), m, str(f), str(s), str(seed), scene],
                   check=True)
    t0 = time.monotonic()
    # CPU time of this run alone: a wrapper process reports its one child's usage
    proc = subprocess.run([sys.executable, "-c", (
        "import resource,subprocess,sys,json;"
        "r=subprocess.run(sys.argv[1:],stdout=subprocess.DEVNULL,stderr=open(sys.argv[5]+'/stderr.txt','w'));"
        "u=resource.getrusage(resource.RUSAGE_CHILDREN);"
        "print(json.dumps({'rc':r.returncode,'cpu_s':u.ru_utime+u.ru_stime,'max_rss_kib':u.ru_maxrss}))"),
        segfilld, "run", scene, "--out", d, "--threads", "1"], capture_output=True, text=True, check=True)
    info = json.loads(proc.stdout)
    info["wall_s"] = time.monotonic() - t0
    info.update({"material": m, "rayleigh_fraction": f, "stiffness_scale": s, "seed": seed})
    with open(os.path.join(d, "cpu.json"), "w") as fh:
        json.dump(info, fh, indent=1)
    return run, "rc=%d cpu=%.1fs wall=%.1fs" % (info["rc"], info["cpu_s"], info["wall_s"])


def main():
    segfilld = os.environ["SEGFILLD"]
    out = os.environ.get("STUDY_OUT", os.path.join(HERE, "out"))
    jobs = int(os.environ.get("JOBS", "2"))
    runs = plan()
    # same (material, seed, stiffness, resolved dt) = the same run
    index = {}
    unique = []
    aliases = {}
    for r in runs:
        key = (r[0], r[3], r[2], probe_dt(segfilld, out, r))
        if key in index:
            aliases[name(*r)] = name(*index[key])
        else:
            index[key] = r
            unique.append(r)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "plan.json"), "w") as fh:
        json.dump({"runs": [name(*r) for r in runs], "aliases": aliases}, fh, indent=1)
    print("%d runs, %d distinct" % (len(runs), len(unique)), flush=True)
    with cf.ThreadPoolExecutor(max_workers=jobs) as pool:
        for fut in cf.as_completed([pool.submit(execute, segfilld, out, r) for r in unique]):
            r, msg = fut.result()
            print(time.strftime("%H:%M:%S"), name(*r), msg, flush=True)


if __name__ == "__main__":
    main()
