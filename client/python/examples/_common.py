"""Shared bits of the examples: connection flags, scenes, the quick variant.

The examples use segfill_client as installed (client/python/README.md).
"""

from __future__ import annotations

import argparse
import json
import os
from typing import Any, Dict, List, Optional

import segfill_client as sf

HERE = os.path.dirname(os.path.abspath(__file__))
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


def parser(description: Optional[str]) -> argparse.ArgumentParser:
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


def _parse_sets(sets: List[str]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for item in sets:
        path, eq, value = item.partition("=")
        if not eq:
            raise SystemExit("--set %s: expected PATH=VALUE" % item)
        try:
            out[path.strip()] = json.loads(value)
        except ValueError:
            out[path.strip()] = value
    return out


def connect(args: argparse.Namespace) -> sf.Client:
    return sf.connect(args.server, token=args.token, ca=args.ca)


def base_scene(material: str, args: argparse.Namespace) -> Dict[str, Any]:
    """The demo scene of a material, with --quick and every --set applied."""
    scene = sf.load_scene(os.path.join(SCENES, MATERIALS[material]))
    if args.quick:
        scene = sf.apply_overrides(scene, QUICK)
    return sf.apply_overrides(scene, _parse_sets(args.set))


def iseg(result: sf.JobResult, k: int) -> Optional[float]:
    """I_seg of size class k (1-based) in %, None without a value."""
    return result.i_seg.get(sf.segregation_key(k))


def classes(results: List[sf.JobResult]) -> List[int]:
    """The 1-based size classes of any of the results (1 and 5 when none has one)."""
    return sorted({c.k for r in results for c in r.classes}) or [1, 5]


def error_code(result: sf.JobResult) -> Optional[str]:
    return result.error.code if result.error else None
