#!/usr/bin/env python3
"""Shares of a perf profile of the stepping loop, per loop of the stage files.

The force stage inlines its loops into one function, so perf's own report
puts most samples on headers (Eigen, inline_ops.h). This script follows each
sampled address's inline chain (addr2line -i) to the innermost frame in an
engine stage file and names the loop that frame's line lies in; the loops
of block_contacts.h and contact_batcher.h are found by the lines that open
them, so the ranges follow the sources.

    taskset -c 1 perf record -e cpu-clock -F 4000 -o perf.data \\
        BUILD/bench/bench_settled_bed --threads 1 --steps 1500 --rolling none --bed BED
    bench/perf_by_loop.py perf.data BUILD/bench/bench_settled_bed

Build with -g (CMAKE_CXX_FLAGS=-g, Release) for the line tables.
"""
import collections
import pathlib
import re
import subprocess
import sys

ENGINE = pathlib.Path(__file__).resolve().parent.parent / "engine"


def line_of(path, marker):
    """The 1-based line of the first line of path containing marker."""
    for number, text in enumerate((ENGINE / path).read_text().splitlines(), 1):
        if marker in text:
            return number
    sys.exit(f"{path}: no line with {marker!r}")


# the lines that open the loops, found in the sources
OPENERS = {
    "sort": ("block_contacts.h", "for (size_t k = first_pair; k < last_pair; ++k)"),
    "parted": ("block_contacts.h", "for (size_t q = 0; q < parted_count; ++q)"),
    "queue": ("block_contacts.h", "for (size_t q = 0; q < touching_count; ++q)"),
    "walls": ("block_contacts.h", "inline void QueueWallContacts("),
    "prefetch": ("block_contacts.h", "void Prefetch(int32_t j) const"),
    "pair": ("block_contacts.h", "const PairCoefficients& Pair(size_t i, size_t j) const"),
    "add": ("contact_batcher.h", "void Add(const Input& in"),
    "share": ("contact_batcher.h", "Share* ShareOf(size_t k) const"),
    "records": ("contact_batcher.h", "void RecordFields("),
    "members": ("contact_batcher.h", "const StepConstants constants_;"),
    "drift": ("force_stage.cc", "const auto drift_chunk = "),
    "gather": ("force_stage.cc", "const auto gather_chunk = "),
    "gathered": ("force_stage.cc", "const auto gather_ready = "),
}


def loop_ranges():
    """(file, first line, last line, loop) for the stage files' loops, first match wins."""
    at = {name: line_of(path, marker) for name, (path, marker) in OPENERS.items()}
    queued = "pairs queued into lanes"
    return [
        ("force_stage.cc", at["drift"], at["gather"] - 1, "kick and drift"),
        ("force_stage.cc", at["gather"], at["gathered"] - 1, "gather and closing kick"),
        ("force_stage.cc", 0, 10**9, "force stage, its other lines"),
        ("block_contacts.h", at["prefetch"], at["pair"] - 1, "candidates tested and sorted"),
        ("block_contacts.h", at["pair"], at["pair"] + 3, queued),
        ("block_contacts.h", at["sort"], at["parted"] - 1, "candidates tested and sorted"),
        ("block_contacts.h", at["parted"], at["queue"] - 1, "parted and apart pairs cleared"),
        ("block_contacts.h", at["queue"], at["walls"] - 1, queued),
        ("block_contacts.h", at["walls"], 10**9, "walls tested and queued"),
        ("contact_batcher.h", at["add"], at["share"] - 1, queued),
        ("contact_batcher.h", at["records"], at["members"], "ledger records moved"),
        ("contact_batcher.h", 0, 10**9, "results handed out"),
    ]


# files whose frames name a stage, and the stage of those without loop ranges
STAGE_FILES = {
    "contact_batch.cc": "contact law (kernel)",
    "kick_drift.h": "kick and drift",
    "kick_drift.cc": "kick and drift",
    "neighbor_search.cc": "rebuilds",
    "contact_rebuild.cc": "rebuilds",
    "energy_ledger.cc": "rebuilds",
}


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    data, binary = sys.argv[1], sys.argv[2]
    name = pathlib.Path(binary).name
    script = subprocess.run(["perf", "script", "-i", data, "-F", "ip,dso"],
                            capture_output=True, text=True, check=True).stdout
    samples = collections.Counter()
    total = 0
    for line in script.splitlines():
        fields = line.split()
        if not fields:
            continue
        total += 1
        samples[fields[0] if name in line else "other"] += 1
    mmaps = subprocess.run(["perf", "script", "-i", data, "--show-mmap-events"],
                           capture_output=True, text=True, check=True).stdout
    mapping = re.search(r"\[0x([0-9a-f]+)\(0x[0-9a-f]+\) @ 0x([0-9a-f]+) .*r-xp .*" + re.escape(name),
                        mmaps)
    if mapping is None:
        sys.exit(f"{data}: no executable mapping of {name}")
    load, offset = int(mapping.group(1), 16), int(mapping.group(2), 16)
    addresses = [a for a in samples if a != "other"]
    in_file = {a: int(a, 16) - load + offset for a in addresses}
    chains = collections.defaultdict(list)
    lines = subprocess.run(["addr2line", "-a", "-i", "-e", binary] +
                           [hex(in_file[a]) for a in addresses],
                           capture_output=True, text=True, check=True).stdout.splitlines()
    current = None
    for text in lines:
        if text.startswith("0x"):
            current = int(text, 16)
        else:
            source, _, number = text.split(" ")[0].rpartition("/")[2].partition(":")
            chains[current].append((source, int(number) if number.isdigit() else 0))
    ranges = loop_ranges()

    def loop(chain):
        for source, number in chain:  # innermost frame first
            for path, first, last, stage in ranges:
                if source == path and first <= number <= last:
                    return stage
            if source in STAGE_FILES:
                return STAGE_FILES[source]
        return "other"

    shares = collections.Counter()
    for a in addresses:
        shares[loop(chains[in_file[a]])] += samples[a]
    shares["other"] += samples["other"]
    for stage, count in shares.most_common():
        print(f"{100.0 * count / total:5.1f} %  {stage}")


if __name__ == "__main__":
    main()
