#!/usr/bin/env python3
"""Shares of a callgrind profile's instructions by part of the closed loop: docs/speed.md's
callgrind table.

    valgrind --tool=callgrind --callgrind-out-file=paper.out \\
        build-vehicle/cpp/src/bench/tturt-profile-run run.yaml 1
    python tools/callgrind_shares.py paper.out [predictive.out ...]

Reads `callgrind_annotate --inclusive=no` (valgrind's own tool) and sums the functions of
each part by name; the scenario file's reading and the loader's start-up are left out of
the total. Functions of no listed part (the controllers' ticks, the metrics) are the rest.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys

START_UP = r"YAML|libyaml|dl-|_dl_|ld-linux|do_lookup|Scenario|Serialize|yaml_io|Archive"
PARTS = (  # (label, function names), the first match wins
    ("the predictive policy's rollout plants (on packs)", r"Together|StepPacks"),
    ("the plant's RK4 steps", r"LaggedStage|RunLagged|Rk4Steps|Plant::Run|MoveThrust|StageAngles|ThrustMatrix"),
    ("the sensors' noise draws", r"normal_distribution|mersenne|_M_gen_rand|e_log|__ieee754_log|NoiseSource"),
)
LINE = re.compile(r"\s*([\d,]+) \(\s*[\d.]+%\)\s+(.*)")


def shares(path: str) -> dict[str, float]:
    text = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100", path],
                          capture_output=True, text=True, check=True).stdout
    total, start_up, sums = 0, 0, {label: 0 for label, _ in PARTS}
    for line in text.splitlines():
        match = LINE.match(line)
        if not match:
            continue
        count, name = int(match.group(1).replace(",", "")), match.group(2)
        if "PROGRAM TOTALS" in name:
            total = count
        elif re.search(START_UP, name):
            start_up += count
        else:
            for label, pattern in PARTS:
                if re.search(pattern, name):
                    sums[label] += count
                    break
    run = total - start_up
    out = {label: 100.0 * n / run for label, n in sums.items()}
    out["the rest (the controllers' ticks, the metrics)"] = 100.0 - sum(out.values())
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("profiles", nargs="+", metavar="CALLGRIND_OUT", help="callgrind's output files")
    for path in ap.parse_args(argv).profiles:
        try:
            found = shares(path)
        except (OSError, subprocess.CalledProcessError) as exc:
            print(f"callgrind_shares: {path}: cannot read it as a callgrind profile ({exc})", file=sys.stderr)
            return 2
        print(path)
        for label, share in found.items():
            print(f"  {label}: {share:.0f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
