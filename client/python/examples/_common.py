"""Shared bits of the examples: connection flags, scenes, the quick variant."""

import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # client/python: segfill_client

import segfill_client as sf  # noqa: E402

REPO = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
SCENES = os.path.join(REPO, "scenes")
MATERIALS = {
    "glass_beads": "demo-glass-beads.json",
    "ise_sand": "demo-ise-sand.json",
    "alumina": "demo-alumina.json",
}

# The demo scenes take about a minute each on 2 cores; --quick shortens the
# chute to 0.2 m (about 190 particles instead of 1,900) and caps the run at
# 3 s of simulated time: a few seconds each, for trying things and for tests.
QUICK = {"chute.height": 0.2, "numerics.end.max_time": 3.0}


def parser(description):
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--server", help="HOST:PORT (default $SEGFILL_SERVER or localhost:50051)")
    p.add_argument("--token", help="bearer token (default $SEGFILL_TOKEN)")
    p.add_argument("--ca", help="PEM certificate to trust: TLS (default $SEGFILL_CA)")
    p.add_argument("--quick", action="store_true", help="small fast scenes (%s)" % QUICK)
    p.add_argument("--force", action="store_true", help="run again even if cached")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a field of the base scene, e.g. --set chute.height=0.5 "
                        "(VALUE as JSON, else a string); after --quick")
    return p


def _parse_sets(sets):
    out = {}
    for item in sets:
        path, eq, value = item.partition("=")
        if not eq:
            raise SystemExit("--set %s: expected PATH=VALUE" % item)
        try:
            out[path.strip()] = json.loads(value)
        except ValueError:
            out[path.strip()] = value
    return out


def connect(args):
    return sf.connect(args.server, token=args.token, ca=args.ca)


def base_scene(material, args):
    """The demo scene of a material, with --quick and every --set applied."""
    scene = sf.load_scene(os.path.join(SCENES, MATERIALS[material]))
    if args.quick:
        scene = sf.apply_overrides(scene, QUICK)
    return sf.apply_overrides(scene, _parse_sets(args.set))


def dp(row, name):
    return row["i_seg"].get(name)
