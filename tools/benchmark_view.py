"""Writing a run's rerun recording (`tturt view --save`): wall time and file size of a
60 s run (the paper's scenario, PD-SMC, 1.5 s tilts, every tick recorded) against the
targets: under 2 s and under 20 MB. Best of --repeats. A report, not a test (exit 0).

    python tools/benchmark_view.py [--repeats 3] [--write-docs]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import measured  # tools/measured.py, beside this script
import tturt

TARGET_WALL_S = 2.0
TARGET_BYTES = 20e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--write-docs", action="store_true", help="also write docs/measured/viewer.md (docs/viewer.md)")
    args = ap.parse_args(argv)
    try:
        from tturt.viewer import recording
    except ImportError as exc:
        print(f"benchmark_view: {exc}", file=sys.stderr)
        return 0
    sim = tturt.SCENARIOS["simulation"]
    result = tturt.simulate(sim.eta0, sim.eta_d, tilt_duration=1.5, max_thrust=60.0)
    best, size, counts = float("inf"), 0, {}
    with tempfile.TemporaryDirectory() as folder:
        for k in range(max(1, args.repeats)):
            path = Path(folder) / f"run{k}.rrd"
            start = time.perf_counter()
            counts = recording.save(result, path)
            best = min(best, time.perf_counter() - start)
            size = path.stat().st_size
    print(f"60 s run, {counts['ticks']} ticks, {counts['frames_3d']} 3D frames: written in {best:.2f} s "
          f"(target < {TARGET_WALL_S:g} s), {size / 1e6:.1f} MB (target < {TARGET_BYTES / 1e6:g} MB)")
    if args.write_docs:
        measured.write("viewer", "\n".join([
            "| measure | result | target |", "|---|---|---|",
            f"| a 60 s run's recording ({counts['ticks']} ticks, {counts['frames_3d']} 3D frames at 50 Hz), "
            f"written, best of {max(1, args.repeats)} | {best:.2f} s | < {TARGET_WALL_S:g} s |",
            f"| its .rrd | {size / 1e6:.1f} MB | < {TARGET_BYTES / 1e6:g} MB |"]), argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
