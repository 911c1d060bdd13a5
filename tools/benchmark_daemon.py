"""Benchmark of the vehicle daemon: loop timing at 100 Hz and 1 kHz, compute per tick,
and state-to-thrust latency over LCM loopback. A report, not a test (exit 0).

1. Loop timing: a SIL run (tturt-sim + tturt-controller over udpm) at each rate for
   --seconds; the controller's own status gives |wake-up - deadline| p50/p99/max,
   deadline misses and the compute time of each tick (controller math + encoding).
2. Latency: this script plays the vehicle against tturt-controller at 1 kHz. It
   phase-locks to the controller's ticks (thrust_command_t.utime is the tick's time on
   the host's monotonic clock) and publishes each state --lead us before the next tick;
   the latency of a state is from its publication to the receipt of the thrust command
   that echoes its utime (thrust_command_t.state_utime): LCM both ways, the wait of at
   most --lead until the tick, the tick's compute.
"""
from __future__ import annotations

import argparse
import json
import os
import select
import signal
import subprocess
import sys
import time

import numpy as np

import lcm

from tturt import msgs
from tturt.daemons import executable
from tturt.sil import SilOptions, run_sil

# The targets, at 1 kHz.
TARGETS = {"period_error_p99_us": 100.0, "deadline_misses": 0, "compute_p99_us": 5.0, "latency_p99_us": 500.0}


def loop_timing(rate: float, seconds: float, url: str) -> dict:
    report = run_sil(SilOptions(duration=seconds, rate=rate, lcm_url=url))
    return {k: report[k] for k in ("converged", "deadline_misses", "period_error_p50_us", "period_error_p99_us",
                                   "period_error_max_us", "compute_p50_us", "compute_p99_us", "compute_max_us",
                                   "controller_ticks")}


def latency(seconds: float, url: str, rate: float, lead_us: float) -> dict:
    lc = lcm.LCM(url)
    received: dict[int, float] = {}
    ticks: list[int] = []

    def on_thrust(_, data):
        msg = msgs.thrust_command_t.decode(data)
        now = time.monotonic()
        ticks.append(msg.utime)
        if msg.state_utime:
            received.setdefault(msg.state_utime, now)

    lc.subscribe("TTURT_THRUST", on_thrust)
    try:  # the vehicle side is real-time too, or its own wake-up jitter is what gets measured
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(40))
    except (PermissionError, OSError):
        print("  (benchmark not permitted SCHED_FIFO: its own jitter is in the figures)")
    controller = subprocess.Popen([str(executable("tturt-controller")), "--lcm-url", url, "--rate", str(rate),
                                   "--tilt-duration", "0", "--quiet"], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL, start_new_session=True)
    sent: dict[int, float] = {}
    try:
        sp = msgs.setpoint_t()
        sp.eta_d = [0.0, 0.0, 0.05, 0.0, 0.0, 0.0]
        state = msgs.vehicle_state_t()
        state.eta, state.nu = [0.0] * 6, [0.0] * 6
        period_us = 1e6 / rate
        deadline = time.monotonic() + 10.0
        while not ticks and time.monotonic() < deadline:
            if select.select([lc.fileno()], [], [], 0.05)[0]:
                lc.handle_timeout(0)
        if not ticks:
            raise RuntimeError("no thrust command from tturt-controller")
        lc.publish("TTURT_SETPOINT", sp.encode())
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            # Next tick after the newest one heard, on the shared monotonic clock.
            last_tick = ticks[-1] / 1e6
            target = last_tick + period_us / 1e6 - lead_us / 1e6
            while target < time.monotonic():
                target += period_us / 1e6
            while (wait := target - time.monotonic()) > 0:
                if select.select([lc.fileno()], [], [], wait)[0]:
                    lc.handle_timeout(0)
            state.utime = int(time.monotonic() * 1e6)
            sent[state.utime] = time.monotonic()
            lc.publish("TTURT_STATE", state.encode())
            # Hear the answer (and the ticks) for about one period before the next state.
            hear_until = time.monotonic() + 0.6 * period_us / 1e6
            while (wait := hear_until - time.monotonic()) > 0:
                if select.select([lc.fileno()], [], [], wait)[0]:
                    lc.handle_timeout(0)
    finally:
        controller.send_signal(signal.SIGTERM)
        controller.wait(10)
        try:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        except OSError:
            pass
    values = np.array([(received[u] - t) * 1e6 for u, t in sent.items() if u in received])
    lost = len(sent) - len(values)
    return {"states": len(sent), "answered": len(values), "unanswered": lost, "lead_us": lead_us,
            "latency_p50_us": float(np.percentile(values, 50)), "latency_p99_us": float(np.percentile(values, 99)),
            "latency_max_us": float(values.max())}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=60.0, help="per loop-timing run (default: 60)")
    parser.add_argument("--latency-seconds", type=float, default=20.0)
    parser.add_argument("--lead", type=float, default=200.0, help="us before the tick a state is sent")
    parser.add_argument("--lcm-url", default="udpm://239.255.76.67:7671?ttl=0")
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args(argv)

    results = {}
    for rate in (100.0, 1000.0):
        print(f"loop timing at {rate:g} Hz for {args.seconds:g} s (SIL) ...", flush=True)
        results[f"loop_{rate:g}hz"] = r = loop_timing(rate, args.seconds, args.lcm_url)
        print(f"  period error p50 {r['period_error_p50_us']:.0f} us, p99 {r['period_error_p99_us']:.0f} us, "
              f"max {r['period_error_max_us']:.0f} us; deadline misses {r['deadline_misses']}; "
              f"compute p50 {r['compute_p50_us']:.2f} us, p99 {r['compute_p99_us']:.2f} us; "
              f"{r['controller_ticks']} ticks", flush=True)
    print(f"state-to-thrust latency at 1 kHz for {args.latency_seconds:g} s, states {args.lead:g} us before "
          "each tick ...", flush=True)
    results["latency"] = lat = latency(args.latency_seconds, args.lcm_url, 1000.0, args.lead)
    print(f"  p50 {lat['latency_p50_us']:.0f} us, p99 {lat['latency_p99_us']:.0f} us, max {lat['latency_max_us']:.0f} us "
          f"({lat['answered']} of {lat['states']} states answered)")

    one_k = results["loop_1000hz"]
    t = TARGETS
    checks = [
        (f"1 kHz period error p99 < {t['period_error_p99_us']:g} us", one_k["period_error_p99_us"],
         one_k["period_error_p99_us"] < t["period_error_p99_us"]),
        (f"1 kHz: at most {t['deadline_misses']} deadline misses", one_k["deadline_misses"],
         one_k["deadline_misses"] <= t["deadline_misses"]),
        (f"compute < {t['compute_p99_us']:g} us per tick (p99 at 1 kHz)", one_k["compute_p99_us"],
         one_k["compute_p99_us"] < t["compute_p99_us"]),
        (f"state-to-thrust latency p99 < {t['latency_p99_us']:g} us", lat["latency_p99_us"],
         lat["latency_p99_us"] < t["latency_p99_us"]),
    ]
    print()
    for name, value, ok in checks:
        print(f"  {name:42s} {value:10.2f}   [{'PASS' if ok else 'MISS'}]")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
