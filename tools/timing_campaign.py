"""The timing campaign behind docs/timing.md: the signed 1 kHz targets, and what the loop
options trade, each measured in several runs on an otherwise idle machine.

    python tools/timing_campaign.py [--runs 3] [--option-runs 2] [--duration 60]
                                    [--latency-seconds 20] [--write-docs]

- **Signed:** --runs times, a soak (tools/soak.py: both daemons over LCM at 1 kHz,
  `spin_us: 200`, every message signed with a fresh key) and then the state-to-thrust
  latency (tools/benchmark_daemon.py's: `tick_on_state`, `spin_us: 200`, signed).
- **Options:** --option-runs soaks of each of none, `spin_us: 200`, `cpu: 1` and both.

--write-docs writes docs/measured/timing-signed.md and timing-options.md, which
docs/timing.md includes. It takes about runs x (duration + latency) + 4 x option-runs x
duration seconds (12 minutes by default). A report, not a test: exit 0 unless a run failed.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
from pathlib import Path

import measured
import soak
from benchmark_daemon import latency

#: (label, soak options): the loop options compared.
OPTIONS = (("none (the default)", []), ("`spin_us: 200`", ["--spin-us", "200"]), ("`cpu: 1`", ["--cpu", "1"]),
           ("`spin_us: 200`, `cpu: 1`", ["--spin-us", "200", "--cpu", "1"]))
TARGETS = {"period_error_p99_us": "< 100 us", "latency_p99_us": "< 500 us"}
LATENCY_URL = "udpm://239.255.76.67:7672?ttl=0"


def run_soak(duration: float, options: list[str]) -> dict:
    """One soak's summary (tools/soak.py --json); its per-sample lines are not shown."""
    with tempfile.TemporaryDirectory() as folder:
        report = Path(folder) / "soak.json"
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            code = soak.main(["--duration", repr(duration), "--rate", "1000", "--json", str(report), *options])
        if not report.exists():
            raise RuntimeError(f"tools/soak.py {' '.join(options)} wrote no report (exit {code})")
        return json.loads(report.read_text())["summary"]


def signed_runs(args, key: str) -> list[dict]:
    runs = []
    for k in range(args.runs):
        loop = run_soak(args.duration, ["--spin-us", "200", "--key-file", key])
        lat = latency(args.latency_seconds, LATENCY_URL, 1000.0, 200.0, "predictive", key, True, 200.0)
        runs.append({**loop, **lat})
        print(f"signed run {k + 1}: period error p99 {loop['period_error_p99_us']:.0f} us, "
              f"{loop['deadline_misses']} misses, latency p99 {lat['latency_p99_us']:.0f} us", file=sys.stderr)
    return runs


def signed_table(args, runs: list[dict]) -> str:
    heads = " | ".join(f"run {k + 1}" for k in range(len(runs)))
    rows = [("period error p99, `spin_us: 200`, signed", lambda r: f"{r['period_error_p99_us']:.0f} us",
             TARGETS["period_error_p99_us"]),
            (f"deadline misses in {args.duration:g} s (host stalls)", lambda r: f"{r['deadline_misses']}", "reported"),
            ("compute p99 per tick, signed", lambda r: f"{r['compute_p99_us']:.1f} us", ""),
            ("state-to-thrust latency p99, `tick_on_state`, `spin_us: 200`, signed",
             lambda r: f"{r['latency_p99_us']:.0f} us", TARGETS["latency_p99_us"]),
            ("the same, p50", lambda r: f"{r['latency_p50_us']:.0f} us", ""),
            ("states answered", lambda r: f"{100.0 * r['answered'] / max(1, r['states']):.1f} %", ""),
            ("refused signatures", lambda r: f"{r['refused_signatures']}", "0")]
    lines = [f"{len(runs)} runs: a {args.duration:g} s soak at 1 kHz, then {args.latency_seconds:g} s of latency.", "",
             f"| measure | {heads} | target |", "|---|" + "---|" * len(runs) + "---|"]
    lines += [f"| {name} | " + " | ".join(cell(r) for r in runs) + f" | {target} |" for name, cell, target in rows]
    return "\n".join(lines)


def options_table(args) -> str:
    lines = [f"{args.option_runs} runs of {args.duration:g} s each, 1 kHz, `SCHED_FIFO`:", "",
             f"| options | period error p99 | deadline misses in {args.duration:g} s | compute p99 |",
             "|---|---|---|---|"]
    for label, options in OPTIONS:
        runs = [run_soak(args.duration, options) for _ in range(args.option_runs)]
        print(f"{label}: p99 " + ", ".join(f"{r['period_error_p99_us']:.0f}" for r in runs) + " us", file=sys.stderr)
        lines.append(f"| {label} | " + ", ".join(f"{r['period_error_p99_us']:.0f}" for r in runs) + " us | "
                     + ", ".join(str(r["deadline_misses"]) for r in runs) + " | "
                     + ", ".join(f"{r['compute_p99_us']:.1f}" for r in runs) + " us |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=3, help="signed runs (default: %(default)s)")
    p.add_argument("--option-runs", type=int, default=2, help="runs per option (default: %(default)s)")
    p.add_argument("--duration", type=float, default=60.0, help="s per soak (default: %(default)g)")
    p.add_argument("--latency-seconds", type=float, default=20.0, help="s per latency run (default: %(default)g)")
    p.add_argument("--write-docs", action="store_true",
                   help="write docs/measured/timing-signed.md and timing-options.md")
    args = p.parse_args(argv)
    if min(args.runs, args.option_runs) < 1 or not (args.duration > 5 and args.latency_seconds > 1):
        p.error("--runs and --option-runs >= 1, --duration > 5 s, --latency-seconds > 1 s")
    from tturt.vehicle.keys import new_key_file

    with tempfile.TemporaryDirectory() as folder:
        key = str(new_key_file(Path(folder) / "campaign.key"))
        try:
            signed = signed_table(args, signed_runs(args, key))
            options = options_table(args)
        except RuntimeError as exc:
            print(f"timing_campaign: {exc}", file=sys.stderr)
            return 1
    print(signed, options, sep="\n\n")
    if args.write_docs:
        measured.write("timing-signed", signed, argv)
        measured.write("timing-options", options, argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
