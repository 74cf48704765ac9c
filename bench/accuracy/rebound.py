#!/usr/bin/env python3
"""The rebound restitution at the study's time steps: head-on impacts of two
spheres of the smallest diameter of a study run's bed (the step is resolved
for it), at the impact speed its time step is resolved for (the run's
numerics.max_impact_speed), with the run's step set explicitly, no gravity. N_PHASES pairs side by side start at
gaps that put the first contact at evenly spread phases within a step (the
dashpot's error depends on it). Costs well under a CPU second per step size.

usage: rebound.py OUT SEGFILLD (study.py calls measure() after its runs).
Writes OUT/rebound.json, one entry per distinct (material properties,
stiffness, time step, diameter) of the completed runs: the input restitution
of the pair, and the mean, smallest and largest measured one over the phases.
"""
import json
import math
import os
import subprocess
import sys

N_PHASES = 8


def hertz_duration(material, stiffness_scale, d, speed):
    """s, the Hertz contact duration of two equal spheres (only sizes max_time)."""
    e = material["youngs_modulus"] * stiffness_scale
    e_star = e / (2.0 * (1.0 - material["poisson_ratio"] ** 2))
    m_star = 0.5 * material["density"] * math.pi / 6.0 * d ** 3
    r_star = 0.25 * d
    return 2.868 * (m_star ** 2 / (r_star * e_star ** 2 * speed)) ** 0.2


def impact_scene(study_scene, dt, speed, d):
    """Two-sphere head-on impacts on the pair law of the study scene's material."""
    base = study_scene
    mat_name = base["chute"]["material"]
    s = base["numerics"]["stiffness_scale"]
    mat = next(m for m in base["materials"] if m["name"] == mat_name)
    t_c = hertz_duration(mat, s, d, speed)
    particles = []
    for k in range(N_PHASES):
        # gap closed at the relative speed in (2 + k / N_PHASES) steps
        gap = (2.0 + k / N_PHASES) * speed * dt
        y = 4.0 * d * k
        for sign in (-1.0, 1.0):
            particles.append({"position": {"x": sign * 0.5 * (d + gap), "y": y, "z": 0.0},
                              "velocity": {"x": -sign * 0.5 * speed, "y": 0.0, "z": 0.0},
                              "diameter": d, "material": mat_name})
    return {
        "name": "rebound",
        "description": "head-on impacts at the study's time step (bench/accuracy/rebound.py)",
        "materials": base["materials"], "pairs": base["pairs"], "wall_pairs": base["wall_pairs"],
        "rolling": base.get("rolling", {}), "gravity": {}, "particles": particles,
        "numerics": {"time_step": dt, "stiffness_scale": s, "max_impact_speed": speed, "seed": 1,
                     "end": {"max_time": 4.0 * dt + 3.0 * t_c, "rest_kinetic_energy": 0.0}},
    }


def measure(segfilld, out):
    """For every completed run in OUT/runs (its input.json, summary.json,
    scene.json and bed.csv)."""
    results = {}
    runs_dir = os.path.join(out, "runs")
    for n in sorted(os.listdir(runs_dir)) if os.path.isdir(runs_dir) else []:
        rd = os.path.join(runs_dir, n)
        if not os.path.exists(os.path.join(rd, "summary.json")):
            continue
        with open(os.path.join(rd, "input.json")) as fh:
            study = json.load(fh)
        with open(os.path.join(rd, "summary.json")) as fh:
            dt = json.load(fh)["summary"]["time_step"]
        with open(os.path.join(rd, "scene.json")) as fh:
            speed = json.load(fh)["numerics"]["max_impact_speed"]
        with open(os.path.join(rd, "bed.csv")) as fh:
            d = min(float(line.split(",")[10]) for line in fh.read().splitlines()[1:])
        mat = next(m for m in study["materials"] if m["name"] == study["chute"]["material"])
        pair = next(q for q in study["pairs"] if q["material_a"] == mat["name"] == q["material_b"])
        s = study["numerics"]["stiffness_scale"]
        key = "e%g_E%g_s%g_dt%.6g_d%.6g" % (pair["restitution"], mat["youngs_modulus"], s, dt, d)
        if key in results:
            results[key]["runs"].append(n)
            continue
        d_out = os.path.join(out, "rebound", key)
        os.makedirs(d_out, exist_ok=True)
        scene = os.path.join(d_out, "input.json")
        with open(scene, "w") as fh:
            json.dump(impact_scene(study, dt, speed, d), fh, indent=1)
        if not os.path.exists(os.path.join(d_out, "bed.csv")):
            subprocess.run([segfilld, "run", scene, "--out", d_out, "--threads", "1"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(os.path.join(d_out, "bed.csv")) as fh:
            rows = [line.split(",") for line in fh.read().splitlines()[1:]]
        vx = {int(r[0]): float(r[4]) for r in rows}
        ids = sorted(vx)
        e = [(vx[ids[2 * k + 1]] - vx[ids[2 * k]]) / speed for k in range(len(ids) // 2)]
        results[key] = {"input": pair["restitution"], "stiffness_scale": s, "time_step": dt, "diameter": d,
                        "impact_speed": speed, "mean": sum(e) / len(e), "min": min(e), "max": max(e),
                        "phases": len(e), "runs": [n]}
    with open(os.path.join(out, "rebound.json"), "w") as fh:
        json.dump(results, fh, indent=1)
    return results


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    measure(sys.argv[2], sys.argv[1])
