"""Soak: tturt-sim and tturt-controller closed over LCM for a long time; samples the
controller's and the simulator's memory, the controller's deadline misses, rejections
and faults every few seconds.

    python tools/soak.py --duration 600 --rate 1000 [--no-realtime] [--json soak.json]

Exit 0 when memory stayed flat (growth under 1 MB after the first minute) and no
rejected state or fault other than deadline misses showed; the misses are reported
(they depend on the machine's load).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from daemon_harness import daemons, memory_kb
from tturt import msgs

Status = msgs.controller_status_t


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=600.0, help="s of closed loop (default: %(default)g)")
    p.add_argument("--rate", type=float, default=1000.0, help="controller and state rate, Hz (default: %(default)g)")
    p.add_argument("--sample", type=float, default=5.0, help="s between samples (default: %(default)g)")
    p.add_argument("--no-realtime", action="store_true", help="controller without SCHED_FIFO and mlock")
    p.add_argument("--spin-us", type=float, default=0.0, help="the controller's loop.spin_us (default: 0)")
    p.add_argument("--cpu", type=int, default=-1, help="the controller's loop.cpu (default: -1, none)")
    p.add_argument("--key-file", help="signed messages with this key (both daemons and the set point)")
    p.add_argument("--json", help="write the samples and the summary here")
    p.add_argument("--write-docs", action="store_true",
                   help="write the summary's table to docs/measured/soak.md (soak-signed.md with --key-file)")
    args = p.parse_args(argv)
    import tempfile

    config = Path(tempfile.mkdtemp(prefix="tturt-soak-")) / "controller.yaml"
    config.write_text(f"loop:\n  spin_us: {args.spin_us!r}\n  cpu: {args.cpu}\n")

    last = {}
    samples = []
    with daemons(rate=args.rate, realtime=not args.no_realtime, config=str(config), key_file=args.key_file) as (
            url, lc, sim, ctl, publish_setpoint):
        lc.subscribe("TTURT_STATUS", lambda channel, data: last.__setitem__("status", Status.decode(data)))
        start = time.monotonic()
        next_sample = start + 2.0
        while (elapsed := time.monotonic() - start) < args.duration:
            publish_setpoint()
            lc.handle_timeout(100)
            if time.monotonic() >= next_sample and "status" in last:
                s = last["status"]
                samples.append({"t": round(elapsed, 1), "controller_rss_kb": memory_kb(ctl.pid)["VmRSS"],
                                "sim_rss_kb": memory_kb(sim.pid)["VmRSS"], "ticks": s.ticks,
                                "deadline_misses": s.deadline_misses, "rejected_states": s.rejected_states,
                                "rejected_packets": s.rejected_packets, "duplicate_states": s.duplicate_states,
                                "reordered_states": s.reordered_states, "faults": s.faults, "mode": s.mode,
                                "period_error_p99_us": s.period_error_p99_us, "compute_p99_us": s.compute_p99_us,
                                "refused_signatures": s.unsigned_messages + s.bad_signatures + s.replayed_messages
                                + s.old_messages})
                next_sample += args.sample
                print(json.dumps(samples[-1]), file=sys.stderr, flush=True)
    settled = [x for x in samples if x["t"] >= 60.0] or samples
    growth = {key: (settled[-1][key] - settled[0][key]) / 1024 for key in ("controller_rss_kb", "sim_rss_kb")}
    final = samples[-1]
    bad_faults = [x["faults"] & ~Status.FAULT_DEADLINE_MISS for x in samples if x["mode"] != Status.MODE_ACTIVE
                  and x["t"] > 5.0]
    summary = {"duration_s": args.duration, "rate_hz": args.rate, "realtime": not args.no_realtime,
               "spin_us": args.spin_us, "cpu": args.cpu, "signed": bool(args.key_file),
               "controller_rss_mb": [min(x["controller_rss_kb"] for x in samples) / 1024,
                                     max(x["controller_rss_kb"] for x in samples) / 1024],
               "rss_growth_after_60s_mb": growth, "ticks": final["ticks"],
               "deadline_misses": final["deadline_misses"], "rejected_states": final["rejected_states"],
               "rejected_packets": final["rejected_packets"], "duplicate_states": final["duplicate_states"],
               "reordered_states": final["reordered_states"], "period_error_p99_us": final["period_error_p99_us"],
               "compute_p99_us": final["compute_p99_us"], "samples_not_active": len(bad_faults),
               "refused_signatures": final["refused_signatures"]}
    print(json.dumps(summary, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps({"summary": summary, "samples": samples}, indent=2))
    flat = max(growth.values()) < 1.0
    passed = flat and final["rejected_states"] == 0 and not bad_faults
    if args.write_docs:
        import measured

        measured.write("soak-signed" if args.key_file else "soak", table(summary, passed), argv)
    return 0 if passed else 1


def table(s: dict, passed: bool) -> str:
    """The summary as the docs show it."""
    rows = [("closed loop", f"{s['duration_s']:g} s at {s['rate_hz']:g} Hz, {s['ticks']} ticks"
             + (", every message signed" if s["signed"] else "")),
            ("controller resident memory, least / most", "{:.1f} / {:.1f} MB".format(*s["controller_rss_mb"])),
            ("growth after the first minute, controller / simulator",
             f"{s['rss_growth_after_60s_mb']['controller_rss_kb']:.2f} / "
             f"{s['rss_growth_after_60s_mb']['sim_rss_kb']:.2f} MB"),
            ("rejected states / packets", f"{s['rejected_states']} / {s['rejected_packets']}"),
            ("refused signatures", f"{s['refused_signatures']}"),
            ("samples not active (faults other than deadline misses)", f"{s['samples_not_active']}"),
            ("deadline misses (host stalls)", f"{s['deadline_misses']}"),
            ("period error p99, compute p99", f"{s['period_error_p99_us']:.0f} us, {s['compute_p99_us']:.1f} us"),
            ("verdict (memory flat, nothing rejected, no fault)", "pass" if passed else "FAIL")]
    return "\n".join(["| measure | result |", "|---|---|"] + [f"| {a} | {b} |" for a, b in rows])


if __name__ == "__main__":
    sys.exit(main())
