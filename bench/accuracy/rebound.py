#!/usr/bin/env python3
"""The rebound restitution at the study's time steps: head-on impacts of two
spheres of the smallest diameter of the study scene, at the impact speed its
time step is resolved for (the probe's numerics.max_impact_speed), with the
probe's step set explicitly, no gravity. N_PHASES pairs side by side start at
gaps that put the first contact at evenly spread phases within a step (the
dashpot's error depends on it). Costs well under a CPU second per step size.

measure() is called by study.py; it writes OUT/rebound.json, one entry per
distinct (material properties, stiffness, time step): the input restitution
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


def impact_scene(study_scene, dt, speed):
    """Two-sphere head-on impacts on the pair law of the study scene's material."""
    base = study_scene
    mat_name = base["chute"]["material"]
    mat = next(m for m in base["materials"] if m["name"] == mat_name)
    num = base["numerics"]
    s = num["stiffness_scale"]
    d = base["chute"]["size_distribution"]["d_min"]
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


def measure(segfilld, out, probes, here):
    """probes: run name -> probe dict (dt, impact_speed); the probe's input
    scene lies in OUT/probe/NAME/input.json."""
    results = {}
    for n, p in probes.items():
        with open(os.path.join(out, "probe", n, "input.json")) as fh:
            study = json.load(fh)
        mat = next(m for m in study["materials"] if m["name"] == study["chute"]["material"])
        pair = next(q for q in study["pairs"] if q["material_a"] == mat["name"] == q["material_b"])
        s = study["numerics"]["stiffness_scale"]
        key = "e%g_E%g_s%g_dt%.6g" % (pair["restitution"], mat["youngs_modulus"], s, p["dt"])
        if key in results:
            results[key]["runs"].append(n)
            continue
        d = os.path.join(out, "rebound", key)
        os.makedirs(d, exist_ok=True)
        scene = os.path.join(d, "input.json")
        with open(scene, "w") as fh:
            json.dump(impact_scene(study, p["dt"], p["impact_speed"]), fh, indent=1)
        if not os.path.exists(os.path.join(d, "bed.csv")):
            subprocess.run([segfilld, "run", scene, "--out", d, "--threads", "1"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(os.path.join(d, "bed.csv")) as fh:
            rows = [line.split(",") for line in fh.read().splitlines()[1:]]
        vx = {int(r[0]): float(r[4]) for r in rows}
        ids = sorted(vx)
        e = [(vx[ids[2 * k + 1]] - vx[ids[2 * k]]) / p["impact_speed"] for k in range(len(ids) // 2)]
        results[key] = {"input": pair["restitution"], "stiffness_scale": s, "time_step": p["dt"],
                        "impact_speed": p["impact_speed"], "mean": sum(e) / len(e), "min": min(e),
                        "max": max(e), "phases": len(e), "runs": [n]}
    with open(os.path.join(out, "rebound.json"), "w") as fh:
        json.dump(results, fh, indent=1)
    return results


if __name__ == "__main__":
    sys.exit("called by study.py")
