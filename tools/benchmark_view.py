"""Writing a run's rerun recording (`tturt view --save`): wall time and file size of a
60 s run (the paper's scenario, PD-SMC, 1.5 s tilts, every tick recorded) against the
targets: under 2 s and under 20 MB. Best of --repeats. With --live, also the cost of
watching: a 1 kHz SIL (`tturt sil --rate 1000`, --live-seconds each) without, then with,
`tturt view --live` attached (`--view-save`), the controller's period error p99 and
deadline misses of each. A report, not a test (exit 0).

    python tools/benchmark_view.py [--repeats 3] [--live] [--live-seconds 30] [--write-docs]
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
    ap.add_argument("--live", action="store_true", help="also measure a 1 kHz SIL with and without the live view")
    ap.add_argument("--live-seconds", type=float, default=30.0)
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
    rows = ["| measure | result | target |", "|---|---|---|",
            f"| a 60 s run's recording ({counts['ticks']} ticks, {counts['frames_3d']} 3D frames at 50 Hz), "
            f"written, best of {max(1, args.repeats)} | {best:.2f} s | < {TARGET_WALL_S:g} s |",
            f"| its .rrd | {size / 1e6:.1f} MB | < {TARGET_BYTES / 1e6:g} MB |"]
    if args.live:
        rows += live_rows(args.live_seconds)
    if args.write_docs:
        measured.write("viewer", "\n".join(rows), argv)
    return 0


def live_rows(seconds: float) -> list[str]:
    """A 1 kHz SIL without, then with, the live view: the controller's timing in each."""
    import json
    import subprocess

    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for label, extra in (("without", []), ("with", ["--view-save", str(Path(folder) / "live.rrd")])):
            report = Path(folder) / f"{label}.json"
            done = subprocess.run([sys.executable, "-m", "tturt.cli", "sil", "--rate", "1000", "--duration",
                                   repr(seconds), "--json", str(report), "--quiet", *extra],
                                  capture_output=True, text=True, timeout=seconds + 120)
            if not report.exists():
                print(f"benchmark_view: the SIL {label} the view failed: {done.stderr[-300:]}", file=sys.stderr)
                return []
            out[label] = json.loads(report.read_text())
            print(f"1 kHz SIL {label} the live view: period error p99 {out[label]['period_error_p99_us']:.0f} us, "
                  f"{out[label]['deadline_misses']} deadline misses in {out[label]['controller_ticks']} ticks"
                  + (f"; {done.stderr.strip().splitlines()[-1]}" if label == "with" and done.stderr.strip() else ""))
    w, v = out["without"], out["with"]
    return [f"| a 1 kHz SIL ({seconds:g} s), controller period error p99, without / with `tturt view --live` "
            "(`--view-save`: the controller then publishes its rollouts too) | "
            f"{w['period_error_p99_us']:.0f} / {v['period_error_p99_us']:.0f} us | not slowed |",
            f"| its deadline misses, without / with | {w['deadline_misses']} / {v['deadline_misses']} | |"]


if __name__ == "__main__":
    sys.exit(main())
