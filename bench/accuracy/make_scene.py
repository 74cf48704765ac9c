#!/usr/bin/env python3
"""Writes the study scene of one material: the shipped demo scene of that
material (scenes/demo-MATERIAL.json) with a shorter chute and a narrower,
lower container, so a stiff, small-step run stays affordable.

usage: make_scene.py MATERIAL RAYLEIGH_FRACTION STIFFNESS_SCALE RESTITUTION_TOLERANCE SEED OUT.json [--probe]
--probe: end after 0.5 ms of simulated time (to read the resolved time step).
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

# The study geometry (see docs/accuracy-cost.md): chute 0.03 x 0.04 x 0.8 m at
# 38 % (about 760 particles, fed for 1.6 s), container 0.15 x 0.04 x 0.25 m (the demo's height: same impact speeds, same time steps).
CHUTE_HEIGHT = 0.8
CONTAINER_WIDTH = 0.15
CONTAINER_HEIGHT = 0.25


def main(argv):
    if len(argv) < 7:
        sys.exit(__doc__)
    material, fraction, stiffness, tolerance, seed, out = argv[1:7]
    probe = "--probe" in argv[7:]
    with open(os.path.join(ROOT, "scenes", "demo-%s.json" % material)) as f:
        scene = json.load(f)
    scene["name"] = "study-%s" % material
    scene["description"] = "accuracy/cost study scene, from scenes/demo-%s.json (bench/accuracy)" % material
    scene["chute"]["height"] = CHUTE_HEIGHT
    scene["container"]["width"] = CONTAINER_WIDTH
    scene["container"]["height"] = CONTAINER_HEIGHT
    num = scene.setdefault("numerics", {})
    num["rayleigh_fraction"] = float(fraction)
    num["stiffness_scale"] = float(stiffness)
    num["restitution_tolerance"] = float(tolerance)
    num["seed"] = int(seed)
    num.pop("accuracy", None)
    if probe:
        num["end"] = {"max_time": 0.0005}
    with open(out, "w") as f:
        json.dump(scene, f, indent=1)


if __name__ == "__main__":
    main(sys.argv)
